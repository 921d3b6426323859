"""Jump Point Search and JPS+: optimal (A*'s cost) under both move rules, a valid full
path, JPS's counts (jump points expanded, cells scanned) as a plain cell-by-cell
reference of the documented rules gives them, JPS+'s table kept by content, and the
places they are offered (batch, solve, planners, CLI)."""

from __future__ import annotations

import heapq
import math
import os

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from transpath.grid import SQRT2, path_cost
from transpath.search import astar, jps, jps_plus, search_batch, solve

pytestmark = pytest.mark.usefixtures("search_warm")
SETTINGS = settings(max_examples=int(os.environ.get("TRANSPATH_HYPOTHESIS_EXAMPLES", "150")),
                    deadline=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


@st.composite
def tasks(draw):
    """(grid, start, goal): random cells or random rectangles (open areas, long jumps),
    shapes up to 40 x 40 and thin ones up to 150 long (jumps across 64-cell words)."""
    if draw(st.booleans()):
        h, w = draw(st.integers(1, 40)), draw(st.integers(1, 40))
    else:
        h, w = draw(st.integers(1, 4)), draw(st.integers(60, 150))
        if draw(st.booleans()):
            h, w = w, h
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    if draw(st.booleans()):
        grid = rng.random((h, w)) < draw(st.sampled_from([0.0, 0.1, 0.25, 0.4]))
    else:
        grid = np.zeros((h, w), bool)
        for _ in range(draw(st.integers(0, 12))):
            r, c = rng.integers(0, h), rng.integers(0, w)
            grid[r:r + rng.integers(1, 8), c:c + rng.integers(1, 8)] = True
    free = np.argwhere(~grid)
    if len(free) == 0:
        grid[0, 0] = False
        free = np.argwhere(~grid)
    s = tuple(int(v) for v in free[draw(st.integers(0, len(free) - 1))])
    t = tuple(int(v) for v in free[draw(st.integers(0, len(free) - 1))])
    return grid, s, t


# ------------------------------------------------------------------ reference
def reference_jps(grid, s, t, cc):
    """JPS cell by cell, straight from the rules in ``search/_jps.py``'s docstring, with
    A*'s order (smallest f, largest g, first pushed) and canonical counts: (found, cost,
    expansions, scanned)."""
    h, w = grid.shape

    def free(r, c):
        return 0 <= r < h and 0 <= c < w and not grid[r, c]

    dirs = [(-1, 0), (1, 0), (0, -1), (0, 1), (-1, -1), (-1, 1), (1, -1), (1, 1)]
    scanned = 0

    def jump(r, c, dr, dc):
        nonlocal scanned
        steps = 0
        while True:
            if dr and dc and not cc and not (free(r + dr, c) and free(r, c + dc)):
                return None
            r, c = r + dr, c + dc
            if not free(r, c):
                return None
            steps += 1
            scanned += 1
            if (r, c) == t:
                return (r, c), steps
            if dr and dc:
                if cc and ((not free(r, c - dc) and free(r + dr, c - dc))
                           or (not free(r - dr, c) and free(r - dr, c + dc))):
                    return (r, c), steps
                if jump(r, c, 0, dc) or jump(r, c, dr, 0):
                    return (r, c), steps
            else:
                for side in (-1, 1):
                    sr, sc = (side, 0) if dr == 0 else (0, side)
                    if cc and not free(r + sr, c + sc) and free(r + sr + dr, c + sc + dc):
                        return (r, c), steps
                    if not cc and free(r + sr, c + sc) and not free(r + sr - dr, c + sc - dc):
                        return (r, c), steps

    def successors(r, c, dr, dc):
        keep = {(dr, dc)}
        if dr and dc:
            keep |= {(dr, 0), (0, dc)}
            if cc and not free(r, c - dc) and free(r + dr, c - dc):
                keep.add((dr, -dc))
            if cc and not free(r - dr, c) and free(r - dr, c + dc):
                keep.add((-dr, dc))
        else:
            for side in (-1, 1):
                sr, sc = (side, 0) if dr == 0 else (0, side)
                if cc and not free(r + sr, c + sc) and free(r + sr + dr, c + sc + dc):
                    keep.add((sr + dr, sc + dc))
                if not cc and free(r + sr, c + sc) and not free(r + sr - dr, c + sc - dc):
                    keep |= {(sr, sc), (sr + dr, sc + dc)}
        return [d for d in dirs if d in keep]

    def f_of(a, b, n):
        dr, dc = abs(n[0] - t[0]), abs(n[1] - t[1])
        lo = min(dr, dc)
        return (float(a) + float(dr + dc - 2 * lo)) + (float(b) + float(lo)) * SQRT2

    cnt = {s: (0, 0)}
    g = {s: 0.0}
    parent = {s: None}
    closed = set()
    heap = [(f_of(0, 0, s), -0.0, 0, s)]
    seq = 1
    expansions = 0
    while heap:
        _, ng, _, n = heapq.heappop(heap)
        if n in closed or -ng != g[n]:
            continue
        closed.add(n)
        expansions += 1
        if n == t:
            a, b = cnt[t]
            return True, float(a) + float(b) * SQRT2, expansions, scanned
        p = parent[n]
        if p is None:
            todo = dirs
        else:
            todo = successors(*n, int(np.sign(n[0] - p[0])), int(np.sign(n[1] - p[1])))
        for dr, dc in todo:
            hit = jump(*n, dr, dc)
            if hit is None:
                continue
            m, steps = hit
            a, b = cnt[n]
            a, b = (a, b + steps) if dr and dc else (a + steps, b)
            gm = float(a) + float(b) * SQRT2
            if m in closed or (m in g and not gm < g[m]):
                continue
            cnt[m], g[m], parent[m] = (a, b), gm, n
            heapq.heappush(heap, (f_of(a, b, m), -gm, seq, m))
            seq += 1
    return False, math.inf, expansions, scanned


def check_path(grid, res, s, t, cc):
    assert res.path.dtype == np.int64 and res.path.shape[1] == 2
    assert tuple(res.path[0]) == s and tuple(res.path[-1]) == t
    # path_cost raises unless every step is a legal move under the rule
    assert path_cost(grid, res.path, cc) == pytest.approx(res.cost, abs=1e-9)
    assert len({tuple(p) for p in res.path}) == len(res.path)


# ------------------------------------------------------------------ properties
@SETTINGS
@given(tasks(), st.booleans())
def test_jps_is_optimal_with_a_valid_path(task, cc):
    grid, s, t = task
    ref = astar(grid, s, t, corner_cutting=cc)
    res = jps(grid, s, t, corner_cutting=cc)
    assert res.found == ref.found
    if ref.found:
        assert res.cost == pytest.approx(ref.cost, abs=1e-9)
        check_path(grid, res, s, t, cc)
    else:
        assert res.cost == math.inf and res.path.shape == (0, 2)
    assert isinstance(res.scanned, int) and res.scanned >= 0
    assert ref.scanned is None
    plus = jps_plus(grid, s, t, corner_cutting=cc)
    assert plus.found == ref.found and plus.cost == res.cost  # the same canonical float
    assert plus.scanned == 0
    if plus.found:
        check_path(grid, plus, s, t, cc)


@SETTINGS
@given(tasks(), st.booleans())
def test_jps_counts_match_cell_by_cell_reference(task, cc):
    """The block (64-cell) jumps stop where the cell-by-cell rules stop: same jump
    points expanded, same cells scanned, same cost."""
    grid, s, t = task
    found, cost, expansions, scanned = reference_jps(grid, s, t, cc)
    res = jps(grid, s, t, corner_cutting=cc, return_expanded=True)
    assert (res.found, res.expansions, res.scanned) == (found, expansions, scanned)
    assert res.cost == cost  # the same canonical float
    assert res.expanded.sum() == res.expansions  # a jump point is expanded once


# ------------------------------------------------------------------ edge cases
@pytest.mark.parametrize("fn", [jps, jps_plus])
@pytest.mark.parametrize("cc", [True, False])
def test_start_equals_goal(fn, cc):
    res = fn(np.zeros((4, 5), bool), (2, 3), (2, 3), corner_cutting=cc)
    assert res.found and res.cost == 0.0 and res.expansions == 1 and res.scanned == 0
    np.testing.assert_array_equal(res.path, [[2, 3]])


@pytest.mark.parametrize("fn", [jps, jps_plus])
@pytest.mark.parametrize("cc", [True, False])
def test_unreachable_goal(fn, cc):
    grid = np.zeros((5, 70), bool)
    grid[:, 66] = True
    res = fn(grid, (0, 0), (4, 69), corner_cutting=cc)
    assert not res.found and res.cost == math.inf and res.path.shape == (0, 2)
    assert res.expansions >= 1


def test_jps_plus_table_follows_the_grid_content():
    """The jump table is kept by content and rule: an array edited in place, or the
    other rule, gets a table of its own."""
    grid = np.zeros((20, 90), bool)
    a = jps_plus(grid, (0, 0), (19, 89))
    assert a.cost == pytest.approx(19 * SQRT2 + 70)
    grid[:, 40] = True
    grid[19, 40] = False
    for cc in (True, False):
        b = jps_plus(grid, (0, 0), (19, 89), corner_cutting=cc)
        assert b.cost == pytest.approx(astar(grid, (0, 0), (19, 89), corner_cutting=cc).cost,
                                       abs=1e-9)
        check_path(grid, b, (0, 0), (19, 89), cc)
    grid[19, 40] = True
    assert not jps_plus(grid, (0, 0), (19, 89)).found


def test_corner_rules():
    grid = np.array([[0, 1], [1, 0]], dtype=bool)
    assert jps(grid, (0, 0), (1, 1), corner_cutting=True).cost == pytest.approx(SQRT2)
    assert not jps(grid, (0, 0), (1, 1), corner_cutting=False).found
    open_ = np.zeros((300, 300), bool)
    res = jps(open_, (0, 0), (299, 299))
    assert res.cost == 299 * SQRT2 and len(res.path) == 300 and res.expansions == 2


def test_bad_cells():
    grid = np.zeros((3, 3), bool)
    grid[1, 1] = True
    with pytest.raises(ValueError, match="start .* blocked"):
        jps(grid, (1, 1), (0, 0))
    with pytest.raises(ValueError, match="goal"):
        jps(grid, (0, 0), (0, 9))


# ------------------------------------------------------------------ where it is offered
def test_batch_matches_single_calls_and_shares_buffers():
    rng = np.random.default_rng(11)
    grids, starts, goals = [], [], []
    for shape in [(30, 30), (5, 90), (30, 30), (70, 3), (30, 30)]:
        g = rng.random(shape) < 0.2
        free = np.argwhere(~g)
        grids.append(g)
        starts.append(free[0])
        goals.append(free[-1])
    for cc in (True, False):
        for name, single in (("jps", jps), ("jps_plus", jps_plus)):
            batch = search_batch(name, grids, np.array(starts), np.array(goals),
                                 corner_cutting=cc, return_expanded=True)
            for i, res in enumerate(batch):
                astar(grids[i], starts[i], goals[i])  # A* on the same stamp array in between
                ref = single(grids[i], starts[i], goals[i], corner_cutting=cc,
                             return_expanded=True)
                assert (res.found, res.cost, res.expansions, res.scanned) == (
                    ref.found, ref.cost, ref.expansions, ref.scanned), (name, i)
                np.testing.assert_array_equal(res.path, ref.path)
                np.testing.assert_array_equal(res.expanded, ref.expanded)
    one = search_batch("jps_plus", grids[0], np.array(starts[:1] * 3), np.array(goals[:1] * 3))
    assert len({r.cost for r in one}) == 1
    with pytest.raises(ValueError, match="takes no weight"):
        search_batch("jps", grids[0], np.array([starts[0]]), np.array([goals[0]]), weight=2.0)


def test_solve_planner_and_cli(tmp_path):
    from transpath.cli import app
    from transpath.io import write_map
    from transpath.planning.planners import Planner

    rng = np.random.default_rng(5)
    grid = rng.random((40, 50)) < 0.25
    grid[0, 0] = grid[39, 49] = False
    a = astar(grid, (0, 0), (39, 49), corner_cutting=False)
    r = solve(grid, (0, 0), (39, 49), "jps", corner_cutting=False)
    assert r.found == a.found and r.cost == pytest.approx(a.cost, abs=1e-9)
    assert solve(grid, (0, 0), (39, 49), "jps_plus", corner_cutting=False).cost == r.cost
    p = Planner("jps", corner_cutting=False).plan(grid, (0, 0), (39, 49))
    assert p.cost == r.cost and p.scanned == r.scanned and p.expansions == r.expansions
    write_map(tmp_path / "m.map", grid)
    out = CliRunner().invoke(app, ["solve", str(tmp_path / "m.map"), "--start", "0,0",
                                   "--goal", "39,49", "--algorithm", "jps", "--json",
                                   "--no-corner-cutting"])
    assert out.exit_code in (0, 1), out.output
    import json

    (row,) = [json.loads(x) for x in out.stdout.splitlines() if x.startswith("{")]
    assert row["found"] == a.found and row["scanned"] == r.scanned
