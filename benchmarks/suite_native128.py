"""128x128 maps: the PPM network run on the whole map ("native") vs through the pyramid
(64x64 windows, the default), side by side on the generalisation suite's 128 tables.

    python benchmarks/suite_native128.py [--weights FILE] [--maps-per-family 4]

Prints expansions and cost vs A* per family for gbfs-ppm and focal-ppm, both ways.
"""

from __future__ import annotations

import argparse

import numpy as np

from transpath.data.families import FAMILIES
from transpath.evaluate import evaluate_planners
from transpath.evaluate.suite import family_tasks
from transpath.planning.planners import Planner


class NativePlanner(Planner):
    """The PPM network run on the whole map, as on 64x64 maps (the product guides maps
    larger than one tile through the pyramid; this variant lost, docs/results)."""

    def uses_pyramid(self, shape: tuple[int, int]) -> bool:
        return False


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--weights", default=None, help="ppm .safetensors (default: shipped)")
    ap.add_argument("--maps-per-family", type=int, default=4)
    ap.add_argument("--tasks-per-map", type=int, default=6)
    ap.add_argument("--size", type=int, default=128)
    ap.add_argument("--threads", type=int, default=1)
    args = ap.parse_args()
    import torch

    torch.set_num_threads(args.threads)
    planners = {"astar": Planner("astar")}
    for name in ("gbfs-ppm", "focal-ppm"):
        for how in ("pyramid", "native"):
            cls = NativePlanner if how == "native" else Planner
            planners[f"{name} {how}"] = cls.from_pretrained(name, args.weights)
    rows = []
    totals: dict[str, list[float]] = {k: [] for k in planners}
    costs: dict[str, list[float]] = {k: [] for k in planners}
    for fam in FAMILIES:
        tasks = family_tasks(fam, args.size, args.maps_per_family, args.tasks_per_map)
        ev = evaluate_planners(tasks, planners, n_examples=0, progress=False, desc=fam)
        cells = [fam]
        for k in list(planners)[1:]:
            r = ev.ratios(k)
            totals[k] += list(r["expansions_ratio"])
            costs[k] += list(r["cost_ratio"])
            cells.append(f"{r['expansions_ratio'].mean():.1f} ({r['cost_ratio'].mean():.1f})")
        rows.append(cells)
    head = ["family"] + list(planners)[1:]
    print(f"expansions % of A* (cost %), {args.size}x{args.size}, "
          f"weights {args.weights or 'shipped'}")
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for r in rows:
        print("| " + " | ".join(r) + " |")
    print("| **overall** | " + " | ".join(
        f"{np.mean(totals[k]):.1f} ({np.mean(costs[k]):.1f})" for k in list(planners)[1:]) + " |")


if __name__ == "__main__":
    main()
