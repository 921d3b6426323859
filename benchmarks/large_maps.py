"""Learned guidance on MovingAI maps at native size: the candidate methods side by side.

For each map, the longest ``--buckets`` scen buckets (``--per-bucket`` tasks each), no
corner cutting: A* as the reference, then GBFS+PPM and FS+PPM guided by

* ``native``: the network on the whole map (what transpath did before the pyramid);
* ``pyramid``: :mod:`transpath.planning.pyramid` as shipped: the top route is A* on the map's
  block graph;

(the variants ``pyramid+network`` and ``pyramid-pooled`` of earlier sessions lost and were
removed from the product; their numbers are in docs/results)

and prints per map and per class (city, game, ...) the mean expansions and cost ratios
to A* (%, coarse-route expansions included), the guidance and search ms per task, and
the peak resident memory of the process. ``native`` is skipped on maps above
``--native-max`` cells a side (its attention grows with the square of the cells).

    python benchmarks/large_maps.py --threads 1 [--weights W.safetensors] [--maps a,b]
        [--methods native,pyramid]
"""

from __future__ import annotations

import argparse
import resource
import time

import numpy as np
import torch

from transpath.evaluate.movingai import map_class, resolve_scen, scen_tasks
from transpath.evaluate.ood import resolve_map
from transpath.planning.planners import Planner
from transpath.search import search_batch

DEFAULT_MAPS = ("Berlin_1_256,Boston_0_256,Paris_1_256,AR0011SR,BigGameHunters,brc202d,"
                "den001d,arena,maze512-32-0,random512-25-0,8room_000")


class NativePlanner(Planner):
    """The PPM network run on the whole map, as on 64x64 maps (not shipped)."""

    def uses_pyramid(self, shape: tuple[int, int]) -> bool:
        return False


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--maps", default=DEFAULT_MAPS)
    ap.add_argument("--methods", default="native,pyramid")
    ap.add_argument("--weights", default=None, help="PPM weights (default: shipped)")
    ap.add_argument("--buckets", type=int, default=2)
    ap.add_argument("--per-bucket", type=int, default=10)
    ap.add_argument("--native-max", type=int, default=256)
    ap.add_argument("--threads", type=int, default=1)
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    bad = [m for m in args.methods.split(",") if m not in ("native", "pyramid")]
    if bad:
        raise SystemExit(f"--methods: unknown {bad}; choose from native, pyramid")
    methods = args.methods.split(",")
    planners = {}
    for m in methods:
        for name in ("gbfs-ppm", "focal-ppm"):
            cls = NativePlanner if m == "native" else Planner
            planners[(m, name)] = cls.from_pretrained(
                name, args.weights, precision="bf16", corner_cutting=False)
    rows: dict[tuple[str, str, str], list[tuple[float, float, float, float]]] = {}
    print(f"weights: {planners[(methods[0], 'gbfs-ppm')].weights_source}; "
          f"{args.threads} torch thread(s)")
    for name in args.maps.split(","):
        path = resolve_map(name)
        tasks = scen_tasks(path, resolve_scen(path), buckets=args.buckets,
                           per_bucket=args.per_bucket)
        grid = tasks[0].grid
        s = np.array([t.start for t in tasks])
        g = np.array([t.goal for t in tasks])
        ref = search_batch("astar", [grid] * len(tasks), s, g, corner_cutting=False)
        a_exp = np.array([r.expansions for r in ref], float)
        a_cost = np.array([r.cost for r in ref])
        line = f"{path.stem:16s} {grid.shape[0]}x{grid.shape[1]} A* {a_exp.mean():8.0f} exp"
        print(line, flush=True)
        for m in methods:
            if m == "native" and max(grid.shape) > args.native_max:
                continue
            maps = guide = None
            net = 0.0
            for pname in ("gbfs-ppm", "focal-ppm"):
                p = planners[(m, pname)]
                if maps is None:  # one guidance for both searches
                    t0 = time.perf_counter()
                    maps, _, guide = p.predict_timed([grid] * len(tasks), s, g)
                    net = (time.perf_counter() - t0) / len(tasks)
                t0 = time.perf_counter()
                res = p.plan_batch([grid] * len(tasks), s, g, maps, guide_expansions=guide)
                srch = (time.perf_counter() - t0) / len(tasks)
                ex = float(np.mean([r.expansions for r in res] / a_exp))
                co = float(np.mean([r.cost for r in res] / a_cost))
                rows.setdefault((map_class(path.stem), m, pname), []).append(
                    (ex, co, net, srch))
                print(f"  {m:14s} {pname:9s} exp {100 * ex:6.1f}%  cost {100 * co:6.2f}%  "
                      f"guidance {1000 * net:7.1f} ms  search {1000 * srch:6.2f} ms", flush=True)
    print("\n| class | method | planner | maps | expansions vs A* | cost vs A* | "
          "guidance ms | search ms |")
    print("|---|---|---|---:|---:|---:|---:|---:|")
    for (c, m, pname), v in sorted(rows.items()):
        a = np.array(v)
        print(f"| {c} | {m} | {pname} | {len(a)} | {100 * a[:, 0].mean():.1f}% | "
              f"{100 * a[:, 1].mean():.2f}% | {1000 * a[:, 2].mean():.1f} | "
              f"{1000 * a[:, 3].mean():.2f} |")
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"\npeak resident memory of this process: {peak:.0f} MiB")


if __name__ == "__main__":
    main()
