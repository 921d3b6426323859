"""End-to-end time of GBFS+PPM (pyramid guidance + search) against A*'s search time, as
the map grows: where does the learned planner break even?

A MovingAI map is scaled up by whole factors (every cell becomes an f x f block, the
scen tasks of its longest bucket scaled with it, so the optimal paths keep their shape
and grow f times longer). Per factor it prints A*'s expansions and CPU ms per task,
GBFS+PPM's expansions, guidance ms (network, pooling, stitching, coarse routes) and
search ms per task, and the end-to-end ratio (guidance + search) / A*. No corner cutting.
``--repeat R`` measures every factor R times in the same process and prints each pass
(pass 1 is cold: the planner's first call on the map builds its block graph, and every
large buffer is fresh memory; later passes are warm, as in a process that plans many
tasks on one map).

    python benchmarks/break_even.py --threads 1 [--map Berlin_1_256] [--factors 1,2,4,8]
        [--engine torch,onnxruntime,openvino] [--precision fp32|bf16] [--repeat 2]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

from transpath.evaluate.movingai import resolve_scen, scen_tasks
from transpath.evaluate.ood import resolve_map
from transpath.planning.planners import Planner
from transpath.search import search_batch, warmup


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--map", default="Berlin_1_256")
    ap.add_argument("--factors", default="1,2,4,8")
    ap.add_argument("--tasks", type=int, default=10)
    ap.add_argument("--engine", default="torch", help="engines, comma-separated")
    ap.add_argument("--precision", default="fp32")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--repeat", type=int, default=1)
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    path = resolve_map(args.map)
    tasks = scen_tasks(path, resolve_scen(path), buckets=1, per_bucket=args.tasks)
    base = tasks[0].grid
    planners = {}
    for eng in args.engine.split(","):
        planners[eng] = Planner.from_pretrained("gbfs-ppm", precision=args.precision,
                                                corner_cutting=False, engine=eng)
        planners[eng].predict(np.zeros((2, 64, 64), bool), np.array([[0, 0]] * 2),
                              np.array([[9, 9]] * 2))
    warmup()
    print(f"{path.stem}, longest bucket, {len(tasks)} tasks; engines {args.engine}, "
          f"{args.precision}, {args.threads} thread(s)")
    print("| scale | map | pass | engine | A* expansions | A* ms | GBFS+PPM expansions | "
          "guidance ms | search ms | end-to-end / A* |")
    print("|---|---|---:|---|---:|---:|---:|---:|---:|---:|")
    for f in (int(x) for x in args.factors.split(",")):
        grid = np.kron(base, np.ones((f, f), bool)) if f > 1 else base
        off = f // 2
        s = np.array([[t.start[0] * f + off, t.start[1] * f + off] for t in tasks])
        g = np.array([[t.goal[0] * f + off, t.goal[1] * f + off] for t in tasks])
        n = len(tasks)
        for rep in range(1, args.repeat + 1):
            row(planners, grid, s, g, n, f, rep)


def row(planners: dict[str, Planner], grid: np.ndarray, s: np.ndarray, g: np.ndarray, n: int,
        f: int, rep: int) -> None:
    """Measure and print one pass of one factor: A*, then each engine's planner, same tasks."""
    t0 = time.process_time()
    ref = search_batch("astar", [grid] * n, s, g, corner_cutting=False)
    a_ms = 1000 * (time.process_time() - t0) / n
    a_exp = np.mean([r.expansions for r in ref])
    for eng, planner in planners.items():
        t0 = time.perf_counter()
        maps, _, guide = planner.predict_timed([grid] * n, s, g)
        net_ms = 1000 * (time.perf_counter() - t0) / n
        res = planner.plan_batch([grid] * n, s, g, maps, guide_expansions=guide)
        srch = float(np.mean([r.search_ms for r in res]))
        p_exp = np.mean([r.expansions for r in res])
        print(f"| x{f} | {grid.shape[0]}x{grid.shape[1]} | {rep} | {eng} | {a_exp:,.0f} | "
              f"{a_ms:.1f} | {p_exp:,.0f} ({100 * p_exp / a_exp:.1f}%) | {net_ms:.1f} | "
              f"{srch:.2f} | {(net_ms + srch) / a_ms:.2f}x |", flush=True)


if __name__ == "__main__":
    main()
