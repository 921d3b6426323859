"""Ground truth: h*, cf, any-angle fields, Theta* path cells, PPM, task sampling."""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import require_shared, scipy_dist
from transpath.data import groundtruth as G
from transpath.errors import TranspathError
from transpath.grid import can_move, octile, octile_map
from transpath.search import _kernels as K
from transpath.search import line_of_sight


def random_grid(rng: np.random.Generator, h: int = 14, w: int = 17, p: float = 0.3) -> np.ndarray:
    return rng.random((h, w)) < p


def free_cell(grid: np.ndarray, rng: np.random.Generator) -> tuple[int, int]:
    cells = np.argwhere(~grid)
    r, c = cells[rng.integers(len(cells))]
    return int(r), int(c)


@pytest.mark.parametrize("cc", [True, False])
def test_hstar_matches_scipy(cc: bool) -> None:
    rng = np.random.default_rng(1)
    for _ in range(15):
        grid = random_grid(rng)
        goal = free_cell(grid, rng)
        ours = G.hstar_map(grid, goal, corner_cutting=cc)
        ref = scipy_dist(grid, goal, cc)
        assert np.array_equal(np.isinf(ours), np.isinf(ref))
        fin = np.isfinite(ref)
        np.testing.assert_allclose(ours[fin], ref[fin], atol=1e-9)


def test_cf_definition() -> None:
    rng = np.random.default_rng(2)
    grid = random_grid(rng, 20, 20, 0.35)
    goal = free_cell(grid, rng)
    hs = G.hstar_map(grid, goal)
    cf = G.cf_map(grid, goal)
    assert cf.dtype == np.float32 and cf[goal] == 1.0
    assert np.all(cf[grid] == 0) and np.all(cf[~grid & np.isinf(hs)] == 0)
    ok = np.isfinite(hs) & (hs > 0)
    np.testing.assert_allclose(cf[ok], octile_map(grid.shape, goal)[ok] / hs[ok], rtol=1e-6)
    assert cf.min() >= 0 and cf.max() <= 1


@pytest.mark.parametrize("cc", [True, False])
def test_anyangle_field_bounds_and_truncation(cc: bool) -> None:
    rng = np.random.default_rng(3)
    for _ in range(10):
        grid = random_grid(rng, 18, 18, 0.25)
        src = free_cell(grid, rng)
        aa = G.anyangle_distance(grid, src, corner_cutting=cc)
        d8 = G.hstar_map(grid, src, corner_cutting=cc)
        assert np.array_equal(np.isinf(aa), np.isinf(d8))  # same reachability
        fin = np.isfinite(d8)
        rr, cc_ = np.indices(grid.shape)
        eucl = np.hypot(rr - src[0], cc_ - src[1])
        assert np.all(aa[fin] <= d8[fin] + 1e-9)
        assert np.all(aa[fin] >= eucl[fin] - 1e-9)
        # truncation at a limit is exact below it
        limit = float(np.median(aa[fin]))
        h, w = grid.shape
        tr = K.theta_field(G.flat_grid(grid), h, w, src[0] * w + src[1], cc, limit)
        tr = tr.reshape(h, w)
        below = aa <= limit
        np.testing.assert_array_equal(tr[below], aa[below])
        assert np.all(np.isinf(tr[~below]))


def test_line_of_sight_rules() -> None:
    g = np.zeros((3, 3), dtype=bool)
    g[0, 1] = g[1, 0] = True  # a diagonal squeeze at the corner between (0,0) and (1,1)
    assert line_of_sight(g, (0, 0), (1, 1), corner_cutting=True)
    assert not line_of_sight(g, (0, 0), (1, 1), corner_cutting=False)
    rng = np.random.default_rng(4)
    for _ in range(200):  # symmetric, and a single step agrees with the move rule
        grid = random_grid(rng, 12, 12, 0.3)
        a, b = free_cell(grid, rng), free_cell(grid, rng)
        for cc in (True, False):
            ab = line_of_sight(grid, a, b, corner_cutting=cc)
            assert ab == line_of_sight(grid, b, a, corner_cutting=cc)
            if max(abs(a[0] - b[0]), abs(a[1] - b[1])) == 1:
                assert ab == can_move(grid, a, b, cc)


@pytest.mark.parametrize("cc", [True, False])
def test_ppm_is_one_on_theta_path_and_valid(cc: bool) -> None:
    rng = np.random.default_rng(5)
    for _ in range(8):
        grid = random_grid(rng, 24, 24, 0.25)
        (s, t, _), = G.sample_tasks(grid, 1, rng, corner_cutting=cc, min_component=8)
        h, w = grid.shape
        cost, flat_verts = K.theta_route(G.flat_grid(grid), h, w, s[0] * w + s[1], t[0] * w + t[1], cc)
        verts = [divmod(int(v), w) for v in flat_verts]
        assert verts[0] == s and verts[-1] == t
        length = sum(math.dist(a, b) for a, b in zip(verts, verts[1:], strict=False))
        assert abs(length - cost) < 1e-9
        for a, b in zip(verts, verts[1:], strict=False):
            assert line_of_sight(grid, a, b, corner_cutting=cc)
        mask = G.theta_path_mask(grid, s, t, corner_cutting=cc)
        assert mask[s] and mask[t] and not np.any(mask & grid)
        for costs in G.PPM_COSTS:
            p = G.ppm_map(grid, s, t, ppm_costs=costs, corner_cutting=cc)
            assert p.dtype == np.float32 and p.min() >= 0 and p.max() <= 1
            assert np.all(p[mask] == 1.0)
            assert np.all(p[grid] == 0)
            assert np.all((p == 0) | (p >= G.PPM_THRESHOLD))
            full = G.ppm_map(grid, s, t, ppm_costs=costs, threshold=0.0, corner_cutting=cc)
            keep = full >= G.PPM_THRESHOLD
            np.testing.assert_array_equal(p[keep], full[keep])  # truncated fields exact
        gt = G.task_ground_truth(grid, s, t, corner_cutting=cc)
        assert gt.optimal_cost == pytest.approx(scipy_dist(grid, t, cc)[s])
        assert gt.hardness == pytest.approx(gt.optimal_cost / octile(s, t))
        assert gt.theta_cost <= gt.optimal_cost + 1e-9
        np.testing.assert_array_equal(gt.theta_cells, mask)


def test_ppm_formula_8conn() -> None:
    """Off the path the 8conn PPM is d(s,g) / (d(s,n) + d(n,g)) where >= 0.95."""
    rng = np.random.default_rng(6)
    grid = random_grid(rng, 20, 20, 0.2)
    (s, t, _), = G.sample_tasks(grid, 1, rng)
    ds, dg = G.hstar_map(grid, s), G.hstar_map(grid, t)
    with np.errstate(invalid="ignore"):
        r = np.nan_to_num(np.minimum(dg[s] / (ds + dg), 1.0))
    r[r < 0.95] = 0
    p = G.ppm_map(grid, s, t, ppm_costs="8conn")
    off = ~G.theta_path_mask(grid, s, t)
    np.testing.assert_allclose(p[off], r[off], atol=1e-6)
    soft = G.ppm_map(grid, s, t, ppm_costs="soft-8conn", threshold=0.0)
    with np.errstate(invalid="ignore"):
        r10 = np.nan_to_num(np.minimum(dg[s] / (ds + dg), 1.0)) ** 10
    np.testing.assert_allclose(soft[off], r10[off], atol=1e-6)


@pytest.mark.parametrize("cc", [True, False])
def test_sample_tasks_rule(cc: bool) -> None:
    rng = np.random.default_rng(7)
    for _ in range(10):
        grid = random_grid(rng, 20, 20, 0.35)
        labels, sizes = G.components(G.flat_grid(grid), 20, 20, cc)
        for s, t, dist in G.sample_tasks(grid, 5, rng, corner_cutting=cc, min_component=10):
            assert not grid[s] and not grid[t] and s != t
            comp = sizes[labels[t[0] * 20 + t[1]]]
            assert comp >= 10 or comp == sizes.max()
            ref = scipy_dist(grid, t, cc).reshape(-1)
            reach = np.isfinite(ref)
            reach[t[0] * 20 + t[1]] = False
            n = int(reach.sum())
            farther = int((ref[reach] > ref[s[0] * 20 + s[1]] + 1e-9).sum())
            assert farther < math.ceil(n / 3)  # start is among the farthest third
            np.testing.assert_allclose(dist[reach], ref[reach])


def test_bad_input() -> None:
    grid = np.zeros((8, 8), dtype=bool)
    grid[3, 3] = True
    with pytest.raises(TranspathError, match="ppm_costs"):
        G.ppm_map(grid, (0, 0), (7, 7), ppm_costs="nope")
    with pytest.raises(ValueError, match="goal"):
        G.hstar_map(grid, (3, 3))
    with pytest.raises(ValueError, match="start"):
        G.ppm_map(grid, (9, 0), (7, 7))
    walled = np.zeros((5, 5), dtype=bool)
    walled[:, 2] = True
    with pytest.raises(TranspathError, match="not reachable"):
        G.task_ground_truth(walled, (0, 0), (0, 4))
    # free cells, but no two connected: a checkerboard, corner cutting forbidden
    checker = (np.add.outer(np.arange(6), np.arange(6)) % 2).astype(bool)
    assert (~checker).sum() == 18
    with pytest.raises(TranspathError, match="no two connected"):
        G.sample_tasks(checker, 1, np.random.default_rng(), corner_cutting=False)
    with pytest.raises(TranspathError, match="no two connected"):  # no free cell at all
        G.sample_tasks(np.ones((4, 4), dtype=bool), 1, np.random.default_rng())


def test_official_examples_h_and_cf() -> None:
    """h* and cf reproduce the official files; the default PPM overlaps the official one."""
    folder = require_shared("transpath_examples")
    from transpath.io.transpath_xml import read_transpath_xml

    ious = []
    for i in range(9):
        grid, s, t, hm_h = read_transpath_xml(folder / f"heatmap_{i}_h.xml")
        *_, hm_k = read_transpath_xml(folder / f"heatmap_{i}_k.xml")
        *_, hm_f = read_transpath_xml(folder / f"heatmap_{i}_f.xml")
        hs = G.hstar_map(grid, t)
        fin = np.isfinite(hs)
        assert np.abs(hs[fin] - hm_h[fin]).max() < 1e-3
        assert np.abs(G.cf_map(grid, t) - hm_k).max() < 1e-3
        p = G.ppm_map(grid, s, t) > 0
        off = hm_f >= 0.95
        ious.append((p & off).sum() / (p | off).sum())
    assert np.mean(ious) > 0.6
