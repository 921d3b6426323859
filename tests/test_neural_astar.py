"""Differentiable A* (transpath.neural_astar): in the exact-selection limit it is the
compiled A*; the straight-through selection passes gradients to the cost map."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from transpath.errors import TranspathError
from transpath.neural_astar import DifferentiableAstar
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
