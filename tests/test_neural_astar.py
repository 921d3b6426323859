"""Differentiable A* (transpath.nn.neural_astar): in the exact-selection limit it is the
compiled A*; the straight-through selection passes gradients to the cost map."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from transpath.errors import TranspathError
from transpath.nn.neural_astar import DifferentiableAstar
from transpath.search import astar


def _tasks(rng: np.random.Generator, n: int, h: int, w: int, density: float):
    grids, starts, goals = [], [], []
    while len(grids) < n:
        g = rng.random((h, w)) < density
        free = np.argwhere(~g)
        if len(free) < 2:
            continue
        i, j = rng.choice(len(free), 2, replace=False)
        grids.append(g)
        starts.append(free[i])
        goals.append(free[j])
    return np.stack(grids), np.stack(starts), np.stack(goals)


@pytest.mark.parametrize("cc", [True, False])
def test_exact_selection_equals_the_compiled_astar(cc: bool) -> None:
    rng = np.random.default_rng(11 + cc)
    grids, starts, goals = _tasks(rng, 24, 19, 23, 0.3)
    da = DifferentiableAstar(corner_cutting=cc, exact=True)
    out = da(torch.zeros(grids.shape, dtype=torch.float64), torch.from_numpy(grids),
             torch.from_numpy(starts), torch.from_numpy(goals))
    n_found = 0
    for i in range(len(grids)):
        ref = astar(grids[i], tuple(starts[i]), tuple(goals[i]), corner_cutting=cc,
                    return_expanded=True)
        assert bool(out.found[i]) == ref.found
        assert int(out.expansions[i]) == ref.expansions, i
        assert np.array_equal(out.histories[i].numpy() > 0.5, ref.expanded), i
        if ref.found:
            n_found += 1
            assert float(out.costs[i]) == pytest.approx(ref.cost, abs=1e-9)
            on = np.zeros(grids[i].shape, bool)
            on[ref.path[:, 0], ref.path[:, 1]] = True
            assert np.array_equal(out.paths[i].numpy() > 0.5, on), i
        else:
            assert out.paths[i].sum() == 0 and np.isinf(float(out.costs[i]))
    assert n_found >= 12


def test_soft_selection_finds_optimal_paths_on_open_grids_and_passes_gradients() -> None:
    rng = np.random.default_rng(3)
    grids, starts, goals = _tasks(rng, 6, 12, 12, 0.15)
    phi = torch.zeros(grids.shape, dtype=torch.float32, requires_grad=True)
    da = DifferentiableAstar(corner_cutting=True)
    out = da(phi, torch.from_numpy(grids), torch.from_numpy(starts), torch.from_numpy(goals))
    for i in range(len(grids)):
        ref = astar(grids[i], tuple(starts[i]), tuple(goals[i]))
        assert bool(out.found[i]) == ref.found
        if ref.found:  # the forward pass is a hard A* (ties may differ): optimal cost
            assert float(out.costs[i]) == pytest.approx(ref.cost, rel=1e-5)
    loss = out.histories.sum()
    loss.backward()
    assert phi.grad is not None and torch.isfinite(phi.grad).all()
    assert phi.grad.abs().sum() > 0


def test_a_cost_map_steers_the_search() -> None:
    grid = np.zeros((9, 9), dtype=bool)
    start, goal = (4, 0), (4, 8)
    phi = torch.zeros(1, 9, 9, dtype=torch.float64)
    phi[0, 3:6, 3:6] = 10.0  # an expensive block in the straight line's way
    da = DifferentiableAstar(exact=True)
    out = da(phi, torch.from_numpy(grid[None]), torch.tensor([start]), torch.tensor([goal]))
    assert out.found[0] and out.paths[0, 3:6, 3:6].sum() == 0
    assert float(out.costs[0]) > 8.0  # a detour around the block


def test_bad_input_is_refused() -> None:
    da = DifferentiableAstar()
    g = torch.zeros(1, 4, 4, dtype=torch.bool)
    g[0, 0, 0] = True
    with pytest.raises(TranspathError, match="free cells"):
        da(torch.zeros(1, 4, 4), g, torch.tensor([[0, 0]]), torch.tensor([[3, 3]]))
    with pytest.raises(TranspathError, match="same"):
        da(torch.zeros(1, 4, 4), torch.zeros(1, 4, 5, dtype=torch.bool),
           torch.tensor([[0, 0]]), torch.tensor([[3, 3]]))
    with pytest.raises(TranspathError, match="g_ratio"):
        DifferentiableAstar(g_ratio=1.0)


@pytest.mark.parametrize("cc", [True, False])
def test_exact_selection_with_a_cost_map_equals_the_compiled_costmap_astar(cc: bool) -> None:
    """The ``neural-astar`` planner searches with the compiled engine on the learned cost
    map: in the exact limit the differentiable search expands the same cells."""
    from transpath.grid import path_cost
    from transpath.search import astar_costmap, search_batch

    rng = np.random.default_rng(5 + cc)
    grids, starts, goals = _tasks(rng, 16, 17, 21, 0.25)
    phi = rng.random(grids.shape) * rng.choice([0.0, 0.3, 1.0], size=(len(grids), 1, 1))
    da = DifferentiableAstar(corner_cutting=cc, exact=True, move_costs=False)
    out = da(torch.from_numpy(phi), torch.from_numpy(grids), torch.from_numpy(starts),
             torch.from_numpy(goals))
    batch = search_batch("astar_costmap", grids, starts, goals, phi, corner_cutting=cc)
    for i in range(len(grids)):
        ref = astar_costmap(grids[i], tuple(starts[i]), tuple(goals[i]), phi[i],
                            corner_cutting=cc, return_expanded=True)
        assert batch[i].expansions == ref.expansions and batch[i].cost == ref.cost
        assert int(out.expansions[i]) == ref.expansions, i
        assert np.array_equal(out.histories[i].numpy() > 0.5, ref.expanded), i
        if ref.found:
            on = np.zeros(grids[i].shape, bool)
            on[ref.path[:, 0], ref.path[:, 1]] = True
            assert np.array_equal(out.paths[i].numpy() > 0.5, on), i
            # the reported cost is the path's on the grid; the search's g sums the map
            assert ref.cost == pytest.approx(path_cost(grids[i], ref.path, cc), abs=1e-9)
            assert float(out.costs[i]) == pytest.approx(
                phi[i][ref.path[1:, 0], ref.path[1:, 1]].sum(), abs=1e-9)


def test_costmap_astar_trades_expansions_for_cost_and_refuses_negative_costs() -> None:
    """Small costs make Neural A*'s search greedy (fewer expansions than A*, paths never
    shorter than A*'s); a cost map far above the octile scale makes it careful."""
    from transpath.search import astar_costmap

    rng = np.random.default_rng(8)
    grids, starts, goals = _tasks(rng, 12, 24, 24, 0.25)
    fewer = 0
    for g, s, t in zip(grids, starts, goals, strict=True):
        a = astar(g, tuple(s), tuple(t))
        greedy = astar_costmap(g, tuple(s), tuple(t), np.full(g.shape, 0.01))
        assert greedy.found == a.found
        if a.found:
            assert greedy.cost >= a.cost - 1e-9 and greedy.expansions <= a.expansions
            fewer += greedy.expansions < a.expansions
    assert fewer >= 6
    with pytest.raises(ValueError, match="cost: contains values below 0"):
        astar_costmap(grids[0], tuple(starts[0]), tuple(goals[0]), -np.ones(grids[0].shape))


def test_exact_selection_with_a_heuristic_map_equals_the_compiled_wastar_cf() -> None:
    """``--objective diff-astar`` for cf searches with f = g + octile / cf: WA*+CF. Its
    heuristic is inconsistent; the differentiable search never re-opens a closed cell (as
    Neural A*), which is the compiled search with ``reopen=False``."""
    from transpath.nn.neural_astar import octile_maps
    from transpath.search import wastar_cf

    rng = np.random.default_rng(21)
    grids, starts, goals = _tasks(rng, 12, 16, 16, 0.25)
    cf = 0.2 + 0.8 * rng.random(grids.shape)
    hm = octile_maps(torch.from_numpy(goals), 16, 16, torch.float64, "cpu") / torch.from_numpy(cf)
    da = DifferentiableAstar(exact=True)
    out = da(torch.zeros(grids.shape, dtype=torch.float64), torch.from_numpy(grids),
             torch.from_numpy(starts), torch.from_numpy(goals), heuristic=hm)
    for i in range(len(grids)):
        ref = wastar_cf(grids[i], tuple(starts[i]), tuple(goals[i]), cf[i], return_expanded=True,
                        reopen=False)
        assert int(out.expansions[i]) == ref.expansions, i
        assert np.array_equal(out.histories[i].numpy() > 0.5, ref.expanded), i
        if ref.found:
            assert float(out.costs[i]) == pytest.approx(ref.cost, abs=1e-9)


def test_the_iteration_cap_truncates_the_search() -> None:
    grid = np.zeros((1, 20, 20), dtype=bool)
    da = DifferentiableAstar(max_iters=5, exact=True)
    out = da(torch.zeros(1, 20, 20, dtype=torch.float64), torch.from_numpy(grid),
             torch.tensor([[0, 0]]), torch.tensor([[19, 19]]))
    assert int(out.expansions[0]) == 5 and not bool(out.found[0])
    assert float(out.histories.sum()) == 5.0


def test_checkpointing_gives_the_same_search_and_gradients() -> None:
    rng = np.random.default_rng(4)
    grids, starts, goals = _tasks(rng, 5, 14, 14, 0.2)
    base = torch.from_numpy(rng.random(grids.shape))
    target = torch.from_numpy((rng.random(grids.shape) < 0.1).astype(np.float64))
    outs = []
    for every in (None, 7):
        phi = base.clone().requires_grad_(True)
        da = DifferentiableAstar(tau=2.0, checkpoint_every=every)
        out = da(phi, torch.from_numpy(grids), torch.from_numpy(starts), torch.from_numpy(goals))
        (out.histories - target).abs().mean().backward()
        outs.append((out, phi.grad))
    (a, ga), (b, gb) = outs
    assert torch.equal(a.histories, b.histories) and torch.equal(a.expansions, b.expansions)
    assert torch.equal(a.paths, b.paths) and int(a.expansions.max()) > 14
    assert ga.abs().sum() > 0 and torch.allclose(ga, gb, atol=1e-12)
    with pytest.raises(TranspathError, match="checkpoint_every"):
        DifferentiableAstar(checkpoint_every=0)
