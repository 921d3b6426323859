"""The built-in example map's 12 scen tasks (corner cutting allowed): totals per planner.

Prints, per planner, the total expansions and their share of A*'s, the total cost against
A*'s, and the worst task's cost ratio -- the README's "example map" row. Planners are
given as for ``transpath evaluate --planners`` (``NAME``, ``NAME@FILE``, ``NAME@official``;
the official weights need ``transpath weights fetch-official`` first).

Usage: python benchmarks/example_map.py [--planners gbfs-ppm,focal-ppm,wastar-cf,astar-hl,
       gbfs-ppm@official,...] [--precision fp32]
"""

from __future__ import annotations

import argparse

import numpy as np

from transpath.assets import example_map, example_scen
from transpath.io import read_map, read_scen
from transpath.planning.planners import Planner, resolve_planner

DEFAULT = ("wastar,wastar-cf,astar-hl,focal-ppm,gbfs-ppm,"
           "wastar-cf@official,focal-ppm@official,gbfs-ppm@official")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--planners", default=DEFAULT)
    ap.add_argument("--precision", default="fp32")
    args = ap.parse_args()
    grid = read_map(example_map())
    tasks = read_scen(example_scen())
    starts = np.array([t.start for t in tasks])
    goals = np.array([t.goal for t in tasks])
    grids = [grid] * len(tasks)
    ref = Planner("astar").plan_batch(grids, starts, goals)
    exp_a = sum(r.expansions for r in ref)
    cost_a = sum(r.cost for r in ref)
    print(f"example map, {len(tasks)} tasks, corner cutting allowed; A*: {exp_a} expansions, "
          f"cost {cost_a:.2f}")
    print("| planner | expansions (% of A*) | cost vs A* | worst task cost |")
    print("|---|---:|---:|---:|")
    for name in args.planners.split(","):
        if "@" in name:
            base, weights = name.split("@", 1)
            planner = resolve_planner(base, weights, device="cpu", precision=args.precision)
        else:
            planner = resolve_planner(name, device="cpu", precision=args.precision)
        got = planner.plan_batch(grids, starts, goals)
        assert all(r.found for r in got), name
        exp = sum(r.expansions for r in got)
        cost = sum(r.cost for r in got)
        worst = max(r.cost / a.cost for r, a in zip(got, ref, strict=True))
        print(f"| {name} | {exp} ({100 * exp / exp_a:.1f}%) | {100 * cost / cost_a:.2f}% | "
              f"{worst:.3f}x |")


if __name__ == "__main__":
    main()
