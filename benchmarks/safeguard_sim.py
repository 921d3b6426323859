"""Simulate expansion-budget safeguards for the learned planners from per-task counts.

For every task of the generalisation suite (``transpath evaluate-suite``'s task sets) and
of a TMP split sample, it records A*'s expansions ``A``, the learned planner's ``L``, the
octile distance ``d`` and the network's own estimate of the path length ``P``:

* PPM planners: the summed PPM over the free cells (the expected number of path cells);
* WA*+CF: ``octile(start, goal) / cf(start)`` (the cf map's estimate of h*(start));
* A*+HL: the predicted h*(start).

Budget rules ``B = max(floor, k * X)`` with ``X`` = ``d`` (geometric) or ``max(d, P)``
(confidence), and two fallbacks when ``L > B``:

* restart: A* from scratch, ``T = B + A`` (the only fallback modelled here).

Prints, per planner and group, the mean of ``T / A`` (the benchmark's expansions ratio),
its maximum, and the share of tasks the budget trips. Pure simulation: nothing is
timed and no planner is changed.

Usage: TRANSPATH_MOVINGAI_DIR=... python benchmarks/safeguard_sim.py [--maps-per-family 4]
       [--tasks-per-map 6] [--movingai-tasks 24] [--tmp data/tmp --tmp-tasks 1000]
       [--planners gbfs-ppm,focal-ppm,wastar-cf,astar-hl] [--weights-dir DIR]
"""

from __future__ import annotations

import argparse
from collections import defaultdict

import numpy as np

from transpath.data.families import FAMILIES
from transpath.evaluate.suite import MOVINGAI_CLASSES, suite_task_sets
from transpath.planning.planners import Planner, planner_spec

SQRT2 = 2 ** 0.5


def octile(a, b) -> float:
    dr, dc = abs(a[0] - b[0]), abs(a[1] - b[1])
    return max(dr, dc) + (SQRT2 - 1) * min(dr, dc)


def estimate(mode: str, grid: np.ndarray, start, goal, pmap: np.ndarray) -> float:
    """The network's path-length estimate (cells or cost units) for one task."""
    if mode == "ppm":
        return float(pmap[~grid].sum())
    if mode == "cf":
        return octile(start, goal) / max(float(pmap[start]), 1e-3)
    return float(pmap[start])  # h


def tmp_tasks(folder: str, n: int, seed: int = 0):
    from transpath.data.dataset import TaskDataset

    ds = TaskDataset(folder, "test")
    idx = np.random.default_rng(seed).permutation(len(ds))
    out = []
    for i in idx:
        t = ds[int(i)]
        if t.hardness >= 1.05:
            out.append(t)
        if len(out) == n:
            break
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--maps-per-family", type=int, default=4)
    ap.add_argument("--tasks-per-map", type=int, default=6)
    ap.add_argument("--movingai-tasks", type=int, default=24)
    ap.add_argument("--sizes", default="64,128")
    ap.add_argument("--tmp", default=None)
    ap.add_argument("--tmp-tasks", type=int, default=1000)
    ap.add_argument("--planners", default="gbfs-ppm,focal-ppm,wastar-cf,astar-hl")
    ap.add_argument("--weights-dir", default=None)
    ap.add_argument("--ks", default="4,8,16,32")
    args = ap.parse_args()
    sets = suite_task_sets(families=FAMILIES, movingai=tuple(MOVINGAI_CLASSES),
                           sizes=[int(s) for s in args.sizes.split(",")],
                           maps_per_family=args.maps_per_family,
                           tasks_per_map=args.tasks_per_map,
                           movingai_tasks_per_class=args.movingai_tasks, seed=0,
                           corner_cutting=True, log=print)
    groups = [(kind, name, [(t.grid, t.start, t.goal) for t in tasks])
              for kind, name, tasks in sets]
    if args.tmp:
        groups.append(("tmp", "tmp", [(t.grid, t.start, t.goal)
                                      for t in tmp_tasks(args.tmp, args.tmp_tasks)]))
    astar = Planner("astar")
    ks = [float(k) for k in args.ks.split(",")]
    for name in args.planners.split(","):
        from transpath.planning.network import weights_in_dir

        spec = planner_spec(name)
        w = weights_in_dir(args.weights_dir, spec.mode) if args.weights_dir else None
        planner = Planner.from_pretrained(name, w, device="cpu")
        rows: dict[str, list[tuple[float, float, float, float]]] = defaultdict(list)
        for kind, gname, tasks in groups:
            grids = [t[0] for t in tasks]
            s = np.array([t[1] for t in tasks])
            g = np.array([t[2] for t in tasks])
            ref = astar.plan_batch(grids, s, g)
            got = planner.plan_batch(grids, s, g)
            for (grid, st, gl), a, r in zip(tasks, ref, got, strict=True):
                p = estimate(spec.mode, grid, tuple(st), tuple(gl), r.predicted)
                rec = (float(a.expansions), float(r.expansions), octile(st, gl), p)
                for key in dict.fromkeys((kind, gname, "overall" if kind != "tmp" else kind)):
                    rows[key].append(rec)
        print(f"\n## {name}  (mean T/A %, max T/A, tripped %)")
        head = "| group | n | none |" + "".join(
            f" d x{k:g} | conf x{k:g} |" for k in ks)
        print(head)
        print("|---|---:|---:|" + "---:|---:|" * len(ks))
        for gname in ["tmp", "overall", "train-families", "heldout-families", "movingai",
                      *[n for _, n, _ in groups if n != "tmp"]]:
            if gname not in rows:
                continue
            arr = np.array(rows[gname])
            A, L, d, P = arr.T
            cells = [f"{100 * np.mean(L / A):.1f} ({np.max(L / A):.1f})"]
            for k in ks:
                for X in (d, np.maximum(d, P)):
                    B = np.maximum(64.0, k * X)
                    trip = L > B
                    T = np.where(trip, B + A, L)
                    cells.append(f"{100 * np.mean(T / A):.1f} ({np.max(T / A):.1f}, "
                                 f"{100 * trip.mean():.0f}%)")
            print(f"| {gname} | {len(arr)} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
