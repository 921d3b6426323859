"""Tests of transpath.search against independent references.

References written here, independent of the compiled kernels: scipy's csgraph
Dijkstra on an explicit grid graph, and a heapq best-first search that follows
the documented tie-breaking and expansion-count rules exactly.
"""

from __future__ import annotations

import functools
import heapq
import math
import os
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from conftest import scipy_dist
from transpath.errors import TranspathError
from transpath.grid import MOVES, SQRT2, can_move, octile, path_cost
from transpath.search import (
    CF_FLOOR,
    SearchResult,
    astar,
    astar_heuristic,
    dijkstra,
    dijkstra_batch,
    focal_search,
    gbfs,
    line_of_sight,
    search_batch,
    theta_path_cells,
    theta_star,
    wastar_cf,
)

pytestmark = pytest.mark.usefixtures("search_warm")
# TRANSPATH_HYPOTHESIS_EXAMPLES raises the number of examples for a stress run
SETTINGS = settings(max_examples=int(os.environ.get("TRANSPATH_HYPOTHESIS_EXAMPLES", "100")),
                    deadline=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


# ------------------------------------------------------------------ strategies
@st.composite
def tasks(draw, max_side: int = 12):
    """(grid, start, goal) with free start and goal; goal may be unreachable."""
    h = draw(st.integers(1, max_side))
    w = draw(st.integers(1, max_side))
    density = draw(st.sampled_from([0.0, 0.15, 0.3, 0.45]))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    grid = rng.random((h, w)) < density
    free = np.argwhere(~grid)
    if len(free) == 0:
        grid[0, 0] = False
        free = np.argwhere(~grid)
    s = tuple(int(v) for v in free[draw(st.integers(0, len(free) - 1))])
    t = tuple(int(v) for v in free[draw(st.integers(0, len(free) - 1))])
    return grid, s, t


# ------------------------------------------------------------------ references
@functools.total_ordering
class Exact:
    """The exact number ``a + b * sqrt(2)`` (``a``, ``b`` rationals): compared exactly
    (the sign of ``x + y sqrt(2)`` from those of ``x``, ``y`` and ``x**2 - 2 y**2``)."""

    __slots__ = ("a", "b")

    def __init__(self, a, b=0):
        self.a, self.b = Fraction(a), Fraction(b)

    def __add__(self, o):
        return Exact(self.a + o.a, self.b + o.b)

    def __neg__(self):
        return Exact(-self.a, -self.b)

    def scale(self, w):
        return Exact(self.a * Fraction(w), self.b * Fraction(w))

    def sign(self):
        x, y = self.a, self.b
        if x >= 0 and y >= 0:
            return int(x > 0 or y > 0)
        if x <= 0 and y <= 0:
            return -1
        d = x * x - 2 * y * y  # x, y of opposite signs: |x| vs |y| sqrt(2)
        return (1 if x > 0 else -1) * (1 if d > 0 else -1 if d < 0 else 0)

    def __eq__(self, o):
        return self.a == o.a and self.b == o.b  # sqrt(2) is irrational

    def __lt__(self, o):
        return (self + -o).sign() < 0

    def __hash__(self):
        return hash((self.a, self.b))


def ref_search(grid, s, t, *, cc, mode="f", hfun=None, hweight=1.0, score=None, weight=1.0,
               reopen=True, stats=None):
    """Best-first search written from the package docstring's definitions.

    mode "f": smallest (f, -g, seq); "gbfs": (-score, f, -g, seq) with f = g + octile;
    "focal": FOCAL recomputed from scratch each step, smallest (-score, f, -g, seq);
    "focal_f": the same, FOCAL smallest (float(f) - score, f, -g, seq). ``g`` is kept as the exact
    counts of cardinal and diagonal moves; without ``hfun`` (h = ``hweight`` * octile)
    f and g are compared exactly (:class:`Exact`), with ``hfun`` (a learned h) by
    the float ``a + b * SQRT2 + h``. Returns (found, path, exps).
    """
    h, w = grid.shape
    cnt = {s: (0, 0)}  # node -> (cardinal moves, diagonal moves) of its g
    par = {s: None}
    cur = {s: 0}  # node -> seq of its current entry
    closed = set()
    seq = 0
    heap = []
    hv = {}

    def gval(n):  # the float g of the kernels (count_g)
        a, b = cnt[n]
        return float(a) + float(b) * SQRT2

    def gkey(n):
        return gval(n) if hfun is not None else Exact(*cnt[n])

    def fkey(n):
        if hfun is not None:
            return gval(n) + hv[n]
        dr, dc = abs(n[0] - t[0]), abs(n[1] - t[1])
        return Exact(*cnt[n]) + Exact(max(dr, dc) - min(dr, dc), min(dr, dc)).scale(hweight)

    def key(n):
        if mode == "gbfs":
            return (-score[n], fkey(n), -gkey(n), cur[n])
        return (fkey(n), -gkey(n), cur[n])

    hv[s] = hfun(s) if hfun is not None else None
    heap.append((key(s), s))
    exps = 0
    def focal_key(n):
        if mode == "focal_f":  # the kernels' float f (_kernels.octile_f), to the bit
            dr, dc = abs(n[0] - t[0]), abs(n[1] - t[1])
            a, b = cnt[n]
            f = (float(a) + float(max(dr, dc) - min(dr, dc))) + (float(b) + float(min(dr, dc))) * SQRT2
            return (f - score[n], fkey(n), -gkey(n), cur[n])
        return (-score[n], fkey(n), -gkey(n), cur[n])

    while True:
        if mode in ("focal", "focal_f"):
            if not cur:
                return False, None, exps
            fmin = min(fkey(n) for n in cur)
            n = min((n for n in cur if fkey(n) <= fmin.scale(weight)), key=focal_key)
            del cur[n]
        else:
            n = None
            while heap:
                k, x = heapq.heappop(heap)
                if x in cur and cur[x] == k[-1]:
                    n = x
                    del cur[x]
                    break
            if n is None:
                return False, None, exps
        closed.add(n)
        exps += 1
        if n == t:
            path = []
            while n is not None:
                path.append(n)
                n = par[n]
            return True, np.array(path[::-1]), exps
        for dr, dc in MOVES:
            m = (n[0] + int(dr), n[1] + int(dc))
            if not can_move(grid, n, m, cc):
                continue
            a, b = cnt[n]
            cm = (a, b + 1) if dr and dc else (a + 1, b)
            gm = Exact(*cm)
            if m not in cnt:
                hv[m] = hfun(m) if hfun is not None else None
            elif m in cur:
                if not gm < Exact(*cnt[m]):
                    continue
            elif not (reopen and gm + Exact(Fraction(1, 10**9)) < Exact(*cnt[m])):
                if mode == "gbfs" and gm + Exact(Fraction(1, 10**9)) < Exact(*cnt[m]):
                    cnt[m], par[m] = cm, n  # closed, reached cheaper: the shorter parent
                continue
            seq += 1
            cnt[m], par[m], cur[m] = cm, n, seq
            closed.discard(m)
            if mode not in ("focal", "focal_f"):
                heapq.heappush(heap, (key(m), m))
            if stats is not None:  # heap rows (live + stale) and live open nodes
                stats["heap"] = max(stats.get("heap", 0), len(heap))
                stats["open"] = max(stats.get("open", 0), len(cur))


def check_path(grid, res: SearchResult, s, t, cc):
    """A found path is a legal walk from s to t whose cost is the reported one."""
    assert res.found
    assert res.path.dtype == np.int64 and res.path.shape[1] == 2
    assert tuple(res.path[0]) == s and tuple(res.path[-1]) == t
    assert path_cost(grid, res.path, cc) == pytest.approx(res.cost, abs=1e-9)


def check_not_found(res: SearchResult):
    assert not res.found
    assert res.cost == math.inf
    assert res.path.shape == (0, 2)


# ------------------------------------------------------------------ optimal search
@SETTINGS
@given(tasks(), st.booleans())
def test_astar_and_dijkstra_match_scipy(task, cc):
    grid, s, t = task
    ref = scipy_dist(grid, s, cc)
    d = dijkstra(grid, s, corner_cutting=cc)
    assert d.dtype == np.float64 and d.shape == grid.shape
    np.testing.assert_allclose(d, ref, rtol=0, atol=1e-9)  # inf where unreachable / blocked
    assert np.all(np.isinf(d[grid]))
    res = astar(grid, s, t, corner_cutting=cc)
    if np.isfinite(ref[t]):
        check_path(grid, res, s, t, cc)
        assert res.cost == pytest.approx(ref[t], abs=1e-9)
    else:
        check_not_found(res)


@SETTINGS
@given(tasks(), st.booleans(), st.sampled_from([1.0, 1.5, 2.0]))
def test_astar_follows_documented_order(task, cc, weight):
    """Same expansions and path as the reference (tie-breaking, counting, re-opening)."""
    grid, s, t = task
    res = astar(grid, s, t, weight=weight, corner_cutting=cc, return_expanded=True)
    found, path, exps = ref_search(grid, s, t, cc=cc, hweight=weight)
    assert res.found == found
    assert res.expansions == exps
    if found:
        np.testing.assert_array_equal(res.path, path)
    if weight == 1.0:  # consistent heuristic: nothing is expanded twice
        assert res.expanded.sum() == res.expansions


@st.composite
def open_tasks(draw):
    """(grid, start, goal): an empty grid, or one with random obstacles outside the
    rectangle spanned by start and goal (every optimal path stays free)."""
    h = draw(st.integers(1, 48))
    w = draw(st.integers(1, 48))
    s = (draw(st.integers(0, h - 1)), draw(st.integers(0, w - 1)))
    t = (draw(st.integers(0, h - 1)), draw(st.integers(0, w - 1)))
    grid = np.zeros((h, w), bool)
    density = draw(st.sampled_from([0.0, 0.0, 0.1, 0.4]))
    if density:
        rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
        rows, cols = np.indices((h, w))
        inside = ((rows >= min(s[0], t[0])) & (rows <= max(s[0], t[0]))
                  & (cols >= min(s[1], t[1])) & (cols <= max(s[1], t[1])))
        grid = (rng.random((h, w)) < density) & ~inside
    return grid, s, t


def _assert_one_optimal_path(grid, s, t, cc, res):
    """Expanded exactly the cells of one optimal path: expansions == path cells."""
    assert res.found
    steps = max(abs(s[0] - t[0]), abs(s[1] - t[1]))
    assert len(res.path) == steps + 1
    assert res.expansions == len(res.path), (s, t, cc)
    assert res.cost == pytest.approx(octile(s, t), abs=1e-9)
    check_path(grid, res, s, t, cc)


@SETTINGS
@given(open_tasks(), st.booleans())
def test_astar_ties_exactly_on_open_grids(task, cc):
    """Exact tie-breaking (g and f from move counts): on open ground every cell of the
    optimal parallelogram has the same f, and the largest-g rule walks one optimal path
    straight to the goal -- A* expands exactly its cells, nothing else (float sums of g
    lost such ties to rounding and expanded up to ~27x more, issue 25)."""
    grid, s, t = task
    res = astar(grid, s, t, corner_cutting=cc, return_expanded=True)
    _assert_one_optimal_path(grid, s, t, cc, res)
    on = np.zeros(grid.shape, bool)
    on[res.path[:, 0], res.path[:, 1]] = True
    np.testing.assert_array_equal(res.expanded, on)
    (b,) = search_batch("astar", grid[None], np.array([s]), np.array([t]), corner_cutting=cc)
    assert (b.expansions, b.cost) == (res.expansions, res.cost)
    np.testing.assert_array_equal(b.path, res.path)


@pytest.mark.usefixtures("background_kernels")  # the generic kernel: tests/conftest.py
def test_astar_ties_exactly_on_a_64x256_grid():
    """Issue 25's case: 6,822 expansions with float g sums; one optimal path's 256 cells now,
    for every corner rule, in both directions and through every entry point."""
    from transpath.search import _kernels as K

    grid = np.zeros((64, 256), bool)
    for cc in (True, False):
        for s, t in (((0, 0), (63, 255)), ((63, 255), (0, 0)), ((0, 255), (63, 0))):
            _assert_one_optimal_path(grid, s, t, cc, astar(grid, s, t, corner_cutting=cc))
            (b,) = search_batch("astar", grid[None], np.array([s]), np.array([t]),
                                corner_cutting=cc)
            _assert_one_optimal_path(grid, s, t, cc, b)
    # the generic kernel (modes at run time), compiled and as Python, agrees
    h, w = 16, 40
    hw = h * w
    moves = np.empty(hw, np.uint8)
    K.legal_moves(np.zeros(hw, bool), h, w, True, moves)
    rows = K.heap_capacity(hw)
    outs = []
    for kern in (K.best_first.py_func, K.best_first, K.best_first_for(K.Q_ASTAR, K.H_OCTILE)):
        path = np.empty(hw, np.int64)
        r = kern(moves, h, w, 0, hw - 1, K.Q_ASTAR, K.H_OCTILE, 1.0, 1.0, np.zeros(1),
                 np.zeros(1), 1e-3, True, np.empty(hw), np.empty(hw), np.empty(hw, np.int64),
                 np.empty(hw, np.int64), np.zeros(hw + 1, np.uint32), np.zeros(0, np.bool_),
                 path, np.empty((rows, 3), np.uint64), np.empty((1, 3), np.uint64),
                 np.empty((1, 4), np.uint64))
        outs.append((bool(r[0]), float(r[1]), int(r[2]), path[:r[3]].tolist()))
    assert outs[0] == outs[1] == outs[2]
    assert outs[0][2] == w  # 40 cells: the path's


def test_weighted_astar_ties_exactly():
    """WA* (w = 2, an integer weight: f = (a + 2 hc) + (b + 2 hd) sqrt(2) is exact) walks
    straight on open ground too."""
    grid = np.zeros((64, 256), bool)
    res = astar(grid, (0, 0), (63, 255), weight=2.0)
    assert res.expansions == len(res.path) == 256


@SETTINGS
@given(tasks(), st.booleans())
def test_suboptimal_searches_respect_bounds(task, cc):
    grid, s, t = task
    opt = dijkstra(grid, s, corner_cutting=cc)[t]
    score = np.random.default_rng(len(grid)).random(grid.shape)
    results = {
        "wastar": astar(grid, s, t, weight=2.0, corner_cutting=cc),
        "focal": focal_search(grid, s, t, score, weight=2.0, corner_cutting=cc),
        "focal_neg": focal_search(grid, s, t, -5 * score, weight=1.5, corner_cutting=cc),
        "gbfs": gbfs(grid, s, t, score, corner_cutting=cc),
    }
    bounds = {"wastar": 2.0, "focal": 2.0, "focal_neg": 1.5}
    for name, res in results.items():
        if math.isinf(opt):
            check_not_found(res)
            continue
        check_path(grid, res, s, t, cc)
        assert res.cost >= opt - 1e-9, name
        if name != "gbfs":
            assert res.cost <= bounds[name] * opt + 1e-9, name


@SETTINGS
@given(tasks(max_side=9), st.booleans())
def test_focal_and_gbfs_follow_documented_order(task, cc):
    grid, s, t = task
    score = np.round(np.random.default_rng(grid.size).random(grid.shape), 1)  # many ties
    sc = {(r, c): score[r, c] for r in range(grid.shape[0]) for c in range(grid.shape[1])}
    res = gbfs(grid, s, t, score, corner_cutting=cc)
    found, path, exps = ref_search(grid, s, t, cc=cc, mode="gbfs", score=sc, reopen=False)
    assert (res.found, res.expansions) == (found, exps)
    if found:
        np.testing.assert_array_equal(res.path, path)
    res = focal_search(grid, s, t, score, weight=2.0, corner_cutting=cc)
    found, path, exps = ref_search(grid, s, t, cc=cc, mode="focal", score=sc, weight=2.0)
    assert (res.found, res.expansions) == (found, exps)
    if found:
        np.testing.assert_array_equal(res.path, path)
    # FS+PPM's kernel: FOCAL in the order of f - score (scores of the size of f)
    fscore = 4.0 * score - 2.0
    fsc = {k: 4.0 * v - 2.0 for k, v in sc.items()}
    res = search_batch("focal_fhat", [grid], np.array([s]), np.array([t]), [fscore],
                       weight=2.0, corner_cutting=cc)[0]
    found, path, exps = ref_search(grid, s, t, cc=cc, mode="focal_f", score=fsc, weight=2.0)
    assert (res.found, res.expansions) == (found, exps)
    if found:
        np.testing.assert_array_equal(res.path, path)


@SETTINGS
@given(tasks(), st.booleans())
def test_learned_heuristic_searches(task, cc):
    grid, s, t = task
    hstar = dijkstra(grid, t, corner_cutting=cc)  # symmetric: cost-to-go to t
    opt = hstar[s]
    if math.isinf(opt):
        h = np.zeros(grid.shape)
        check_not_found(astar_heuristic(grid, s, t, h, corner_cutting=cc))
        check_not_found(wastar_cf(grid, s, t, np.ones(grid.shape), corner_cutting=cc))
        return
    h = np.where(np.isfinite(hstar), hstar, 0.0)
    res = astar_heuristic(grid, s, t, h, corner_cutting=cc)  # perfect heuristic
    check_path(grid, res, s, t, cc)
    assert res.cost == pytest.approx(opt, abs=1e-9)
    oct_map = np.array([[octile((r, c), t) for c in range(grid.shape[1])]
                        for r in range(grid.shape[0])])
    cf = np.divide(oct_map, h, out=np.ones(grid.shape), where=h > 0)
    res = wastar_cf(grid, s, t, cf, corner_cutting=cc)  # exact cf: f = g + h*
    check_path(grid, res, s, t, cc)
    assert res.cost == pytest.approx(opt, abs=1e-6)
    # an inadmissible, inconsistent h: still a valid path; matches the reference exactly
    noisy = h * np.random.default_rng(grid.size).uniform(0.0, 3.0, grid.shape)
    res = astar_heuristic(grid, s, t, noisy, corner_cutting=cc)
    check_path(grid, res, s, t, cc)
    found, path, exps = ref_search(grid, s, t, cc=cc, hfun=lambda n: noisy[n])
    assert res.expansions == exps
    np.testing.assert_array_equal(res.path, path)
    # cf of zero is clamped to the floor, never divides by zero
    res = wastar_cf(grid, s, t, np.zeros(grid.shape), corner_cutting=cc)
    check_path(grid, res, s, t, cc)
    found, path, exps = ref_search(grid, s, t, cc=cc, hfun=lambda n: octile(n, t) / CF_FLOOR)
    assert res.expansions == exps


# ------------------------------------------------------------------ theta*
@SETTINGS
@given(tasks(), st.booleans())
def test_theta_star(task, cc):
    grid, s, t = task
    opt = dijkstra(grid, s, corner_cutting=cc)[t]
    res = theta_star(grid, s, t, corner_cutting=cc)
    if math.isinf(opt):
        check_not_found(res)
        return
    assert res.found
    v = res.path
    assert tuple(v[0]) == s and tuple(v[-1]) == t
    assert res.cost <= opt + 1e-9
    assert res.cost >= math.dist(s, t) - 1e-9
    assert res.cost == pytest.approx(sum(math.dist(a, b) for a, b in zip(v[:-1], v[1:], strict=True)))
    for a, b in zip(v[:-1], v[1:], strict=True):
        assert line_of_sight(grid, a, b, corner_cutting=cc)
    cells = theta_path_cells(grid, v)
    assert tuple(cells[0]) == s and tuple(cells[-1]) == t
    assert path_cost(grid, cells, cc) >= res.cost - 1e-9  # a legal walk under the same rule


@SETTINGS
@given(tasks(), st.booleans())
def test_line_of_sight_symmetric_and_consistent_with_moves(task, cc):
    grid, a, b = task
    los = line_of_sight(grid, a, b, corner_cutting=cc)
    assert los == line_of_sight(grid, b, a, corner_cutting=cc)
    if max(abs(a[0] - b[0]), abs(a[1] - b[1])) == 1:
        assert los == can_move(grid, a, b, cc)
    if los:
        cells = theta_path_cells(grid, np.array([a, b]))
        assert not grid[cells[:, 0], cells[:, 1]].any()


def test_line_of_sight_corner_rule():
    grid = np.array([[0, 1], [1, 0]], dtype=bool)
    assert line_of_sight(grid, (0, 0), (1, 1), corner_cutting=True)
    assert not line_of_sight(grid, (0, 0), (1, 1), corner_cutting=False)
    # a shallow line through a blocked cell
    grid = np.zeros((3, 5), bool)
    grid[1, 2] = True
    assert not line_of_sight(grid, (0, 0), (2, 4))
    cells = theta_path_cells(grid, np.array([[0, 0], [1, 4]]))
    np.testing.assert_array_equal(cells, [[0, 0], [0, 1], [0, 2], [1, 2], [1, 3], [1, 4]])
    assert not line_of_sight(grid, (0, 0), (1, 4))
    assert line_of_sight(grid, (0, 0), (0, 4))


def test_theta_star_straightens_open_ground():
    grid = np.zeros((20, 30), bool)
    res = theta_star(grid, (0, 0), (19, 29))
    np.testing.assert_array_equal(res.path, [[0, 0], [19, 29]])
    assert res.cost == pytest.approx(math.hypot(19, 29))


# ------------------------------------------------------------------ edge cases
ALL = {
    "astar": lambda g, s, t: astar(g, s, t),
    "wastar": lambda g, s, t: astar(g, s, t, weight=3.0),
    "hl": lambda g, s, t: astar_heuristic(g, s, t, np.zeros(g.shape)),
    "cf": lambda g, s, t: wastar_cf(g, s, t, np.ones(g.shape)),
    "focal": lambda g, s, t: focal_search(g, s, t, np.zeros(g.shape)),
    "gbfs": lambda g, s, t: gbfs(g, s, t, np.zeros(g.shape)),
    "theta": lambda g, s, t: theta_star(g, s, t),
}


@pytest.mark.parametrize("name", list(ALL))
def test_start_equals_goal(name):
    grid = np.zeros((4, 5), bool)
    res = ALL[name](grid, (2, 3), (2, 3))
    assert res.found and res.cost == 0.0 and res.expansions == 1
    np.testing.assert_array_equal(res.path, [[2, 3]])


@pytest.mark.parametrize("name", list(ALL))
def test_unreachable_goal(name):
    grid = np.zeros((5, 5), bool)
    grid[:, 2] = True
    res = ALL[name](grid, (0, 0), (4, 4))
    check_not_found(res)
    assert res.expansions == 10  # every reachable cell, once


def test_corner_cutting_rule_changes_paths():
    grid = np.array([[0, 1], [1, 0]], dtype=bool)
    assert astar(grid, (0, 0), (1, 1), corner_cutting=True).cost == pytest.approx(SQRT2)
    check_not_found(astar(grid, (0, 0), (1, 1), corner_cutting=False))


def test_large_grid():
    grid = np.zeros((2048, 2048), bool)
    res = astar(grid, (0, 0), (2047, 2047))
    assert res.cost == pytest.approx(2047 * SQRT2)
    assert res.expansions == 2048  # larger-g tie-breaking walks straight to the goal


def test_numeric_grid_accepted():
    grid = np.zeros((3, 3), np.int32)
    grid[1, 1] = 1
    assert astar(grid, (0, 0), (2, 2), corner_cutting=False).cost == pytest.approx(4.0)


# ------------------------------------------------------------------ bad input
@pytest.mark.parametrize("name", list(ALL))
@pytest.mark.parametrize("start,goal,match", [
    ((5, 0), (0, 0), "start"), ((0, -1), (0, 0), "start"), ((0, 0), (0, 9), "goal"),
    ((1, 1), (0, 0), "start .* blocked"), ((0, 0), (1, 1), "goal .* blocked"),
])
def test_bad_cells(name, start, goal, match):
    grid = np.zeros((3, 3), bool)
    grid[1, 1] = True
    with pytest.raises(ValueError, match=match):
        ALL[name](grid, start, goal)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -1.0])
def test_bad_maps(bad):
    grid = np.zeros((3, 3), bool)
    m = np.ones((3, 3))
    m[0, 2] = bad
    with pytest.raises(ValueError, match="h"):
        astar_heuristic(grid, (0, 0), (2, 2), m)
    with pytest.raises(ValueError, match="cf"):
        wastar_cf(grid, (0, 0), (2, 2), m)
    if bad < 0:  # any finite score is fine
        assert focal_search(grid, (0, 0), (2, 2), m).found
        assert gbfs(grid, (0, 0), (2, 2), m).found
    else:
        with pytest.raises(ValueError, match="score"):
            focal_search(grid, (0, 0), (2, 2), m)
        with pytest.raises(ValueError, match="score"):
            gbfs(grid, (0, 0), (2, 2), m)
    with pytest.raises(ValueError, match="shape"):
        astar_heuristic(grid, (0, 0), (2, 2), np.ones((3, 4)))


def test_bad_arguments():
    grid = np.zeros((3, 3), bool)
    with pytest.raises(TranspathError, match="weight"):
        focal_search(grid, (0, 0), (2, 2), np.ones((3, 3)), weight=0.5)
    with pytest.raises(TranspathError, match="weight"):
        astar(grid, (0, 0), (2, 2), weight=float("nan"))
    with pytest.raises(TranspathError, match="cf_floor"):
        wastar_cf(grid, (0, 0), (2, 2), np.ones((3, 3)), cf_floor=0.0)
    with pytest.raises(ValueError, match="grid"):
        astar(np.zeros((3, 3, 3), bool), (0, 0), (2, 2))
    with pytest.raises(ValueError, match="grid"):
        astar(np.full((3, 3), 2), (0, 0), (2, 2))
    with pytest.raises(ValueError, match="source"):
        dijkstra(grid, (3, 3))


def test_batch_bad_input():
    grid = np.zeros((3, 3), bool)
    grid[1, 1] = True
    with pytest.raises(TranspathError, match="algorithm"):
        search_batch("dfs", grid, [(0, 0)], [(2, 2)])
    with pytest.raises(TranspathError, match=r"goals\[1\] \(1, 1\) is a blocked"):
        search_batch("astar", grid, [(0, 0), (0, 0)], [(2, 2), (1, 1)])
    with pytest.raises(TranspathError, match=r"starts\[0\].*out of bounds"):
        search_batch("astar", [grid], [(3, 0)], [(2, 2)])
    with pytest.raises(TranspathError, match="maps"):
        search_batch("gbfs", grid, [(0, 0)], [(2, 2)])
    with pytest.raises(TranspathError, match="maps"):
        search_batch("wastar_cf", grid, [(0, 0)], [(2, 2)], np.full((1, 3, 3), np.nan))
    with pytest.raises(TranspathError, match="grids"):
        search_batch("astar", np.zeros((2, 3, 3), bool), [(0, 0)], [(2, 2)])


# ------------------------------------------------------------------ batches
def test_search_batch_matches_single_calls():
    rng = np.random.default_rng(7)
    grids, starts, goals, maps = [], [], [], []
    for shape in [(8, 8), (5, 9), (8, 8), (12, 3), (8, 8)]:
        g = rng.random(shape) < 0.25
        free = np.argwhere(~g)
        grids.append(g)
        starts.append(free[0])
        goals.append(free[-1])
        maps.append(rng.random(shape))
    singles = {
        "astar": lambda i: astar(grids[i], starts[i], goals[i], return_expanded=True),
        "astar_heuristic": lambda i: astar_heuristic(grids[i], starts[i], goals[i], maps[i] * 5,
                                                     return_expanded=True),
        "wastar_cf": lambda i: wastar_cf(grids[i], starts[i], goals[i], maps[i],
                                         return_expanded=True),
        "focal_search": lambda i: focal_search(grids[i], starts[i], goals[i], maps[i],
                                               return_expanded=True),
        "gbfs": lambda i: gbfs(grids[i], starts[i], goals[i], maps[i], return_expanded=True),
        "theta_star": lambda i: theta_star(grids[i], starts[i], goals[i], return_expanded=True),
    }
    for name, single in singles.items():
        m = [x * 5 for x in maps] if name == "astar_heuristic" else maps
        batch = search_batch(name, grids, np.array(starts), np.array(goals), m,
                             return_expanded=True)
        assert len(batch) == len(grids)
        for i, res in enumerate(batch):
            ref = single(i)
            assert (res.found, res.expansions) == (ref.found, ref.expansions), (name, i)
            assert res.cost == ref.cost
            np.testing.assert_array_equal(res.path, ref.path)
            np.testing.assert_array_equal(res.expanded, ref.expanded)


def test_search_batch_shared_grid_and_aliases():
    grid = np.zeros((6, 6), bool)
    grid[2, 1:5] = True
    starts = np.array([[0, 0], [5, 5], [0, 5]])
    goals = np.array([[5, 5], [0, 0], [5, 0]])
    a = search_batch("astar", grid, starts, goals, corner_cutting=False)
    b = search_batch("wastar", np.broadcast_to(grid, (3, 6, 6)), starts, goals,
                     corner_cutting=False, weight=1.0)
    for x, y, s, t in zip(a, b, starts, goals, strict=True):
        assert x.cost == y.cost == astar(grid, s, t, corner_cutting=False).cost
    assert search_batch("theta", grid, starts[:0], goals[:0]) == []


def test_dijkstra_batch_and_symmetry():
    rng = np.random.default_rng(3)
    grid = rng.random((10, 13)) < 0.3
    free = np.argwhere(~grid)[:6]
    for cc in (True, False):
        maps = dijkstra_batch(grid, free, corner_cutting=cc)
        for i, s in enumerate(free):
            np.testing.assert_array_equal(maps[i], dijkstra(grid, s, corner_cutting=cc))
            for j, t in enumerate(free):
                assert maps[i][tuple(t)] == pytest.approx(maps[j][tuple(s)], abs=1e-9)
    stacked = dijkstra_batch(np.stack([grid, ~grid]), [free[0], np.argwhere(grid)[0]])
    np.testing.assert_array_equal(stacked[1], dijkstra(~grid, np.argwhere(grid)[0]))


def test_focal_bound_holds_with_reopening_and_not_without():
    """Focal Search keeps cost <= w * optimal with re-opening (the default); without it
    (reopen=False, the official code's variant) there is no bound: this finds a task
    where it breaks, as documented."""
    from transpath.search import search_batch

    rng = np.random.default_rng(123)
    n, size = 1500, 24
    grids = rng.random((n, size, size)) < 0.3
    starts = rng.integers(0, size, (n, 2))
    goals = rng.integers(0, size, (n, 2))
    for i in range(n):
        grids[i, starts[i][0], starts[i][1]] = grids[i, goals[i][0], goals[i][1]] = False
    scores = rng.random((n, size, size))
    opt = search_batch("astar", grids, starts, goals)
    with_reopen = search_batch("focal_search", grids, starts, goals, scores, weight=1.2)
    without = search_batch("focal_search", grids, starts, goals, scores, weight=1.2,
                           reopen=False)
    broken = 0
    for a, f, g in zip(opt, with_reopen, without, strict=True):
        if not a.found:
            continue
        assert f.cost <= 1.2 * a.cost + 1e-9
        broken += g.cost > 1.2 * a.cost + 1e-9
    assert broken > 0


def test_heap_compaction_with_a_small_capacity(monkeypatch):
    """Every kernel on heaps far smaller than :func:`heap_capacity`: stale entries fill
    them, so the kernels must compact (drop stale rows, re-heapify) and still give
    exactly the result of the full-size heaps.

    The kernels run as Python (``py_func``) so that their calls of the heap functions
    go through this module's patched names: ``heap_compact`` counts its calls and
    ``heap_push`` refuses to write past the end (a heap too small even for the live
    entries is then retried with twice the rows). The full-size runs are compiled."""
    from transpath.search import _kernels as K

    calls = {"compact": 0}
    compact, push = K.heap_compact, K.heap_push

    def counting_compact(keys, words, size, state, g, op, small_g=False):
        calls["compact"] += 1
        return compact(keys, words, size, state, g, op, small_g)

    def checked_push(keys, words, size, *entry):
        if size >= keys.shape[0]:
            raise OverflowError
        # words come back from compiled helpers as Python ints: keep them uint64
        return push(keys, words, size, *(np.uint64(x) for x in entry))

    monkeypatch.setattr(K, "heap_compact", counting_compact)
    monkeypatch.setattr(K, "heap_push", checked_push)

    def run(kernel, make, rows):
        while True:
            try:
                return kernel(*make(rows))
            except OverflowError:
                rows *= 2

    rng = np.random.default_rng(5)
    h = w = 16
    hw = h * w
    grid = rng.random((h, w)) < 0.2
    free = np.argwhere(~grid)
    cases = []
    for _ in range(6):
        s, t = (int(free[i][0] * w + free[i][1]) for i in rng.choice(len(free), 2, replace=False))
        noisy = rng.random(hw) * 30.0  # inconsistent: many re-openings, many stale rows
        score = rng.random(hw)
        for q, hm, hmap in ((K.Q_ASTAR, K.H_OCTILE, None), (K.Q_ASTAR, K.H_MAP, noisy),
                            (K.Q_ASTAR, K.H_CF, 0.05 + score), (K.Q_ASTAR, K.H_COST, noisy),
                            (K.Q_FOCAL, K.H_OCTILE, None), (K.Q_FOCAL_F, K.H_OCTILE, None),
                            (K.Q_GBFS, K.H_OCTILE, None)):
            cases.append((s, t, q, hm, np.zeros(1) if hmap is None else hmap, score))
    compacted = set()
    flat = grid.ravel()
    for s, t, q, hm, hmap, score in cases:
        for cc in (True, False):
            def make(rows, s=s, t=t, q=q, hm=hm, hmap=hmap, score=score, cc=cc):
                ka = np.empty((rows, 4 if q == K.Q_GBFS else 3), np.uint64)
                kb = np.empty((rows, 3), np.uint64)
                kc = np.empty((rows, 4), np.uint64)
                moves = np.empty(hw, np.uint8)
                K.legal_moves(flat, h, w, cc, moves)
                return (moves, h, w, s, t, q, hm, 1.0, 1.5, hmap, score, 1e-3, True,
                        np.empty(hw), np.empty(hw), np.empty(hw, np.int64),
                        np.empty(hw, np.int64), np.zeros(hw + 1, np.uint32),
                        np.zeros(0, np.bool_), np.empty(hw, np.int64), ka, kb, kc)
            before = calls["compact"]
            small = run(K.best_first.py_func, make, 12)
            full = K.best_first(*make(K.heap_capacity(hw)))
            assert small[:3] == full[:3], (q, hm, cc)
            if calls["compact"] > before:
                compacted.add((q, hm))
        # Theta* (Dijkstra has no heap: two FIFO queues)
        mv = np.empty(hw, np.uint8)
        K.legal_moves(flat, h, w, True, mv)

        def make_t(rows, s=s, t=t, mv=mv, dist=0):
            return (flat, mv, h, w, s, t, True, np.inf, np.empty(hw),
                    np.empty(hw, np.int64), np.zeros(hw + 1, np.uint32),
                    np.zeros(0, np.bool_), np.empty(hw, np.int64),
                    np.empty((rows, 3), np.uint64), np.empty(dist))
        before = calls["compact"]
        assert run(K.theta_star.py_func, make_t, 12) == K.theta_star(
            *make_t(K.heap_capacity(hw)))
        # the field mode (no goal) too: the same distances with a small heap
        small_args = run(lambda *a: (K.theta_star.py_func(*a), a)[1],
                         lambda rows: make_t(rows, t=-1, dist=hw), 12)
        full_args = make_t(K.heap_capacity(hw), t=-1, dist=hw)
        K.theta_star(*full_args)
        np.testing.assert_array_equal(small_args[-1], full_args[-1])
        if calls["compact"] > before:
            compacted.add("theta")
    # every kernel (and every queue and heuristic mode) compacted at least once
    assert compacted == {(K.Q_ASTAR, K.H_OCTILE), (K.Q_ASTAR, K.H_MAP), (K.Q_ASTAR, K.H_CF),
                         (K.Q_ASTAR, K.H_COST), (K.Q_FOCAL, K.H_OCTILE),
                         (K.Q_FOCAL_F, K.H_OCTILE), (K.Q_GBFS, K.H_OCTILE), "theta"}


def test_specialised_kernels_match_the_generic_one():
    """best_first_for's per-mode variants (one source, modes as compile-time constants)
    return what the generic kernel (modes at run time) returns, path included."""
    from transpath.search import _kernels as K

    rng = np.random.default_rng(7)
    h = w = 40
    grid = rng.random((h, w)) < 0.3
    flat = grid.ravel()
    free = np.flatnonzero(~flat)
    hw = h * w
    noisy = rng.random(hw) * 20.0
    score = rng.random(hw)
    pairs = ((K.Q_ASTAR, K.H_OCTILE, np.zeros(1)), (K.Q_ASTAR, K.H_MAP, noisy),
             (K.Q_ASTAR, K.H_CF, 0.05 + score), (K.Q_ASTAR, K.H_COST, noisy),
             (K.Q_FOCAL, K.H_OCTILE, np.zeros(1)), (K.Q_GBFS, K.H_OCTILE, np.zeros(1)))
    for cc in (True, False):
        moves = np.empty(hw, np.uint8)
        K.legal_moves(flat, h, w, cc, moves)
        for q, hm, hmap in pairs:
            assert K.best_first_for(q, hm) is not K.best_first
            for _ in range(5):
                s, t = (int(x) for x in rng.choice(free, 2, replace=False))
                outs = []
                for kern in (K.best_first, K.best_first_for(q, hm)):
                    path = np.empty(hw, np.int64)
                    r = kern(moves, h, w, s, t, q, hm, 1.0, 1.5, hmap, score, 1e-3, True,
                             np.empty(hw), np.empty(hw), np.empty(hw, np.int64),
                             np.empty(hw, np.int64),
                             np.zeros(hw + 1, np.uint32), np.zeros(0, np.bool_), path,
                             np.empty((K.heap_capacity(hw), 4 if q == K.Q_GBFS else 3), np.uint64),
                             np.empty((K.heap_capacity(hw), 3), np.uint64),
                             np.empty((K.heap_capacity(hw), 4), np.uint64))
                    outs.append((r[:3], path[:r[3]].tolist()))
                assert outs[0] == outs[1], (q, hm, cc)


def test_stamp_array_reused_across_searches_and_past_the_wrap():
    """One stamp array serves search after search without a reset (each search takes
    the next epoch); near the counter's end it is zeroed once and searches stay exact.
    Every search here must equal the same search on a fresh array."""
    from transpath.search import _kernels as K

    rng = np.random.default_rng(3)
    h = w = 24
    hw = h * w
    grid = rng.random((h, w)) < 0.25
    flat = grid.ravel()
    free = np.flatnonzero(~flat)
    moves = np.empty(hw, np.uint8)
    K.legal_moves(flat, h, w, False, moves)
    rows = K.heap_capacity(hw)

    def astar(s, t, state):
        path = np.empty(hw, np.int64)
        r = K.best_first(moves, h, w, s, t, K.Q_ASTAR, K.H_OCTILE, 1.0, 1.0, np.zeros(1),
                         np.zeros(1), 1e-3, True, np.empty(hw), np.empty(hw),
                         np.empty(hw, np.int64), np.empty(hw, np.int64), state,
                         np.zeros(0, np.bool_), path,
                         np.empty((rows, 3), np.uint64), np.empty((rows, 3), np.uint64),
                         np.empty((rows, 4), np.uint64))
        return r, path[:r[3]].tolist()

    def theta(s, t, state):
        path = np.empty(hw, np.int64)
        r = K.theta_star(flat, moves, h, w, s, t, False, np.inf, np.empty(hw),
                         np.empty(hw, np.int64), state, np.zeros(0, np.bool_), path,
                         np.empty((rows, 3), np.uint64), np.empty(0))
        return r, path[:r[3]].tolist()

    shared = np.zeros(hw + 1, np.uint32)
    shared[-1] = K.STAMP_LIMIT - 8  # a few searches before the wrap
    epochs = []
    for i in range(12):
        s, t = (int(x) for x in rng.choice(free, 2, replace=False))
        run = astar if i % 2 else theta
        assert run(s, t, shared) == run(s, t, np.zeros(hw + 1, np.uint32)), i
        epochs.append(int(shared[-1]))
    assert epochs[:3] == [K.STAMP_LIMIT - 6, K.STAMP_LIMIT - 4, K.STAMP_LIMIT - 2]
    assert epochs[3:6] == [2, 4, 6]  # zeroed once, then counting again


def test_theta_star_tie_break_smallest_g_first():
    # Two orders of equal-f nodes give two Theta* paths here: sqrt(10) = the straight line
    # (smallest g first, the documented rule) and 1 + sqrt(5) (largest g first)
    grid = np.array([[0, 0, 1], [0, 0, 0], [1, 1, 0], [1, 0, 0]], dtype=bool)
    res = theta_star(grid, (3, 2), (0, 1))
    assert res.cost == pytest.approx(math.sqrt(10.0))
    np.testing.assert_array_equal(res.path, [[3, 2], [0, 1]])


def test_ground_truth_uses_the_search_theta_star():
    from transpath.data import groundtruth as G

    rng = np.random.default_rng(11)
    for i in range(20):
        grid = rng.random((24, 24)) < 0.3
        cc = bool(i % 2)
        (s, t, _), = G.sample_tasks(grid, 1, rng, corner_cutting=cc, min_component=8)
        gt = G.task_ground_truth(grid, s, t, corner_cutting=cc)
        res = theta_star(grid, s, t, corner_cutting=cc)
        assert gt.theta_cost == res.cost
        np.testing.assert_array_equal(np.argwhere(gt.theta_cells),
                                      np.unique(theta_path_cells(grid, res.path), axis=0))
        np.testing.assert_array_equal(gt.hstar, dijkstra(grid, t, corner_cutting=cc))


def test_gbfs_takes_the_shorter_parent_of_a_closed_node():
    # found by a random search: GBFS reaches a closed node again, cheaper; without taking
    # the shorter parent its path would cost 8.83 instead of 8.24 (same expansions)
    grid = np.array([[0, 1, 0, 1, 0, 0], [0, 0, 1, 0, 0, 0], [0, 0, 1, 0, 0, 0],
                     [0, 0, 0, 0, 0, 0], [0, 0, 0, 1, 0, 0], [0, 0, 0, 0, 0, 0]], bool)
    score = np.array([[0.70, 0.33, 0.18, 0.67, 0.36, 0.33], [0.94, 0.20, 0.51, 0.02, 0.16, 0.88],
                      [0.79, 0.56, 0.22, 0.56, 0.01, 0.71], [0.72, 0.65, 0.61, 0.07, 0.25, 0.57],
                      [0.39, 0.99, 0.92, 0.15, 0.59, 0.70], [0.14, 0.31, 0.72, 0.90, 0.34, 0.24]])
    s, t = (0, 0), (5, 5)
    sc = {(r, c): score[r, c] for r in range(6) for c in range(6)}
    res = gbfs(grid, s, t, score, corner_cutting=True)
    found, path, exps = ref_search(grid, s, t, cc=True, mode="gbfs", score=sc, reopen=False)
    assert found and (res.found, res.expansions) == (True, exps) == (True, 24)
    np.testing.assert_array_equal(res.path, path)
    check_path(grid, res, s, t, True)
    assert res.cost == pytest.approx(4 + 3 * SQRT2)  # 8.24; the first parents gave 6 + 2 * SQRT2
