"""The weights shipped inside the package load, match their names and run."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch

from transpath.nn.model import out_channels
from transpath.nn.weights import load_weights
from transpath.planning.network import serves_mode, shipped_weights_path
from transpath.planning.planners import Planner

SHIPPED = ["ppm", "cf", "h"]  # the modes whose weights this release ships (all of them)


@pytest.mark.parametrize("mode", SHIPPED)
def test_shipped_weights_load_and_predict(mode):
    path = shipped_weights_path(mode)
    assert path.is_file(), f"shipped weights missing: {path}"
    assert path.stat().st_size < 10 * 2**20  # "a few MB"
    model, md = load_weights(path)
    # cf and h are served by one goal-only network with both heads (mode "field")
    got = json.loads(md["config"])["mode"]
    assert serves_mode(got, mode), (got, mode)
    assert float(md["training_hours"]) > 0 and md.get("training_machine")
    assert md.get("corner_cutting") == "true"
    assert md.get("data_manifest_sha256")
    assert "official" not in md.get("init_weights", "")  # trained here, not from the official
    grid = np.zeros((64, 64), dtype=bool)
    grid[20:44, 31] = True
    x = torch.zeros(1, 2, 64, 64)
    x[0, 0] = torch.from_numpy(grid.astype(np.float32))
    x[0, 1, 32, 5] = x[0, 1, 32, 60] = 1.0
    with torch.no_grad():
        y = model(x)
    assert y.shape == (1, out_channels(got), 64, 64)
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


def _example_tasks():
    from transpath.assets import example_map, example_scen
    from transpath.io import read_map, read_scen

    grid = read_map(example_map())
    tasks = read_scen(example_scen())
    return grid, np.array([t.start for t in tasks]), np.array([t.goal for t in tasks])


def _fixed_procedural_tasks(n: int = 24):
    """A fixed small set of built-in tasks: procedural MP-like and diverse maps."""
    from transpath.data.diverse import generate_diverse
    from transpath.data.groundtruth import sample_tasks
    from transpath.data.procedural import generate_mp_like
    from transpath.data.tmp import tile

    rng = np.random.default_rng(7)
    grids, starts, goals = [], [], []
    quads = np.concatenate([generate_mp_like("bugtrap_forest", 4, 1),
                            generate_mp_like("gaps_and_forest", 4, 1),
                            generate_diverse("rooms", 4, 1), generate_diverse("caves", 4, 1)])
    while len(grids) < n:
        g = tile(quads[rng.choice(len(quads), 4, replace=False)])
        for s, t, _ in sample_tasks(g, 2, rng):
            grids.append(g)
            starts.append(s)
            goals.append(t)
    return grids[:n], np.array(starts[:n]), np.array(goals[:n])


@pytest.mark.parametrize("name", ["gbfs-ppm", "focal-ppm", "wastar-cf", "astar-hl"])
def test_shipped_planners_beat_astar_on_builtin_tasks(name):
    """A new user's first try: the example map's 12 tasks (corner cutting allowed, as the
    models were trained) and a fixed set of procedural tasks; in total the learned planner
    must expand fewer nodes than A*, at a cost within 10% of A*'s."""
    planner = Planner.from_pretrained(name, device="cpu")
    astar = Planner("astar")
    for grids, s, g in ((lambda t: ([t[0]] * len(t[1]), t[1], t[2]))(_example_tasks()),
                        _fixed_procedural_tasks()):
        ref = astar.plan_batch(grids, s, g)
        got = planner.plan_batch(grids, s, g)
        assert all(r.found for r in got)
        exp = sum(r.expansions for r in got)
        exp_a = sum(r.expansions for r in ref)
        cost = sum(r.cost for r in got)
        cost_a = sum(r.cost for r in ref)
        assert exp < exp_a, (name, exp, exp_a)
        assert cost <= 1.10 * cost_a, (name, cost / cost_a)


def test_shipped_no_corner_cutting_ppm():
    """ppm_nocc: the shipped ppm warm-restarted under the MovingAI rule (no corner cutting);
    planners without corner cutting load it."""
    path = shipped_weights_path("ppm", corner_cutting=False)
    assert path.name == "ppm_nocc.safetensors" and path.stat().st_size < 10 * 2**20
    model, md = load_weights(path)
    assert json.loads(md["config"])["mode"] == "ppm"
    assert md["corner_cutting"] == "false"
    assert md["init_weights"].endswith("ppm.safetensors")
    # the chain's hours include the ppm it started from, and its own
    assert float(md["training_hours"]) > float(md["init_training_hours"]) > 0
    grid = np.zeros((64, 64), dtype=bool)
    grid[10:54, 31] = True
    res = Planner.from_pretrained("gbfs-ppm", corner_cutting=False).plan(grid, (32, 5), (32, 60))
    assert res.found
