"""Benchmark: transpath's compiled A* vs python-tcod's Pathfinder on the same queries.

Both use the MovingAI move rule (8-connected, cardinal 1, diagonal sqrt(2), no
corner cutting). tcod works with integer costs, so its edges cost 10000 / 14142
(and its heuristic uses the same lower bounds); each tcod path is re-costed
exactly with :func:`transpath.grid.path_cost` and must match our optimal cost to
1e-4 relative before any time is reported.

Cases: (a) 64x64, 30% random obstacles; (b) 512x512, 30% random; (c) a 512x512
MovingAI maze (``maze512-*.map`` under the shared data, skipped if absent).
Queries: random pairs of free cells in the largest connected component.
Also times the first ``astar`` call in a fresh process (numba cache warm).

Run: ``OMP_NUM_THREADS=1 NUMBA_NUM_THREADS=1 python benchmarks/search.py [--queries N]``
"""

from __future__ import annotations

import argparse
import glob
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy import ndimage

from transpath.grid import path_cost
from transpath.search import astar, warmup

ROOT = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("TRANSPATH_SHARED_DATA", ROOT.parent / "shared" / "data"))
SCALE_C, SCALE_D = 10000, 14142


def tcod_graph(grid: np.ndarray):
    """A tcod CustomGraph with the no-corner-cutting 8-connected rule."""
    import tcod.path

    free = (~grid).astype(np.int8)
    graph = tcod.path.CustomGraph(grid.shape)
    for dr, dc in ((-1, 0), (1, 0), (0, -1), (0, 1)):
        graph.add_edge((dr, dc), SCALE_C, cost=free)
    h, w = grid.shape
    pad = np.zeros((h + 2, w + 2), np.int8)
    pad[1:-1, 1:-1] = free
    for dr, dc in ((-1, -1), (-1, 1), (1, -1), (1, 1)):
        # both orthogonal neighbours of the move (r, c) -> (r+dr, c+dc) must be free
        cond = pad[1 + dr:h + 1 + dr, 1:-1] & pad[1:-1, 1 + dc:w + 1 + dc]
        graph.add_edge((dr, dc), SCALE_D, cost=free, condition=cond)
    graph.set_heuristic(cardinal=SCALE_C, diagonal=SCALE_D)
    return graph


def tcod_path(graph, start, goal) -> np.ndarray:
    import tcod.path

    pf = tcod.path.Pathfinder(graph)
    pf.add_root(start)
    return pf.path_to(goal)


def queries(grid: np.ndarray, n: int, rng: np.random.Generator) -> list[tuple]:
    """Random (start, goal) pairs inside the largest free component.

    Without corner cutting, connectivity is 4-connectivity (a diagonal step needs
    both orthogonal cells free), hence scipy's default structure."""
    lab, _ = ndimage.label(~grid)
    sizes = np.bincount(lab.ravel())[1:]
    cells = np.argwhere(lab == 1 + int(np.argmax(sizes)))
    pick = rng.integers(0, len(cells), size=(n, 2))
    return [(tuple(map(int, cells[a])), tuple(map(int, cells[b]))) for a, b in pick]


def median_time(fn, reps: int) -> float:
    ts = []
    for _ in range(reps):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts)


def bench_case(name: str, grid: np.ndarray, n: int, reps: int, rng) -> None:
    qs = queries(grid, n, rng)
    graph = tcod_graph(grid)
    for s, g in qs:  # correctness first
        ours = astar(grid, s, g, corner_cutting=False)
        theirs = path_cost(grid, tcod_path(graph, s, g), corner_cutting=False)
        if not (ours.found and abs(ours.cost - theirs) <= 1e-4 * max(1.0, ours.cost)):
            raise SystemExit(f"{name}: cost mismatch {s}->{g}: ours {ours.cost} tcod {theirs}")
    t_ours = [median_time(lambda s=s, g=g: astar(grid, s, g, corner_cutting=False), reps)
              for s, g in qs]
    t_tcod = [median_time(lambda s=s, g=g: tcod_path(graph, s, g), reps) for s, g in qs]
    mo, mt = statistics.median(t_ours), statistics.median(t_tcod)
    tot_o, tot_t = sum(t_ours), sum(t_tcod)
    print(f"{name:<28} {n:>4} queries  ours {mo * 1e3:9.3f} ms  tcod {mt * 1e3:9.3f} ms  "
          f"median ratio tcod/ours {mt / mo:5.2f}  total ratio {tot_t / tot_o:5.2f}")


FRESH_OURS = (
    "import time; t0 = time.perf_counter(); import numpy as np; "
    "from transpath.search import astar; t1 = time.perf_counter(); "
    "g = np.zeros((64, 64), bool); astar(g, (0, 0), (63, 63), corner_cutting=False); "
    "t2 = time.perf_counter(); print(f'{t1 - t0:.3f} {t2 - t1:.3f}')")
# numba's own floor: the first call of a trivial cached function in a fresh process
FRESH_NUMBA = (
    "import sys, time; sys.path.insert(0, sys.argv[1]); t0 = time.perf_counter(); "
    "import _trivial_numba as m; t1 = time.perf_counter(); m.f(1); "
    "t2 = time.perf_counter(); print(f'{t1 - t0:.3f} {t2 - t1:.3f}')")


def _fresh(code: str, *args: str) -> tuple[float, float]:
    env = dict(os.environ, OMP_NUM_THREADS="1", NUMBA_NUM_THREADS="1")
    runs = []
    for _ in range(3):
        out = subprocess.run([sys.executable, "-c", code, *args], capture_output=True,
                             text=True, env=env, check=True).stdout.split()
        runs.append((float(out[0]), float(out[1])))
    return statistics.median(r[0] for r in runs), statistics.median(r[1] for r in runs)


def first_call() -> None:
    _fresh(FRESH_OURS)  # make sure numba's cache is written
    imp, call = _fresh(FRESH_OURS)
    print(f"fresh process: import transpath.search {imp:.3f} s, first astar call {call:.3f} s "
          "(median of 3)")
    with tempfile.TemporaryDirectory() as tmp:
        Path(tmp, "_trivial_numba.py").write_text(
            "from numba import njit\n\n\n@njit(cache=True)\ndef f(x):\n    return x + 1\n")
        _fresh(FRESH_NUMBA, tmp)
        imp, call = _fresh(FRESH_NUMBA, tmp)
    print(f"fresh process, numba floor: import numba {imp:.3f} s, first call of a trivial "
          f"cached function {call:.3f} s")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--queries", type=int, default=30)
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    warmup()
    rng = np.random.default_rng(args.seed)
    bench_case("64x64 random 30%", rng.random((64, 64)) < 0.3, args.queries, args.reps, rng)
    bench_case("512x512 random 30%", rng.random((512, 512)) < 0.3, args.queries, args.reps, rng)
    mazes = sorted(glob.glob(str(SHARED / "movingai" / "maps" / "maze512-*.map")))
    if mazes:
        from transpath.io.movingai import read_map

        bench_case(Path(mazes[0]).name, read_map(mazes[0]), args.queries, args.reps, rng)
    else:
        print("maze512 map not found under", SHARED / "movingai" / "maps", "- skipped")
    first_call()


if __name__ == "__main__":
    main()
