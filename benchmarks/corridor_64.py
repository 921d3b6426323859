"""GBFS+PPM on 64x64 maps: the raw PPM as the key against the pyramid's corridor score.

On maps larger than one tile the PPM planners search :func:`transpath.planning.pyramid.corridor_score`
(cells within one cell of PPM >= threshold score 1 and are searched in A*'s order, the rest
rounded down to bands); on 64x64 maps they search the network's PPM as it is. This runs
both on the same tasks: the generalisation suite's procedural families at 64x64 (4 maps x 6
tasks each, the suite's seed) and ``--tmp`` TMP test tasks, and prints the mean expansions
and cost against A* per variant (safeguard off, fp32, shipped ppm). Session 11: the
corridor halves GBFS's cost overshoot and doubles its expansions (TMP 20.3 -> 41.0%).

Usage: python benchmarks/corridor_64.py [--data data/tmp] [--tmp 600] [--threads 1]
"""

from __future__ import annotations

import argparse

import numpy as np

from transpath.data import open_dataset
from transpath.evaluate import LazyTasks, select_tasks
from transpath.evaluate.suite import family_tasks
from transpath.planning.planners import Planner
from transpath.planning.pyramid import corridor_score

FAMILIES = ("warehouse", "traps", "rings", "random", "maze", "rooms", "city")
VARIANTS = ((0.5, 8), (0.5, 0), (0.3, 8))  # (corridor threshold, bands outside; 0 = raw)


def compare(name: str, tasks, planner: Planner, ref: Planner) -> str:
    """One line: the raw PPM and each corridor variant on ``tasks``."""
    s = np.array([t.start for t in tasks])
    g = np.array([t.goal for t in tasks])
    grids = [np.asarray(t.grid, bool) for t in tasks]
    base = ref.plan_batch(grids, s, g)
    ppm = planner.predict(grids, s, g)
    line = f"{name:14s} n={len(tasks):4d}"
    runs = [("raw", list(ppm))] + [
        (f"corridor {th:g}/{lv}", [corridor_score(m, th, 1, lv) for m in ppm])
        for th, lv in VARIANTS]
    for label, maps in runs:
        res = planner.plan_batch(grids, s, g, maps)
        e = np.mean([b.expansions / a.expansions for a, b in zip(base, res, strict=True)])
        c = np.mean([b.cost / a.cost for a, b in zip(base, res, strict=True)])
        line += f" | {label} {100 * e:.1f}% / {100 * c:.2f}%"
    return line


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", default="data/tmp")
    ap.add_argument("--tmp", type=int, default=600)
    ap.add_argument("--threads", type=int, default=1)
    args = ap.parse_args()
    import torch

    torch.set_num_threads(args.threads)
    planner = Planner.from_pretrained("gbfs-ppm", safeguard=False, precision="fp32")
    ref = Planner.from_pretrained("astar")
    for fam in FAMILIES:
        print(compare(f"{fam}@64", family_tasks(fam, 64, 4, 6), planner, ref), flush=True)
    if args.tmp:
        ds = open_dataset(args.data, "test")
        idx = select_tasks(np.asarray(ds.tasks["hardness"]), min_hardness=1.05,
                           limit=args.tmp, seed=0)
        print(compare(f"tmp{args.tmp}", LazyTasks(ds, idx), planner, ref), flush=True)


if __name__ == "__main__":
    main()
