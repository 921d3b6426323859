"""Compare candidate PPM ground-truth definitions (transpath.data.groundtruth.PPM_COSTS).

(a) Against the official TransPath ground truth on the nine example tasks
    (../shared/data/transpath_examples/heatmap_<i>_f.xml): size of the >= 0.95
    tunnel, IoU / precision / recall vs the official tunnel, MSE of the training
    targets (values < 0.95 set to 0) and MSE of the full maps.
(b) Oracle rows: expansions of GBFS and Focal Search (w = 2) guided by each
    candidate (and by the official map on the nine tasks) as a share of A*'s
    expansions, and the cost ratio, on the nine tasks and on tasks of a small TMP
    test set rebuilt from the MP test maps (hardness >= 1.05).

Usage: OMP_NUM_THREADS=1 python benchmarks/ppm_groundtruth.py [--tasks 200] [--seed 0]
"""

from __future__ import annotations

import argparse
import heapq
import math
import time
from pathlib import Path

import numpy as np

from transpath.data import groundtruth as G
from transpath.grid import SQRT2, octile

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared" / "data"


def read_example(path: Path):
    """(grid, start, goal, heatmap) of an official example file."""
    try:
        from transpath.io.transpath_xml import read_transpath_xml

        return read_transpath_xml(path)
    except ImportError:  # pragma: no cover - fallback while io is missing
        import xml.etree.ElementTree as ET

        r = ET.parse(path).getroot()
        m = r.find("map")
        grid = np.array([[int(v) for v in row.text.split()] for row in m.find("grid")], bool)
        hm = np.array([[float(v) for v in row.text.split()]
                       for row in r.find("heatmap").find("grid")])
        f = lambda k: int(m.find(k).text)  # noqa: E731
        return grid, (f("starty"), f("startx")), (f("goaly"), f("goalx")), hm


# --------------------------------------------------------------------------- searches
# Reference best-first searches (heapq). Prefer transpath.search when it has them.

_MOVES = [(-1, 0, 1.0), (1, 0, 1.0), (0, -1, 1.0), (0, 1, 1.0),
          (-1, -1, SQRT2), (-1, 1, SQRT2), (1, -1, SQRT2), (1, 1, SQRT2)]


def _nbrs(grid, r, c, cc):
    h, w = grid.shape
    for dr, dc, cost in _MOVES:
        nr, nc = r + dr, c + dc
        if 0 <= nr < h and 0 <= nc < w and not grid[nr, nc]:
            if dr and dc and not cc and (grid[nr, c] or grid[r, nc]):
                continue
            yield nr, nc, cost


def _best_first(grid, start, goal, key, cc=True):
    """Generic best-first search: key(g, h, score_cell) -> priority tuple; returns (cost, exp)."""
    g = {start: 0.0}
    closed = set()
    cnt = 0
    heap = [(*key(0.0, octile(start, goal), start), 0, start)]
    exp = 0
    while heap:
        *_, u = heapq.heappop(heap)
        if u in closed:
            continue
        closed.add(u)
        exp += 1
        if u == goal:
            return g[u], exp
        for nr, nc, cost in _nbrs(grid, u[0], u[1], cc):
            v = (nr, nc)
            ng = g[u] + cost
            if ng < g.get(v, math.inf) - 1e-12:
                g[v] = ng
                closed.discard(v)
                cnt += 1
                heapq.heappush(heap, (*key(ng, octile(v, goal), v), cnt, v))
    return math.inf, exp


def astar(grid, s, t):
    return _best_first(grid, s, t, lambda g, h, v: (g + h, -g))


def gbfs(grid, s, t, score):
    return _best_first(grid, s, t, lambda g, h, v: (-score[v], g + h, -g))


def focal(grid, s, t, score, w=2.0, cc=True):
    """Focal search: OPEN by f, FOCAL = open nodes with f <= w * f_min by higher score."""
    g = {s: 0.0}
    closed = set()
    open_f: list = [(octile(s, t), s)]  # all open entries (lazy)
    pending: list = [(octile(s, t), s)]  # open, not yet in focal (lazy)
    focal_h: list = []
    in_open = {s: octile(s, t)}
    exp = 0
    cnt = 0
    while in_open:
        while open_f and in_open.get(open_f[0][1]) != open_f[0][0]:
            heapq.heappop(open_f)
        fmin = open_f[0][0]
        while pending and pending[0][0] <= w * fmin + 1e-12:
            f, v = heapq.heappop(pending)
            if in_open.get(v) == f:
                cnt += 1
                heapq.heappush(focal_h, (-score[v], f, -g[v], cnt, v, f))
        while True:
            *_, u, fu = heapq.heappop(focal_h)
            if in_open.get(u) == fu:
                break
        del in_open[u]
        closed.add(u)
        exp += 1
        if u == t:
            return g[u], exp
        for nr, nc, cost in _nbrs(grid, u[0], u[1], cc):
            v = (nr, nc)
            ng = g[u] + cost
            if ng < g.get(v, math.inf) - 1e-12:
                g[v] = ng
                closed.discard(v)
                f = ng + octile(v, t)
                in_open[v] = f
                heapq.heappush(open_f, (f, v))
                heapq.heappush(pending, (f, v))
    return math.inf, exp


ENGINE = {"astar": astar, "gbfs": gbfs, "focal": focal}


def use_transpath_search() -> None:
    """Switch the oracle rows to transpath.search (the library's planners' engine)."""
    from transpath import search as S

    def wrap(f):
        def run(*a):
            r = f(*[np.asarray(x) if isinstance(x, np.ndarray) else x for x in a])
            return r.cost, r.expansions
        return run

    ENGINE["astar"] = wrap(S.astar)
    ENGINE["gbfs"] = wrap(S.gbfs)
    ENGINE["focal"] = wrap(S.focal_search)


def oracle_rows(tasks, maps_by_name):
    """{name: (gbfs exp share, gbfs cost ratio, focal exp share, focal cost ratio)}."""
    astar, gbfs, focal = ENGINE["astar"], ENGINE["gbfs"], ENGINE["focal"]
    base = [astar(grid, s, t) for grid, s, t in tasks]
    a_exp = sum(b[1] for b in base)
    rows = {}
    for name, maps in maps_by_name.items():
        ge = fe = 0
        gc = fc = 0.0
        for (grid, s, t), m, (ac, _) in zip(tasks, maps, base, strict=True):
            c1, e1 = gbfs(grid, s, t, m)
            c2, e2 = focal(grid, s, t, m)
            ge += e1
            fe += e2
            gc += c1 / ac
            fc += c2 / ac
        n = len(tasks)
        rows[name] = (ge / a_exp, gc / n, fe / a_exp, fc / n)
    return rows


# --------------------------------------------------------------------------- TMP test tasks


def tmp_test_tasks(n_tasks: int, seed: int):
    from transpath.data.tmp import tile

    rng = np.random.default_rng(seed)
    pool = []
    for f in sorted((SHARED / "mp").glob("*_032_moore_c8.npz")):
        pool.append(np.load(f)["arr_8"] == 0)
    pool = np.concatenate(pool)
    tasks = []
    while len(tasks) < n_tasks:
        grid = tile(pool[rng.choice(len(pool), 4, replace=False)])
        for s, t, dist in G.sample_tasks(grid, 10, rng):
            if dist[s[0] * 64 + s[1]] / octile(s, t) >= 1.05 and len(tasks) < n_tasks:
                tasks.append((grid, s, t))
    return tasks


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--tasks", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--engine", choices=["reference", "transpath"], default="reference",
                    help="searches: this script's heapq reference or transpath.search")
    args = ap.parse_args()
    if args.engine == "transpath":
        use_transpath_search()
    print(f"search engine: {args.engine}")
    t0 = time.perf_counter()
    names = list(G.PPM_COSTS)

    ex = [read_example(SHARED / "transpath_examples" / f"heatmap_{i}_f.xml") for i in range(9)]
    print("(a) vs the official ground truth, 9 example tasks (means; per-task tunnel sizes)")
    print(f"{'definition':18s} {'tunnel':>7s} {'IoU':>5s} {'prec':>5s} {'rec':>5s} "
          f"{'MSE tgt':>8s} {'MSE full':>8s}  tunnel sizes")
    off_sizes = [int((hm >= 0.95).sum()) for *_, hm in ex]
    print(f"{'official':18s} {np.mean(off_sizes):7.1f} {'':5s} {'':5s} {'':5s} {'':8s} {'':8s}  {off_sizes}")
    maps_by_name = {"official": [np.where(hm >= 0.95, hm, 0.0) for *_, hm in ex]}
    for name in names:
        rows, sizes, maps = [], [], []
        for grid, s, t, hm in ex:
            p = G.ppm_map(grid, s, t, ppm_costs=name)
            full = G.ppm_map(grid, s, t, ppm_costs=name, threshold=0.0)
            P, T = p >= 0.95, hm >= 0.95
            tgt = np.where(T, hm, 0.0)
            rows.append(((P & T).sum() / (P | T).sum(), (P & T).sum() / P.sum(),
                         (P & T).sum() / T.sum(), ((p - tgt) ** 2).mean(),
                         ((full - hm) ** 2).mean()))
            sizes.append(int(P.sum()))
            maps.append(p)
        m = np.mean(rows, axis=0)
        maps_by_name[name] = maps
        print(f"{name:18s} {np.mean(sizes):7.1f} {m[0]:5.2f} {m[1]:5.2f} {m[2]:5.2f} "
              f"{m[3]:8.4f} {m[4]:8.4f}  {sizes}")

    def show(rows):
        print(f"{'guide':18s} {'GBFS exp/A*':>11s} {'GBFS cost':>9s} {'Focal exp/A*':>12s} {'Focal cost':>10s}")
        for name, (ge, gc, fe, fc) in rows.items():
            print(f"{name:18s} {ge:11.1%} {gc:9.2%} {fe:12.1%} {fc:10.2%}")

    print("\n(b1) oracle rows, 9 example tasks")
    show(oracle_rows([(g, s, t) for g, s, t, _ in ex], maps_by_name))

    tasks = tmp_test_tasks(args.tasks, args.seed)
    maps2 = {name: [G.ppm_map(g, s, t, ppm_costs=name) for g, s, t in tasks] for name in names}
    print(f"\n(b2) oracle rows, {len(tasks)} rebuilt TMP test tasks (MP test maps, hardness >= 1.05)")
    show(oracle_rows(tasks, maps2))
    print(f"\n[{time.perf_counter() - t0:.0f} s]")


if __name__ == "__main__":
    main()
