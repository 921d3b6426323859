"""Benchmark: Jump Point Search against our A*, side by side, per MovingAI map.

Tasks: the two longest ``.scen`` buckets of each map (``--buckets``), all their lines.
Before timing, every task is checked: JPS's cost equals A*'s (1e-9) and, without corner
cutting (the scen rule), A*'s equals the file's optimal length. Timed in this process,
single-threaded, ``--reps`` rotating repetitions, median, CPU ms per query (process
time: robust to other jobs on the core, see :func:`timed`):

* ``A* batch`` / ``JPS batch``: one ``search_batch`` call for the map's tasks (the
  per-grid setup -- A*'s legal-move table, JPS's grid encoding -- included);
* ``A* call`` / ``JPS call``: one ``astar`` / ``jps`` call per task (the per-call
  checks and content-keyed caches included);
* ``JPS+ batch``: ``search_batch("jps_plus")`` with the map's jump table already kept
  (it is kept by content across calls), the table's build timed apart (once per map:
  ``pad_grid`` + ``jump_table``), and the number of queries on one map after which
  JPS+ with its table beats online JPS.

Expansions: A*'s nodes expanded; JPS's jump points expanded, with the cells its jumps
scanned beside them (the package docstring of :mod:`transpath.search`).

    OMP_NUM_THREADS=1 NUMBA_NUM_THREADS=1 taskset -c 0 python benchmarks/jps.py

``--maps`` picks maps (default: the 256x256 city maps and the 512x512 game maps of
issue 27); ``--corner-cutting`` times the other move rule; ``--json FILE`` writes the
numbers.
"""

from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "NUMBA_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import argparse  # noqa: E402
import gc  # noqa: E402
import json  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

import transpath.search as S  # noqa: E402
from transpath.io.movingai import read_map, read_scen  # noqa: E402
from transpath.search import _jps as J  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("TRANSPATH_SHARED_DATA", ROOT.parent / "shared" / "data"))
MAPS = ("Berlin_1_256", "Boston_0_256", "Paris_1_256", "AR0011SR", "BigGameHunters",
        "brc202d")


def timed(fns: dict, n: int, reps: int) -> dict[str, float]:
    """Median CPU seconds per query of each zero-argument callable, rotating their order.

    CPU time of this process, not wall time: on a shared core the wall time of a short
    call depends on whether another process took the core meanwhile, which favours
    short calls; CPU time does not (other processes still cost cache misses)."""
    names = list(fns)
    times: dict[str, list[float]] = {k: [] for k in names}
    for r in range(reps):
        for name in names[r % len(names):] + names[:r % len(names)]:
            gc.collect()
            gc.disable()
            t0 = time.process_time()
            fns[name]()
            times[name].append((time.process_time() - t0) / n)
            gc.enable()
    return {k: statistics.median(v) for k, v in times.items()}


def table_builder(grid: np.ndarray, cc: bool):
    """A callable building JPS+'s padded grid and jump table of ``grid`` straight on the
    kernels (what ``jps_plus`` pays on a map's first query, before it keeps the table)."""
    h, w = grid.shape
    flat = grid.ravel()
    pg = np.empty((h + 2) * (w + 2), np.uint8)
    dist = np.empty(((h + 2) * (w + 2), 8), np.int32)

    def build() -> None:
        J.pad_grid(flat, h, w, pg)
        J.jump_table(pg, h, w, cc, dist)
    return build


def run_map(name: str, buckets: int, cc: bool, reps: int) -> dict:
    mp = SHARED / "movingai" / "maps" / f"{name}.map"
    grid = read_map(mp)
    entries = read_scen(SHARED / "movingai" / "scen" / f"{name}.map.scen")
    keep = sorted({e.bucket for e in entries})[-buckets:]
    entries = [e for e in entries if e.bucket in keep]
    starts = np.array([e.start for e in entries], np.int64)
    goals = np.array([e.goal for e in entries], np.int64)
    pairs = [(tuple(map(int, a)), tuple(map(int, b))) for a, b in zip(starts, goals, strict=True)]
    n = len(entries)
    fns = {
        "A* batch": lambda: S.search_batch("astar", grid, starts, goals, corner_cutting=cc),
        "JPS batch": lambda: S.search_batch("jps", grid, starts, goals, corner_cutting=cc),
        "A* call": lambda: [S.astar(grid, s, t, corner_cutting=cc) for s, t in pairs],
        "JPS call": lambda: [S.jps(grid, s, t, corner_cutting=cc) for s, t in pairs],
    }
    fns["JPS+ batch"] = lambda: S.search_batch("jps_plus", grid, starts, goals,
                                               corner_cutting=cc)
    build = table_builder(grid, cc)
    for fn in (*fns.values(), build):  # warm: dispatch, caches, page faults
        fn()
    a = fns["A* batch"]()
    j = fns["JPS batch"]()
    jc = fns["JPS call"]()
    for x, y, z in zip(a, j, jc, strict=True):
        if x.found != y.found or not abs(x.cost - y.cost) <= 1e-9 or y.cost != z.cost:
            raise SystemExit(f"{name}: JPS cost {y.cost!r} differs from A*'s {x.cost!r}")
    p = fns["JPS+ batch"]()
    if [(r.found, r.cost) for r in p] != [(r.found, r.cost) for r in j]:
        raise SystemExit(f"{name}: JPS+ costs differ from JPS's")
    checks = ["JPS cost = A* cost (1e-9)", "JPS+ cost = JPS cost"]
    if not cc:
        bad = [e for e, r in zip(entries, a, strict=True) if not e.matches(r.cost)]
        if bad:
            raise SystemExit(f"{name}: {len(bad)} A* costs differ from the .scen optimum")
        checks.append("A* = .scen optimum")
    t = timed({**fns, "JPS+ table": build}, n, reps)
    t["JPS+ table"] *= n  # once per map, not per query
    return {"map": name, "shape": list(grid.shape), "buckets": keep, "n": n, "checked": checks,
            "astar_expansions": float(np.mean([r.expansions for r in a])),
            "jps_expansions": float(np.mean([r.expansions for r in j])),
            "jps_scanned": float(np.mean([r.scanned for r in j])),
            "jps_plus_expansions": float(np.mean([r.expansions for r in p])),
            "ms_per_query": {k: 1e3 * v for k, v in t.items()}}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--maps", default=",".join(MAPS))
    ap.add_argument("--buckets", type=int, default=2, help="the longest N buckets per map")
    ap.add_argument("--reps", type=int, default=7)
    ap.add_argument("--corner-cutting", action="store_true")
    ap.add_argument("--json", type=Path)
    args = ap.parse_args()
    S.warmup()
    cc = bool(args.corner_cutting)
    print(f"transpath.search from {Path(S.__file__).parent}; corner cutting "
          f"{'allowed' if cc else 'forbidden'}; load {os.getloadavg()[0]:.2f}; "
          f"cpus {sorted(os.sched_getaffinity(0))}; median of {args.reps} reps")
    head = (f"{'map':<15} {'size':>7} {'n':>3} {'A* exp':>8} {'JPS exp':>7} {'JPS scan':>9} "
            f"{'A* ms':>7} {'JPS ms':>7} {'A*/JPS':>6} {'A* call':>7} {'JPS call':>8} "
            f"{'ratio':>6} {'JPS+ ms':>7} {'A*/JPS+':>7} {'table ms':>8} {'even':>5}")
    print("\n" + head)
    rows = []
    for name in args.maps.split(","):
        r = run_map(name.strip(), args.buckets, cc, args.reps)
        rows.append(r)
        t = r["ms_per_query"]
        gain = t["JPS batch"] - t["JPS+ batch"]
        even = f"{t['JPS+ table'] / gain:5.0f}" if gain > 0 else f"{'never':>5}"
        print(f"{r['map']:<15} {'x'.join(map(str, r['shape'])):>7} {r['n']:>3} "
              f"{r['astar_expansions']:8.0f} {r['jps_expansions']:7.0f} "
              f"{r['jps_scanned']:9.0f} {t['A* batch']:7.3f} {t['JPS batch']:7.3f} "
              f"{t['A* batch'] / t['JPS batch']:5.1f}x {t['A* call']:7.3f} "
              f"{t['JPS call']:8.3f} {t['A* call'] / t['JPS call']:5.1f}x "
              f"{t['JPS+ batch']:7.3f} {t['A* batch'] / t['JPS+ batch']:6.1f}x "
              f"{t['JPS+ table']:8.2f} {even}", flush=True)
    print("\nms: CPU milliseconds per query (median of the reps); A*/JPS: A* batch / JPS batch "
          "(same run, same tasks); call: one astar / jps call per task and its ratio; "
          "exp: expansions per query (JPS: jump points); scan: cells JPS's jumps scanned; "
          "JPS+ ms: per query with the map's jump table built; table ms: building it (padding "
          "+ 8 sweeps, once per map); even: queries on one map after which JPS+ (table "
          "included) beats JPS batch")
    if args.json:
        args.json.write_text(json.dumps({"corner_cutting": cc, "maps": rows}, indent=1))


if __name__ == "__main__":
    main()
