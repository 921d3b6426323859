"""The weights shipped inside the package load, match their names and run."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch

from transpath.planners import Planner, shipped_weights_path
from transpath.weights import load_weights

SHIPPED = ["ppm", "cf", "h"]  # the modes whose weights this release ships


@pytest.mark.parametrize("mode", ["ppm", "cf", "h"])
def test_shipped_weights_load_and_predict(mode):
    path = shipped_weights_path(mode)
    if mode not in SHIPPED and not path.exists():
        pytest.skip(f"no shipped weights for mode {mode!r} in this release")
    assert path.is_file(), f"shipped weights missing: {path}"
    assert path.stat().st_size < 10 * 2**20  # "a few MB"
    model, md = load_weights(path)
    assert json.loads(md["config"])["mode"] == mode
    assert md.get("corner_cutting") == "true"
    assert md.get("data_manifest_sha256")
    grid = np.zeros((64, 64), dtype=bool)
    grid[20:44, 31] = True
    x = torch.zeros(1, 2, 64, 64)
    x[0, 0] = torch.from_numpy(grid.astype(np.float32))
    x[0, 1, 32, 5] = x[0, 1, 32, 60] = 1.0
    with torch.no_grad():
        y = model(x)
    assert y.shape == (1, 1, 64, 64)
    assert torch.isfinite(y).all() and y.min() >= 0 and y.max() <= 1


@pytest.mark.parametrize("name", ["gbfs-ppm", "focal-ppm", "wastar-cf", "astar-hl"])
def test_shipped_planner_finds_valid_paths(name):
    grid = np.zeros((64, 64), dtype=bool)
    grid[10:54, 31] = True
    planner = Planner.from_pretrained(name, device="cpu")
    res = planner.plan(grid, (32, 5), (32, 60))
    assert res.found and np.isfinite(res.cost)
    from transpath.grid import path_cost

    assert abs(path_cost(grid, res.path, True) - res.cost) < 1e-9
    if name == "focal-ppm":
        from transpath.search import astar

        assert res.cost <= 2 * astar(grid, (32, 5), (32, 60)).cost + 1e-9
