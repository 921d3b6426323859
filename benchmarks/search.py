"""Benchmark: transpath's compiled search vs a tight C++17 A* and python-tcod, same queries.

The C++ reference (``benchmarks/cpp_astar``, built into ``$CPP_ASTAR_LIBS``, default
/tmp/cpp_astar_exact, with its ``build.sh``; skipped when g++ is missing; ``--cpp-src DIR``
builds another copy, e.g. the original peer) has exactly our semantics: 8-connected,
cardinal 1, diagonal sqrt(2), no corner cutting, octile h, g and f from exact move counts,
key (f asc, g desc, push order asc). Before anything is timed, every query is checked:
identical costs (1e-9) and identical expansion counts for ``astar``, ``search_batch``
and the C++, tcod's path cost equal to ours (1e-4 relative; tcod uses integer costs
10000 / 14142), and on MovingAI cases our cost against the ``.scen`` optimum.

Cases: (a) 64x64, 30% random, 1000 queries; (b) 512x512, 30% random, 100 queries;
(c) maze512-32-0, the last (longest) 100 ``.scen`` tasks; (d) Berlin_1_256, the last
100. Timed, all single-threaded in this process, ``--reps`` rotating repetitions,
median: ``astar`` (one Python call per query), ``search_batch`` (one call), ``cpp``
(the 4-ary C++, one ctypes call for all queries; its per-call move-table build
included), ``tcod`` (one Pathfinder per query). Then every algorithm of
``search_batch`` on the same queries of (a) and (d) (ms/query), and the first
``astar`` call in a fresh process (numba cache warm).

    OMP_NUM_THREADS=1 NUMBA_NUM_THREADS=1 taskset -c 1 python benchmarks/search.py

``--cases ad`` picks cases; ``--json FILE`` writes the numbers. Run it from another
checkout's ``src`` (``PYTHONPATH=OTHER/src``) to time another version on the same
queries (before / after).
"""

from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "NUMBA_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import argparse  # noqa: E402
import ctypes  # noqa: E402
import gc  # noqa: E402
import json  # noqa: E402
import statistics  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from scipy import ndimage  # noqa: E402

import transpath.search as S  # noqa: E402
from transpath.grid import octile_map, path_cost  # noqa: E402
from transpath.io.movingai import read_map, read_scen  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("TRANSPATH_SHARED_DATA", ROOT.parent / "shared" / "data"))
CPP_SRC = ROOT / "benchmarks" / "cpp_astar"
CPP_LIBS = Path(os.environ.get("CPP_ASTAR_LIBS", "/tmp/cpp_astar_exact"))


# ----------------------------------------------------------------------------- queries
def random_pairs(grid: np.ndarray, n: int, rng: np.random.Generator):
    """n (start, goal) pairs of distinct free cells joined by a path (no corner cutting:
    4-connectivity, scipy's default structure)."""
    lab, _ = ndimage.label(~grid)
    free = np.flatnonzero(~grid.ravel())
    s, t = [], []
    while len(s) < n:
        a, b = rng.choice(free, 2)
        if a != b and lab.flat[a] == lab.flat[b]:
            s.append(divmod(int(a), grid.shape[1]))
            t.append(divmod(int(b), grid.shape[1]))
    return np.array(s, np.int64), np.array(t, np.int64)


def build_cases(seed: int, which: str) -> list[dict]:
    rng = np.random.default_rng(seed)
    cases = []
    for key, size, n in (("a", 64, 1000), ("b", 512, 100)):
        grid = rng.random((size, size)) < 0.3
        s, t = random_pairs(grid, n, rng)
        if key in which:
            cases.append(dict(key=key, name=f"({key}) {size}x{size} random 30%", grid=grid,
                              starts=s, goals=t, opt=None))
    for key, m in (("c", "maze512-32-0"), ("d", "Berlin_1_256")):
        mp = SHARED / "movingai" / "maps" / f"{m}.map"
        if key not in which:
            continue
        if not mp.is_file():
            print(f"({key}) {m}: not found under {mp.parent}, skipped")
            continue
        grid = read_map(mp)
        tasks = read_scen(SHARED / "movingai" / "scen" / f"{m}.map.scen")[-100:]
        cases.append(dict(key=key, name=f"({key}) {m}, last 100 scen", grid=grid,
                          starts=np.array([t.start for t in tasks], np.int64),
                          goals=np.array([t.goal for t in tasks], np.int64),
                          opt=np.array([t.optimal_length for t in tasks])))
    return cases


# ----------------------------------------------------------------------------- peers
class Cpp:
    """The C++ reference through ctypes (None when it cannot be built)."""

    def __init__(self, so: Path):
        lib = ctypes.CDLL(str(so))
        lib.cx_new.restype = ctypes.c_void_p
        lib.cx_new.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_int]
        lib.cx_free.argtypes = [ctypes.c_void_p]
        lib.cx_astar_batch.restype = ctypes.c_int64
        lib.cx_astar_batch.argtypes = [ctypes.c_void_p, ctypes.c_int64, ctypes.c_void_p,
                                       ctypes.c_void_p, ctypes.c_int, ctypes.c_void_p,
                                       ctypes.c_void_p, ctypes.c_void_p]
        self.lib = lib

    @classmethod
    def load(cls, src: Path = CPP_SRC) -> Cpp | None:
        so = CPP_LIBS / "libastar.so"
        if not so.is_file() and (src / "build.sh").is_file():
            env = dict(os.environ, CPP_ASTAR_LIBS=str(CPP_LIBS))
            r = subprocess.run(["sh", str(src / "build.sh")], env=env,
                               capture_output=True, text=True)
            if r.returncode:
                print("C++ reference: build failed, skipped:", r.stderr.strip()[-300:])
        return cls(so) if so.is_file() else None

    def runner(self, grid: np.ndarray, starts: np.ndarray, goals: np.ndarray):
        h, w = grid.shape
        g8 = np.ascontiguousarray(grid, dtype=np.uint8)
        ctx = self.lib.cx_new(g8.ctypes.data, h, w)
        st, gl = np.ascontiguousarray(starts), np.ascontiguousarray(goals)
        n = len(st)
        cost, exps, found = np.empty(n), np.empty(n, np.int64), np.empty(n, np.uint8)

        def run():
            self.lib.cx_astar_batch(ctx, n, st.ctypes.data, gl.ctypes.data, 4,
                                    cost.ctypes.data, exps.ctypes.data, found.ctypes.data)
            return cost.copy(), exps.copy()
        return run, lambda: self.lib.cx_free(ctx)


def tcod_runner(grid: np.ndarray, starts: np.ndarray, goals: np.ndarray):
    """tcod's Pathfinder with our no-corner-cutting rule, or None without tcod."""
    try:
        import tcod.path
    except ImportError:
        return None
    h, w = grid.shape
    free = (~grid).astype(np.int8)
    graph = tcod.path.CustomGraph(grid.shape)
    for dr, dc in ((-1, 0), (1, 0), (0, -1), (0, 1)):
        graph.add_edge((dr, dc), 10000, cost=free)
    pad = np.zeros((h + 2, w + 2), np.int8)
    pad[1:-1, 1:-1] = free
    for dr, dc in ((-1, -1), (-1, 1), (1, -1), (1, 1)):
        cond = pad[1 + dr:h + 1 + dr, 1:-1] & pad[1:-1, 1 + dc:w + 1 + dc]
        graph.add_edge((dr, dc), 14142, cost=free, condition=cond)
    graph.set_heuristic(cardinal=10000, diagonal=14142)
    pairs = [(tuple(map(int, a)), tuple(map(int, b))) for a, b in zip(starts, goals, strict=True)]

    def run():
        out = []
        for s, t in pairs:
            pf = tcod.path.Pathfinder(graph)
            pf.add_root(s)
            out.append(pf.path_to(t))
        return out
    return run


# ----------------------------------------------------------------------------- timing
def timed(fns: dict, n: int, reps: int) -> dict[str, float]:
    """Median seconds per query of each zero-argument callable, rotating their order."""
    names = list(fns)
    times: dict[str, list[float]] = {k: [] for k in names}
    for r in range(reps):
        for name in names[r % len(names):] + names[:r % len(names)]:
            gc.collect()
            gc.disable()
            t0 = time.perf_counter()
            fns[name]()
            times[name].append((time.perf_counter() - t0) / n)
            gc.enable()
    return {k: statistics.median(v) for k, v in times.items()}


def astar_case(case: dict, cpp: Cpp | None, reps: int) -> dict:
    grid, starts, goals = case["grid"], case["starts"], case["goals"]
    n = len(starts)
    pairs = [(tuple(map(int, a)), tuple(map(int, b))) for a, b in zip(starts, goals, strict=True)]
    fns = {"astar": lambda: [S.astar(grid, s, t, corner_cutting=False) for s, t in pairs],
           "search_batch": lambda: S.search_batch("astar", grid, starts, goals,
                                                  corner_cutting=False)}
    free_cpp = None
    if cpp is not None:
        fns["cpp"], free_cpp = cpp.runner(grid, starts, goals)
    tc = tcod_runner(grid, starts, goals)
    if tc is not None:
        fns["tcod"] = tc
    for fn in fns.values():  # warm: dispatch, caches, page faults
        fn()
    # parity first
    ours = fns["astar"]()
    cost = np.array([r.cost for r in ours])
    exps = np.array([r.expansions for r in ours])
    batch = fns["search_batch"]()
    assert all(r.found for r in ours), case["name"]
    assert np.array_equal(cost, [r.cost for r in batch]), "search_batch cost"
    assert np.array_equal(exps, [r.expansions for r in batch]), "search_batch expansions"
    checks = ["astar = search_batch"]
    if cpp is not None:
        cc, ce = fns["cpp"]()
        if not (np.allclose(cc, cost, rtol=0, atol=1e-9) and np.array_equal(ce, exps)):
            raise SystemExit(f"{case['name']}: C++ differs: {int(np.sum(ce != exps))} expansion "
                             f"and {int(np.sum(np.abs(cc - cost) > 1e-9))} cost mismatches")
        checks.append("C++ (costs and expansions identical)")
    if tc is not None:
        tcost = np.array([path_cost(grid, np.asarray(p), False) for p in fns["tcod"]()])
        bad = np.abs(tcost - cost) > 1e-4 * np.maximum(1.0, cost)
        if bad.any():
            raise SystemExit(f"{case['name']}: tcod cost differs on {int(bad.sum())} queries")
        checks.append("tcod cost")
    if case["opt"] is not None:
        off = np.abs(cost - case["opt"]) > 1e-3 * np.maximum(1.0, cost)
        if off.any():
            raise SystemExit(f"{case['name']}: {int(off.sum())} costs differ from the .scen")
        checks.append(".scen optimum")
    t = timed(fns, n, reps)
    if free_cpp is not None:
        free_cpp()
    return {"name": case["name"], "n": n, "mean_expansions": float(exps.mean()),
            "checked": checks, "ms_per_query": {k: 1e3 * v for k, v in t.items()}}


def algorithms_case(case: dict, reps: int) -> dict[str, float]:
    """ms/query of every search_batch algorithm on the case's queries (no corner cutting)."""
    grid, starts, goals = case["grid"], case["starts"], case["goals"]
    n = len(starts)
    rng = np.random.default_rng(0)
    octs = np.stack([octile_map(grid.shape, tuple(int(v) for v in g)) for g in goals])
    score = rng.random((n, *grid.shape))
    runs = {
        "astar": ("astar", None, {}), "wastar (w=2)": ("wastar", None, {}),
        "wastar_cf (cf=0.8)": ("wastar_cf", np.full((n, *grid.shape), 0.8), {}),
        "astar_heuristic (h=1.2 octile)": ("astar_heuristic", 1.2 * octs, {}),
        "astar_costmap (cost 0.1)": ("astar_costmap", np.full((n, *grid.shape), 0.1), {}),
        "focal_search (random score)": ("focal_search", score, {}),
        "gbfs (random score)": ("gbfs", score, {}),
        "theta_star": ("theta_star", None, {}),
    }
    fns = {}
    for label, (alg, maps, kw) in runs.items():
        if alg not in S.ALGORITHMS and alg != "wastar":  # an older version without it
            continue
        fns[label] = (lambda a=alg, m=maps, k=kw:
                      S.search_batch(a, grid, starts, goals, m, corner_cutting=False, **k))
    fns["dijkstra (from each start)"] = lambda: S.dijkstra_batch(
        [grid] * n, starts, corner_cutting=False)
    for fn in fns.values():
        fn()
    return {k: 1e3 * v for k, v in timed(fns, n, reps).items()}


FRESH = ("import time; t0 = time.perf_counter(); import numpy as np; "
         "from transpath.search import astar; t1 = time.perf_counter(); "
         "g = np.zeros((64, 64), bool); astar(g, (0, 0), (63, 63), corner_cutting=False); "
         "t2 = time.perf_counter(); print(f'{t1 - t0:.3f} {t2 - t1:.3f}')")


def first_call() -> tuple[float, float]:
    env = dict(os.environ, OMP_NUM_THREADS="1", NUMBA_NUM_THREADS="1")
    runs = []
    for _ in range(4):  # the first run writes numba's cache if needed
        out = subprocess.run([sys.executable, "-c", FRESH], capture_output=True, text=True,
                             env=env, check=True).stdout.split()
        runs.append((float(out[0]), float(out[1])))
    runs = runs[1:]
    return statistics.median(r[0] for r in runs), statistics.median(r[1] for r in runs)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default="abcd")
    ap.add_argument("--reps", type=int, default=7)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", type=Path)
    ap.add_argument("--cpp-src", type=Path, default=CPP_SRC,
                    help="folder with the C++ reference's build.sh (default: benchmarks/cpp_astar)")
    args = ap.parse_args()
    S.warmup()
    cpp = Cpp.load(args.cpp_src)
    print(f"transpath.search from {Path(S.__file__).parent}; C++ reference: "
          f"{'yes' if cpp else 'no'}; load {os.getloadavg()[0]:.2f}; "
          f"cpus {sorted(os.sched_getaffinity(0))}")
    report: dict = {"astar": [], "algorithms": {}}
    cases = build_cases(args.seed, args.cases)
    print(f"\n{'case':<36} {'exp/q':>8} {'astar ms':>9} {'batch ms':>9} {'C++ ms':>8} "
          f"{'tcod ms':>8} {'astar/C++':>9} {'batch/C++':>9}")
    for case in cases:
        r = astar_case(case, cpp, args.reps)
        report["astar"].append(r)
        t = r["ms_per_query"]
        c = t.get("cpp")

        def ratio(k, t=t, c=c):
            return f"{t[k] / c:9.2f}" if c else f"{'-':>9}"
        print(f"{case['name']:<36} {r['mean_expansions']:8.0f} {t['astar']:9.3f} "
              f"{t['search_batch']:9.3f} {c if c else float('nan'):8.3f} "
              f"{t.get('tcod', float('nan')):8.3f} {ratio('astar')} {ratio('search_batch')}")
        print(f"{'':<36} checked: {', '.join(r['checked'])}")
    for case in cases:
        if case["key"] in "ad":
            alg = algorithms_case(case, max(3, args.reps // 2))
            report["algorithms"][case["name"]] = alg
            print(f"\nevery algorithm, {case['name']} (ms/query, search_batch):")
            for k, v in alg.items():
                print(f"  {k:<34} {v:9.3f}")
    imp, call = first_call()
    report["first_call_s"] = call
    print(f"\nfresh process: import transpath.search {imp:.3f} s, first astar call {call:.3f} s "
          "(median of 3)")
    if args.json:
        args.json.write_text(json.dumps(report, indent=1))
        print("wrote", args.json)


if __name__ == "__main__":
    main()
