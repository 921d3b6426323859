"""The coarse-to-fine guidance for maps larger than one network tile (transpath.planning.pyramid)."""

import numpy as np
import pytest

from transpath.errors import TranspathError
from transpath.planning.pyramid import (
    PyramidConfig,
    corridor_score,
    level_grid,
    native_side,
    needs_pyramid,
    pool_fraction,
    pyramid_levels,
    pyramid_ppm,
    route_windows,
)
from transpath.search import astar


def random_grid(h, w, density=0.25, seed=0):
    rng = np.random.default_rng(seed)
    g = rng.random((h, w)) < density
    g[0, 0] = g[-1, -1] = False
    return g


def test_levels_and_pooling():
    assert pyramid_levels((64, 64)) == [1]
    assert pyramid_levels((256, 256)) == [4, 2, 1]
    assert pyramid_levels((65, 10)) == [2, 1]
    assert pyramid_levels((481, 530)) == [16, 8, 4, 2, 1]
    assert not needs_pyramid((64, 64)) and needs_pyramid((64, 65))
    g = np.zeros((3, 5), bool)
    g[0, 0] = g[0, 1] = g[1, 0] = True
    frac = pool_fraction(g, 2)
    # the block beyond the edge counts as blocked: (2 x 3) blocks
    assert frac.shape == (2, 3)
    np.testing.assert_allclose(frac, [[0.75, 0.0, 0.5], [0.5, 0.5, 0.75]])


def test_level_grid_relaxes_until_start_and_goal_connect():
    g = np.zeros((8, 8), bool)
    g[:, 4:6] = True  # a two-cell wall with a door one row high: its 2x2 block is half blocked
    g[3, 4:6] = False
    strict = pool_fraction(g, 2) > 0.25
    assert strict[:, 2].all()  # at 0.25 the wall closes the door...
    lg = level_grid(g, 2, (0, 0), (0, 7), threshold=0.25)
    assert not lg[1, 2]  # ...so the pool is relaxed until the door opens
    assert not lg[0, 0] and not lg[0, 3]
    assert level_grid(g, 1, (0, 0), (0, 7)) is g


def test_route_windows_stay_in_the_tile_on_free_cells():
    g = random_grid(200, 150, seed=1)
    r = astar(g, (0, 0), (199, 149), corner_cutting=True)
    cfg = PyramidConfig()
    wins = route_windows(g, [tuple(c) for c in r.path], cfg)
    assert len(wins) >= r.cost / cfg.step - 1
    for sub, a0, a1, r0, c0 in wins:
        assert sub.shape == (64, 64) and sub.dtype == bool
        assert not sub[a0] and not sub[a1]
        h, w = min(64, 200 - r0), min(64, 150 - c0)
        np.testing.assert_array_equal(sub[:h, :w], g[r0:r0 + h, c0:c0 + w])
        assert sub[h:, :].all() and sub[:, w:].all()  # beyond the edge: blocked


def test_corridor_score():
    p = np.zeros((5, 5), np.float32)
    p[2, 2] = 0.6
    p[0, 4] = 0.3
    s = corridor_score(p, 0.5, 1)
    assert s.dtype == np.float32
    assert (s[1:4, 1:4] == 1.0).all()  # the dilated corridor
    assert s[0, 4] == pytest.approx(0.3) and s[4, 4] == 0.0
    assert corridor_score(np.full((2, 2), 1.0, np.float32), 0.5, 0).max() == 1.0
    banded = corridor_score(p, 0.5, 1, levels=4)  # outside the corridor: 4 bands
    assert banded[0, 4] == 0.25 and (banded[1:4, 1:4] == 1.0).all()
    with pytest.raises(TranspathError, match="tile"):
        PyramidConfig(tile=60)
    with pytest.raises(TranspathError, match="reach"):
        PyramidConfig(reach=40)


def test_pyramid_ppm_feeds_the_network_tiles_only_and_batches_tasks():
    grids = [random_grid(300, 200, seed=2), random_grid(130, 90, seed=3)]
    starts = np.array([[0, 0], [0, 0]])
    goals = np.array([[299, 199], [129, 89]])
    calls = []

    def predict(g, s, t):  # a stand-in network: PPM = closeness to the local segment
        calls.append(g.shape)
        assert g.dtype == bool and g.shape[1:] == (64, 64)
        assert not g[np.arange(len(g)), s[:, 0], s[:, 1]].any()
        assert not g[np.arange(len(g)), t[:, 0], t[:, 1]].any()
        rr, cc = np.mgrid[:64, :64]
        out = np.zeros(g.shape, np.float32)
        for i in range(len(g)):
            d = np.abs((t[i, 0] - s[i, 0]) * (cc - s[i, 1]) - (t[i, 1] - s[i, 1]) * (rr - s[i, 0]))
            out[i] = np.exp(-d / (1.0 + np.hypot(*(t[i] - s[i]))))
        return out

    # levels: 300x200 -> [8, 4, 2, 1], 130x90 -> [4, 2, 1]: one network call per round
    every = PyramidConfig(skip_levels=False)
    maps, guide = pyramid_ppm(grids, starts, goals, predict, every)  # top level: A* on blocks
    assert len(calls) == 3  # no network at the top level
    assert calls[0][0] > 2  # both tasks' windows of the first level below the top, one batch
    assert [m.shape for m in maps] == [(300, 200), (130, 90)]
    assert all(m.dtype == np.float32 and m.min() >= 0 and m.max() <= 1 for m in maps)
    assert (guide > 0).all()
    again, guide2 = pyramid_ppm(grids, starts, goals, predict, every)
    for a, b in zip(maps, again, strict=True):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(guide, guide2)
    calls.clear()  # the default: from the block route straight to full size, one batch
    maps, _ = pyramid_ppm(grids, starts, goals, predict)
    assert len(calls) == 1 and calls[0][0] > 2
    assert [m.shape for m in maps] == [(300, 200), (130, 90)]


def test_pyramid_cache_and_groups_change_nothing(monkeypatch):
    """Reused level arrays (zeroed where written), cached block graphs and pooled
    fractions, and tasks cut into groups give exactly the maps of a fresh single run."""
    import transpath.planning.pyramid as PY

    rng = np.random.default_rng(4)
    grid = random_grid(200, 170, seed=5)
    free = np.argwhere(~grid)
    pick = rng.choice(len(free), (6, 2), replace=False)
    starts, goals = free[pick[:, 0]], free[pick[:, 1]]

    def predict(g, s, t):
        rr, cc = np.mgrid[:64, :64]
        d = np.hypot(rr[None] - s[:, 0, None, None], cc[None] - s[:, 1, None, None])
        return np.exp(-d / 20.0).astype(np.float32) * (~g)

    fresh, guide = pyramid_ppm([grid] * 6, starts, goals, predict)
    cache = PY.PyramidCache()
    monkeypatch.setattr(PY, "GROUP_CELLS", 2 * grid.size)  # three groups of two tasks
    for _ in range(2):  # the second pass takes every level array from the pool
        maps, guide2 = pyramid_ppm([grid.copy()] * 6, starts, goals, predict, cache=cache)
        for a, b in zip(fresh, maps, strict=True):
            np.testing.assert_array_equal(a, b)
        np.testing.assert_array_equal(guide, guide2)
    assert cache.pool.free and len(cache._per_map) == 1  # one map, found by its content
    for arrays in cache.pool.free.values():
        assert all(not a.any() for a in arrays)  # handed back zeroed
    # the same array edited in place is another map: nothing stale is reused
    pyramid_ppm([grid] * 6, starts, goals, predict, cache=cache)
    grid[60:140, 85] = True
    grid[tuple(starts.T)] = False
    grid[tuple(goals.T)] = False
    edited, _ = pyramid_ppm([grid] * 6, starts, goals, predict, cache=cache)
    for a, b in zip(pyramid_ppm([grid] * 6, starts, goals, predict)[0], edited, strict=True):
        np.testing.assert_array_equal(a, b)
    assert len(cache._per_map) == 2


@pytest.fixture(scope="module")
def ppm_planners():
    from transpath.planning.planners import Planner

    return {n: Planner.from_pretrained(n, corner_cutting=False) for n in ("gbfs-ppm", "focal-ppm")}


def test_planner_keeps_its_pyramid_cache_until_cleared(ppm_planners):
    from transpath.search.workspace import WORKSPACE

    p = ppm_planners["gbfs-ppm"]
    grid = random_grid(150, 140, seed=8)
    first = p.plan(grid, (0, 0), (149, 139))
    cache = p._pyramid_cache
    assert cache is not None and len(cache._per_map) == 1
    again = p.plan(grid.copy(), (0, 0), (149, 139))  # another array, same map: reused
    assert p._pyramid_cache is cache and len(cache._per_map) == 1
    assert (again.cost, again.expansions) == (first.cost, first.expansions)
    p.clear_cache()
    assert p._pyramid_cache is None and WORKSPACE.cells == 0
    assert p.plan(grid, (0, 0), (149, 139)).expansions == first.expansions


def test_planners_use_the_pyramid_on_large_grids(ppm_planners):
    from transpath.grid import path_cost

    g = random_grid(160, 130, density=0.2, seed=4)
    s, t = (0, 0), (159, 129)
    ref = astar(g, s, t, corner_cutting=False)
    for name, p in ppm_planners.items():
        assert p.uses_pyramid(g.shape) and not p.uses_pyramid((64, 64))
        r = p.plan(g, s, t)
        assert r.found and tuple(r.path[0]) == s and tuple(r.path[-1]) == t
        assert r.cost == pytest.approx(path_cost(g, r.path, corner_cutting=False))
        assert ref.cost - 1e-9 <= r.cost
        assert 0 < r.guide_expansions < r.expansions
        assert r.predicted.shape == g.shape and r.predicted.max() == 1.0
        if name == "focal-ppm":
            assert r.cost <= 2 * ref.cost + 1e-9


def test_search_memory_is_checked_before_allocating(monkeypatch):
    import transpath.search as search
    import transpath.search.checks as checks

    monkeypatch.setattr(checks, "physical_memory", lambda: 200 * 2**20)  # 200 MiB
    g = np.zeros((1200, 1200), bool)  # 1.44M cells x 96 B = 132 MiB > 100 MiB
    with pytest.raises(TranspathError, match=r"grid 1200x1200: a search needs about"):
        search.astar(g, (0, 0), (5, 5))
    with pytest.raises(TranspathError, match=r"grid 1200x1200"):
        search.search_batch("astar", g[None], np.array([[0, 0]]), np.array([[5, 5]]))
    assert search.astar(g[:500], (0, 0), (5, 5)).found  # 0.5M cells fit


@pytest.mark.parametrize("cc", [True, False])
def test_block_graph_connects_exactly_what_the_map_connects(cc):
    from scipy import ndimage
    from scipy.sparse import csgraph

    from transpath.planning.pyramid import block_graph

    for seed in range(4):
        g = random_grid(37, 50, density=0.35, seed=seed)
        bg = block_graph(g, 4, corner_cutting=cc)
        # cells' components in the map (diagonal moves need free sides without cc)
        st = np.ones((3, 3), bool) if cc else ndimage.generate_binary_structure(2, 1)
        lab, _ = ndimage.label(~g, structure=st)
        _, comp = csgraph.connected_components(bg.edges, directed=False)
        free = ~g
        # two free cells are connected in the map iff their block components are in the graph
        rr, cc_ = np.nonzero(free)
        ids = bg.labels[rr, cc_]
        assert (ids > 0).all()
        pairs = {}
        for a, b in zip(lab[rr, cc_], comp[ids], strict=True):
            pairs.setdefault(a, set()).add(b)
        assert all(len(v) == 1 for v in pairs.values())  # one map component -> one graph one
        assert len({next(iter(v)) for v in pairs.values()}) == len(pairs)  # and back
        # a component's cell lies in its block and is free
        cells = bg.cells[1:]
        assert free[cells[:, 0], cells[:, 1]].all()
        assert (bg.labels[cells[:, 0], cells[:, 1]] == np.arange(1, len(cells) + 1)).all()


def test_block_route_takes_the_door_a_pooled_grid_misses():
    from transpath.planning.pyramid import block_graph

    g = np.zeros((64, 64), bool)
    g[:, 33] = True  # a one-cell wall: its 4x4 blocks are only 25% blocked...
    g[60, 33] = False  # ...with the one door at the bottom
    assert not (pool_fraction(g, 4) > 0.25).any()  # the pooled grid has no wall at all
    route, exps, cost = block_graph(g, 4, corner_cutting=False).route((2, 2), (2, 62))
    assert route[0] == (2, 2) and route[-1] == (2, 62)
    assert max(r for r, _ in route) >= 56  # through the door
    assert cost >= astar(g, (2, 2), (2, 62), corner_cutting=False).cost - 8  # no shortcut
    assert exps > 0
    steps = np.abs(np.diff(np.array(route) // 4, axis=0)).max(axis=1)
    assert (steps <= 1).all()  # consecutive route cells lie in neighbouring blocks
    closed = g.copy()
    closed[60, 33] = True
    assert block_graph(closed, 4, False).route((2, 2), (2, 62))[0] is None


def test_corridor_score_in_windows_equals_the_whole_map():
    rng = np.random.default_rng(7)
    ppm = np.zeros((150, 130), np.float32)
    boxes = [(0, 0), (30, 40), (86, 66), (100, 100)]  # the last one clipped at the edge
    for r0, c0 in boxes:
        ppm[r0:r0 + 64, c0:c0 + 64] = np.maximum(ppm[r0:r0 + 64, c0:c0 + 64],
                                                 rng.random((64, 64))[:150 - r0, :130 - c0])
    for dilation in (0, 1, 2):
        whole = corridor_score(ppm, 0.5, dilation, 8)
        sparse = corridor_score(ppm, 0.5, dilation, 8, boxes=boxes, tile=64)
        np.testing.assert_array_equal(whole, sparse)


@pytest.mark.parametrize("spread", [0, 1])
def test_tube_holds_a_path_and_stops_the_flood(spread):
    """A network that knows nothing (PPM 0 everywhere) on a 256x256 maze: the tube (the
    top-level block route's components) holds a start-goal path under the map's rule, and
    GBFS on it expands far fewer cells than without it, at a valid path."""
    from transpath.data.families import family_map
    from transpath.search import gbfs

    g = family_map("maze", 256, seed=0, index=0)
    free = np.argwhere(~g)
    start, goal = tuple(free[0]), tuple(free[-1])
    assert astar(g, start, goal, corner_cutting=False).found

    def know_nothing(x, s, t):
        return np.zeros(x.shape, np.float32)

    # no background (the coarse route's blocks at 0.3 inside the windows): the tube alone
    on = PyramidConfig(tube_spread=spread, background=0.0)
    off = PyramidConfig(tube=0.0, background=0.0)
    (m_on,), _ = pyramid_ppm([g], np.array([start]), np.array([goal]), know_nothing, on,
                             map_corner_cutting=False)
    (m_off,), _ = pyramid_ppm([g], np.array([start]), np.array([goal]), know_nothing, off,
                              map_corner_cutting=False)
    assert m_off.max() == 0.0
    tube = m_on >= on.tube
    assert not (tube & g).any() and tube[start] and tube[goal]
    assert tube.sum() < 0.5 * (~g).sum()
    # a path of tube cells: its diagonal steps may pass beside cells out of the tube (free
    # on the map), so those neighbours stay open here
    from scipy import ndimage

    near = ndimage.binary_dilation(tube, structure=np.ones((3, 3), bool))
    assert astar(g | ~near, start, goal, corner_cutting=False).found
    assert near.sum() < 0.7 * (~g).sum()
    # the tube's own cells chain up from start to goal (diagonal steps between them)
    assert astar(g | ~tube, start, goal, corner_cutting=True).found
    r_on = gbfs(g, start, goal, m_on, corner_cutting=False)
    r_off = gbfs(g, start, goal, m_off, corner_cutting=False)
    assert r_on.found and r_off.found
    assert r_on.expansions < 0.6 * r_off.expansions
    with pytest.raises(TranspathError, match="tube"):
        PyramidConfig(tube=1.0)
    with pytest.raises(TranspathError, match="tube_spread"):
        PyramidConfig(tube_spread=-1)


def test_skip_levels_goes_from_the_block_route_to_full_size():
    g = random_grid(300, 200, seed=2)
    calls = []

    def predict(x, s, t):
        calls.append(len(x))
        return np.zeros(x.shape, np.float32)

    cfg = PyramidConfig(skip_levels=True)
    (m,), guide = pyramid_ppm([g], np.array([[0, 0]]), np.array([[299, 199]]), predict, cfg)
    assert len(calls) == 1  # levels [8, 1]: the network at full size only
    assert m.shape == (300, 200) and guide[0] > 0
    calls.clear()
    pyramid_ppm([g], np.array([[0, 0]]), np.array([[299, 199]]), predict,
                PyramidConfig(skip_levels=False))
    assert len(calls) == 3  # [8, 4, 2, 1]
    small = random_grid(100, 100, seed=1)  # levels [2, 1]: nothing to skip
    calls.clear()
    pyramid_ppm([small], np.array([[0, 0]]), np.array([[99, 99]]), predict, cfg)
    assert len(calls) == 1


def test_no_tube_up_to_128_cells():
    """At 128 cells a side (top level 2) the windows cover most of the map: no tube there,
    the same score maps as with the tube off."""
    g = random_grid(128, 128, density=0.3, seed=4)
    s, t = np.array([[0, 0]]), np.array([[127, 127]])

    def predict(x, a, b):
        return np.full(x.shape, 0.2, np.float32)

    (on,), _ = pyramid_ppm([g], s, t, predict, PyramidConfig())
    (off,), _ = pyramid_ppm([g], s, t, predict, PyramidConfig(tube=0.0))
    np.testing.assert_array_equal(on, off)
    (low,), _ = pyramid_ppm([g], s, t, predict, PyramidConfig(tube_from=2))
    assert (low >= 0.45).sum() > (on >= 0.45).sum()
    with pytest.raises(TranspathError, match="tube_from"):
        PyramidConfig(tube_from=1)


def test_native_side_follows_the_weights_training_sizes(ppm_planners):
    cfg = PyramidConfig()
    assert native_side(cfg) == 64 and native_side(cfg, {"train_map_sizes": "[64]"}) == 64
    assert native_side(cfg, {"train_map_sizes": "[64, 128]"}) == 128
    assert native_side(cfg, {"train_map_sizes": "[64, 128]"}, "gbfs-ppm") == 128
    assert native_side(cfg, {"train_map_sizes": "[64, 128]"}, "focal-ppm") == 128
    assert native_side(cfg, {"train_map_sizes": "[64, 128]"}, "focal-ppm-paper") == 64  # measured
    assert native_side(cfg, {"train_map_sizes": "not json"}) == 64
    assert native_side(PyramidConfig(native=96), {"train_map_sizes": "[64, 128]"}) == 96
    with pytest.raises(TranspathError, match="native"):
        PyramidConfig(native=4)
    from transpath.planning.planners import Planner

    p = ppm_planners["gbfs-ppm"]
    q = Planner("gbfs-ppm", p.model, weights_metadata={"train_map_sizes": "[64, 128]"})
    g = random_grid(128, 128, density=0.2, seed=3)
    assert p.uses_pyramid(g.shape) and not q.uses_pyramid(g.shape)
    f = Planner("focal-ppm-paper", p.model, weights_metadata={"train_map_sizes": "[64, 128]"})
    assert f.uses_pyramid(g.shape)  # the paper's FS+PPM keeps the pyramid (native_planners)
    assert q.uses_pyramid((129, 128))
    r = q.plan(g, (0, 0), (127, 127))  # the whole map in one network call
    assert r.found and r.guide_expansions == 0 and r.predicted.shape == (128, 128)
