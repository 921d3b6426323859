"""Probe (issue 27): where GBFS+PPM's guidance time goes on a large map -- the network calls
inside the pyramid against the pyramid's own work (pooling, block graphs, coarse routes,
stitching). Berlin_1_256's longest bucket scaled x f, as benchmarks/break_even.py; warm pass
(pass 2) per engine. Usage: split.py FACTORS ENGINES"""
import sys
import time

import numpy as np
import torch

torch.set_num_threads(1)
from transpath.evaluate.movingai import resolve_scen, scen_tasks  # noqa: E402
from transpath.evaluate.ood import resolve_map  # noqa: E402
from transpath.planning.planners import Planner  # noqa: E402

path = resolve_map("Berlin_1_256")
tasks = scen_tasks(path, resolve_scen(path), buckets=1, per_bucket=10)
base = tasks[0].grid
for eng in sys.argv[2].split(","):
    pl = Planner.from_pretrained("gbfs-ppm", precision="fp32", corner_cutting=False, engine=eng)
    inner = pl._predict_same_shape
    acc = {"net": 0.0, "calls": 0, "maps": 0}

    def timed(g, s, t, inner=inner, acc=acc):
        t0 = time.perf_counter()
        out = inner(g, s, t)
        acc["net"] += time.perf_counter() - t0
        acc["calls"] += 1
        acc["maps"] += len(g)
        return out

    pl._predict_same_shape = timed
    for f in (int(x) for x in sys.argv[1].split(",")):
        grid = np.kron(base, np.ones((f, f), bool)) if f > 1 else base
        off = f // 2
        s = np.array([[t.start[0] * f + off, t.start[1] * f + off] for t in tasks])
        g = np.array([[t.goal[0] * f + off, t.goal[1] * f + off] for t in tasks])
        n = len(tasks)
        for rep in (1, 2):
            acc.update(net=0.0, calls=0, maps=0)
            t0 = time.perf_counter()
            pl.predict_timed([grid] * n, s, g)
            tot = time.perf_counter() - t0
            print(f"{eng} {grid.shape[0]}x{grid.shape[1]} pass {rep}: guidance {1000 * tot / n:.1f} "
                  f"ms/task, network {1000 * acc['net'] / n:.1f} ms/task "
                  f"({100 * acc['net'] / tot:.0f}%; {acc['calls']} calls, {acc['maps']} windows)",
                  flush=True)
