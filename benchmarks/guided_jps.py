"""Learned guidance over jump points against JPS and against today's learned planners.

GBFS+PPM, FS+PPM (w = 2) and WA*+CF run on the cells (the product planners) and on JPS's
jump points (`benchmarks/guided_jps_lib.py`, ``*-jps``) with the **same** predicted
maps (one network pass per planner and task set), beside A* and JPS, side by side in one
process. Per task set: mean expansions (cells, or jump points for the JPS family, the
pyramid's coarse-route expansions included for the PPM planners on maps above 64), the
cells the jumps scanned, mean cost in % of A*'s, guidance and search CPU ms per task
(``benchmarks/break_even_cost.py``'s :func:`measure`: every cost checked against A*'s,
Focal's against its bound).

Task sets: ``--tmp-tasks`` tasks of the TMP test split (``--tmp``; corner cutting, the
dataset's rule) and the two longest scen buckets (``--per-bucket`` lines each) of each
``--maps`` MovingAI map (no corner cutting).

    OMP_NUM_THREADS=1 NUMBA_NUM_THREADS=1 taskset -c 0 python benchmarks/guided_jps.py \
        [--tmp-tasks 1000] [--maps Berlin_1_256,brc202d] [--json FILE]
"""

from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "NUMBA_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from break_even_cost import load_planners, measure, tmp_tasks  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
PLANNERS = ("gbfs-ppm", "focal-ppm", "wastar-cf")
MAPS = "Berlin_1_256,Paris_1_256,brc202d,AR0011SR,den001d"


def map_tasks(name: str, per_bucket: int):
    from transpath.evaluate.movingai import resolve_scen, scen_tasks
    from transpath.evaluate.ood import resolve_map

    path = resolve_map(name)
    tasks = scen_tasks(path, resolve_scen(path), buckets=2, per_bucket=per_bucket)
    return ([t.grid for t in tasks], np.array([t.start for t in tasks], np.int64),
            np.array([t.goal for t in tasks], np.int64), False)


def report(label: str, rows: dict) -> None:
    a = rows["astar"]
    j = rows["jps"]
    print(f"\n### {label}\n")
    print("| planner | expansions | % of A* | scanned | cost % of A* | guidance ms | "
          "search ms | total ms | total / JPS |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    jt = j["guide_ms"] + j["search_ms"]
    for name, r in rows.items():
        sc = "" if r["scanned"] is None else f"{r['scanned']:,.0f}"
        tot = r["guide_ms"] + r["search_ms"]
        print(f"| {name} | {r['expansions']:,.0f} | {100 * r['expansions'] / a['expansions']:.1f} "
              f"| {sc} | {r['cost_pct']:.2f} | {r['guide_ms']:.2f} | {r['search_ms']:.3f} | "
              f"{tot:.2f} | {tot / jt:.1f}x |")
    print("\n| on jump points vs on cells | expansions | search ms | cost (points) |")
    print("|---|---:|---:|---:|")
    for p in PLANNERS:
        if p in rows and f"{p}-jps" in rows:
            c, v = rows[p], rows[f"{p}-jps"]
            print(f"| {p}-jps / {p} | {v['expansions'] / c['expansions']:.3f}x | "
                  f"{v['search_ms'] / c['search_ms']:.3f}x | "
                  f"{v['cost_pct'] - c['cost_pct']:+.2f} |", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--tmp", type=Path, default=ROOT.parent / "main" / "data" / "tmp")
    ap.add_argument("--tmp-tasks", type=int, default=1000)
    ap.add_argument("--maps", default=MAPS)
    ap.add_argument("--per-bucket", type=int, default=10)
    ap.add_argument("--planners", default=",".join(PLANNERS))
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--guide-reps", type=int, default=1)
    ap.add_argument("--precision", default="fp32")
    ap.add_argument("--safeguard", action="store_true", help="the learned planners' safeguard")
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args()
    import torch

    from transpath.search import warmup

    torch.set_num_threads(1)
    warmup(("astar", "jps", "gbfs", "focal_search", "wastar_cf"))
    names = tuple(x for x in args.planners.split(",") if x)
    sets = []
    if args.tmp_tasks:
        sets.append((f"TMP test split, {args.tmp_tasks} tasks (corner cutting)",
                     lambda: tmp_tasks(args.tmp, args.tmp_tasks)))
    for m in (x for x in args.maps.split(",") if x):
        sets.append((f"{m}, two longest buckets (no corner cutting)",
                     lambda m=m: map_tasks(m, args.per_bucket)))
    print("CPU ms per task (process time), 1 thread, torch "
          f"{args.precision}; searches median of "
          f"{args.reps}, guidance best of {args.guide_reps}")
    loaded: dict[bool, dict] = {}
    out = {}
    for label, make in sets:
        grids, s, g, cc = make()
        if cc not in loaded:
            loaded[cc] = load_planners(cc, names, args.precision, args.safeguard)
        t0 = time.perf_counter()
        rows = measure(grids, s, g, cc, loaded[cc], args.reps, args.guide_reps)
        report(f"{label} ({len(grids)} tasks, {time.perf_counter() - t0:.0f} s)", rows)
        out[label] = rows
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
