"""Learned guidance over jump points (``benchmarks/guided_jps_lib.py``: measured, not shipped,
so it lives with the benchmarks that use it): its plain-JPS mode is JPS
(same jump points, scanned cells, cost and path), every guided mode finds a legal path
whenever A* does and reports that path's cost, Focal keeps its bound (optimal at w = 1),
WA*+CF with cf = 1 and GBFS on a flat score (A*'s order) are optimal, and the busy-wait changes nothing but time."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from transpath.errors import TranspathError
from transpath.grid import path_cost
from transpath.search import astar, jps

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
from guided_jps_lib import guided_jps_batch  # noqa: E402


@pytest.fixture(autouse=True, scope="module")
def _compiled(background_kernels):
    """The kernels, compiled in the background since the start of the run (tests/conftest.py)."""


SETTINGS = settings(max_examples=60, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


@st.composite
def tasks(draw):
    """(grid, start, goal, score map): random cells or rectangles, up to 32 x 32 and thin
    ones up to 140 long (jumps across 64-cell words)."""
    if draw(st.booleans()):
        h, w = draw(st.integers(1, 32)), draw(st.integers(1, 32))
    else:
        h, w = draw(st.integers(1, 4)), draw(st.integers(60, 140))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    if draw(st.booleans()):
        grid = rng.random((h, w)) < draw(st.sampled_from([0.0, 0.15, 0.3, 0.45]))
    else:
        grid = np.zeros((h, w), bool)
        for _ in range(draw(st.integers(0, 10))):
            r, c = rng.integers(0, h), rng.integers(0, w)
            grid[r:r + rng.integers(1, 7), c:c + rng.integers(1, 7)] = True
    free = np.argwhere(~grid)
    if len(free) == 0:
        grid[0, 0] = False
        free = np.argwhere(~grid)
    s = tuple(int(v) for v in free[draw(st.integers(0, len(free) - 1))])
    t = tuple(int(v) for v in free[draw(st.integers(0, len(free) - 1))])
    return grid, s, t, rng.random((h, w))


def _one(alg, grid, s, t, m=None, **kw):
    return guided_jps_batch(alg, [grid], np.array([s]), np.array([t]),
                            None if m is None else [m], **kw)[0]


def _check_path(grid, s, t, r, cc):
    assert tuple(r.path[0]) == s and tuple(r.path[-1]) == t
    assert math.isclose(path_cost(grid, r.path, cc), r.cost, rel_tol=1e-9, abs_tol=1e-9)


@SETTINGS
@given(tasks(), st.booleans())
def test_plain_mode_is_jps(task, cc):
    grid, s, t, _ = task
    ref = jps(grid, s, t, corner_cutting=cc)
    r = _one("jps", grid, s, t, corner_cutting=cc)
    assert (r.found, r.expansions, r.scanned) == (ref.found, ref.expansions, ref.scanned)
    assert r.cost == ref.cost
    np.testing.assert_array_equal(r.path, ref.path)


@SETTINGS
@given(tasks(), st.booleans())
def test_guided_modes_find_legal_paths(task, cc):
    grid, s, t, score = task
    opt = astar(grid, s, t, corner_cutting=cc)
    for alg, m, kw in (("gbfs", score, {}), ("gbfs", -score, {}),
                       ("gbfs", np.zeros_like(score), {}),
                       ("focal_search", score, {"weight": 2.0}),
                       ("focal_search", score, {"weight": 1.0}),
                       ("wastar_cf", score, {}), ("wastar_cf", np.ones_like(score), {})):
        r = _one(alg, grid, s, t, m, corner_cutting=cc, **kw)
        assert r.found == opt.found, (alg, kw)
        if not opt.found:
            assert r.cost == math.inf and len(r.path) == 0
            continue
        _check_path(grid, s, t, r, cc)
        assert r.cost >= opt.cost - 1e-9
        if alg == "focal_search":
            assert r.cost <= kw["weight"] * opt.cost + 1e-9, kw
        if ((alg == "wastar_cf" and float(m.min()) == 1.0)  # f = g + octile
                or (alg == "gbfs" and not m.any())):  # A*'s order (score ties)
            assert math.isclose(r.cost, opt.cost, rel_tol=1e-12, abs_tol=1e-9)


def test_busy_wait_changes_no_result():
    rng = np.random.default_rng(5)
    grid = rng.random((30, 30)) < 0.25
    free = np.argwhere(~grid)
    s, t = tuple(free[0]), tuple(free[-1])
    score = rng.random(grid.shape)
    for alg in ("jps", "gbfs"):
        a = _one(alg, grid, s, t, None if alg == "jps" else score)
        b = _one(alg, grid, s, t, None if alg == "jps" else score, spin=50)
        assert (a.found, a.cost, a.expansions, a.scanned) == (b.found, b.cost, b.expansions,
                                                              b.scanned)


def test_batch_matches_single_calls_and_checks_arguments():
    rng = np.random.default_rng(1)
    grids = [rng.random((20, 24)) < 0.2 for _ in range(3)] + [rng.random((9, 9)) < 0.2]
    starts, goals = [], []
    for g in grids:
        g[0, 0] = g[-1, -1] = False
        starts.append((0, 0))
        goals.append((g.shape[0] - 1, g.shape[1] - 1))
    maps = [rng.random(g.shape) for g in grids]
    batch = guided_jps_batch("focal_search", grids, np.array(starts), np.array(goals), maps)
    for g, s, t, m, r in zip(grids, starts, goals, maps, batch, strict=True):
        one = _one("focal_search", g, s, t, m)
        assert (one.found, one.cost, one.expansions) == (r.found, r.cost, r.expansions)
    with pytest.raises(TranspathError, match="algorithm"):
        guided_jps_batch("astar", grids, np.array(starts), np.array(goals))
    with pytest.raises(TranspathError, match="maps"):
        guided_jps_batch("gbfs", grids, np.array(starts), np.array(goals))
    with pytest.raises(TranspathError, match="weight"):
        guided_jps_batch("focal_search", grids, np.array(starts), np.array(goals), maps,
                         weight=0.5)
