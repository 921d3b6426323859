import time, sys
t0=time.perf_counter()
import transpath
grid = transpath.read_map(transpath.example_map())
r = transpath.plan(grid, (42, 12), (56, 60), planner="gbfs-ppm")
t1=time.perf_counter()
print(r.found, r.cost, r.expansions)
print(f"first plan wall {t1-t0:.1f}s cpu {time.process_time():.1f}s", file=sys.stderr)
