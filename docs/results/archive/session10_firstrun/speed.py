import time, sys, numpy as np
import transpath.search as S
rng=np.random.default_rng(0)
res={}
for size,n,dens in ((512,40,0.3),(64,2000,0.3)):
    g=rng.random((size,size))<dens
    free=np.argwhere(~g); idx=rng.integers(0,len(free),(n,2))
    pairs=[(tuple(free[a]),tuple(free[b])) for a,b in idx]
    sc=rng.random((size,size))
    for name,fn in (("astar",lambda s,t:S.astar(g,s,t)),("gbfs",lambda s,t:S.gbfs(g,s,t,sc))):
        fn(*pairs[0])
        best=1e9
        for rep in range(3):
            t0=time.perf_counter()
            for s,t in pairs: fn(s,t)
            best=min(best,(time.perf_counter()-t0)/n*1e3)
        res[f"{name}@{size}"]=best
print(" ".join(f"{k}={v:.3f}ms" for k,v in res.items()))
