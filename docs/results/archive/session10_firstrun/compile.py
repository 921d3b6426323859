import time, sys, numpy as np
t0=time.perf_counter()
import transpath.search as S
t1=time.perf_counter()
g=np.zeros((64,64),bool); g[10:50,30]=True
S.astar(g,(0,0),(63,63)); t2=time.perf_counter()
S.gbfs(g,(0,0),(63,63),np.random.rand(64,64)) if hasattr(S,'gbfs') else None; t3=time.perf_counter()
print(f"import {t1-t0:.1f}s astar {t2-t1:.1f}s gbfs {t3-t2:.1f}s", file=sys.stderr)
