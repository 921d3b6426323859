"""The two-headed 'field' network (cf + residual h on the goal-only input), its targets,
loss and planners; the diverse map classes; training options (masked loss, hard-task
filter, extra data, clipping); the PPM normalisation fix."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from transpath.data import TorchTaskDataset, open_dataset
from transpath.data import groundtruth as G
from transpath.data.diverse import DIVERSE_CLASSES, generate_diverse, generate_diverse_split
from transpath.errors import TranspathError
from transpath.grid import octile_map
from transpath.nn.model import build_model, make_input, residual_scale
from transpath.planning.planners import Planner
from transpath.train import TrainConfig, TransPathModule, export_run, fit

TINY = dict(widths=[8, 8, 16, 16], n_heads=2, n_transformer_blocks=1)


@pytest.fixture(scope="module")
def diverse_data(tmp_path_factory: pytest.TempPathFactory):
    from transpath.data.build import BuildConfig, build_dataset

    out = tmp_path_factory.mktemp("data") / "diverse"
    build_dataset(out, BuildConfig(source="diverse", base_maps=10, tasks_per_map=2, seed=1),
                  progress=False)
    return out


def test_field_targets_match_the_single_mode_targets(tiny_data):
    field = TorchTaskDataset(tiny_data, "train", "field")
    single = {m: TorchTaskDataset(tiny_data, "train", m) for m in ("cf", "h")}
    tasks = open_dataset(tiny_data, "train")
    for i in (0, 5, 17):
        x, y = field.arrays(i)
        assert y.shape == (2, 64, 64) and x.shape == (2, 64, 64)
        xc, yc = single["cf"].arrays(i)
        np.testing.assert_array_equal(x, xc)  # the goal only, like cf
        np.testing.assert_array_equal(y[0], yc[0])
        t = tasks[i]
        free = np.isfinite(t.hstar)
        resid = (t.hstar - octile_map(t.grid.shape, t.goal)) / residual_scale(64, 64)
        np.testing.assert_allclose(y[1][free], np.clip(resid[free], 0, 1), atol=1e-6)
        assert (y[1] >= 0).all() and (y[1] <= 1).all()
        assert (y[1][t.grid] == 0).all()
        # the residual h head is not the single h head's target (h* / h_scale)
        assert not np.allclose(y[1][free], single["h"].arrays(i)[1][0][free])


def test_field_network_and_planners_use_the_right_head():
    torch.manual_seed(0)
    model = build_model("compact", "field", **TINY).eval()
    rng = np.random.default_rng(0)
    grid = rng.random((64, 64)) < 0.2
    grid[5, 5] = grid[50, 40] = False
    x = make_input(grid, (5, 5), (50, 40), "field")
    assert x[0, 1, 5, 5] == 0 and x[0, 1, 50, 40] == 1  # the goal only
    with torch.no_grad():
        out = model(x)
    assert out.shape == (1, 2, 64, 64)
    for k, head in enumerate(("cf", "h")):
        name = {"cf": "wastar-cf", "h": "astar-hl"}[head]
        p = Planner(name, model)
        pred = p.predict(grid[None], np.array([[5, 5]]), np.array([[50, 40]]))[0]
        expected = out[0, k].numpy()
        if head == "h":  # a residual over the octile distance, never below it
            expected = octile_map((64, 64), (50, 40)) + residual_scale(64, 64) * expected
            assert (pred >= octile_map((64, 64), (50, 40)) - 1e-4).all()
        np.testing.assert_allclose(pred, expected, rtol=1e-5, atol=1e-4)
        r = p.plan(grid, (5, 5), (50, 40))
        assert r.found
    with pytest.raises(TranspathError, match="needs a 'cf'"):
        Planner("wastar-cf", build_model("compact", "ppm", **TINY))
    with pytest.raises(TranspathError, match="mode"):
        build_model("compact", "multi", **TINY)  # measured, removed (docs/training.md)


def test_masked_field_loss_and_head_weights():
    cfg = TrainConfig(mode="field", mask_blocked=True, head_weights=(1.0, 2.0, 0.5))
    module = TransPathModule(cfg, model_config=cfg.model_config().__class__.preset(
        "compact", "field", **TINY))
    x = torch.zeros(2, 2, 8, 8)
    x[:, 0, :4] = 1.0  # top half blocked
    y = torch.rand(2, 2, 8, 8)
    pred = torch.rand(2, 2, 8, 8)
    free = x[:, 0:1] < 0.5
    sq = (pred - y).square()
    per = [(sq[:, k:k + 1][free]).mean() for k in range(2)]
    expected = 2.0 * per[0] + 0.5 * per[1]  # the cf and h weights; ppm's is unused
    assert torch.allclose(module.loss(pred, y, x), expected)
    # errors on blocked cells do not count
    pred2 = pred.clone()
    pred2[:, :, :4] += 0.3
    assert torch.allclose(module.loss(pred2, y, x), expected)
    with pytest.raises(TranspathError, match="head_weights"):
        TrainConfig(mode="field", head_weights=(0.0, 0.0, 0.0))
    with pytest.raises(TranspathError, match="grad_clip"):
        TrainConfig(grad_clip=0.0)


def test_field_fit_with_extra_data_hard_filter_and_export(tiny_data, diverse_data, tmp_path):
    torch.set_num_threads(1)
    cfg = TrainConfig(mode="field", preset="compact", epochs=1, samples_per_epoch=32,
                      batch_size=8, val_samples=16, model_overrides=TINY,
                      precision="32-true", threads=1, workers=0, progress=False,
                      mask_blocked=True, train_min_hardness=1.05, grad_clip=1.0,
                      extra_train_data=(str(diverse_data),))
    res = fit(cfg, tmp_path / "run", data_dir=tiny_data)
    assert res.global_step == 4
    assert {"val_cf_mse", "val_h_mse"} <= set(res.val_metrics)
    from transpath.train import TaskDataModule

    dm = TaskDataModule(cfg, tiny_data)
    n_hard = sum(int((np.asarray(open_dataset(d, "train").tasks["hardness"]) >= 1.05).sum())
                 for d in (tiny_data, diverse_data))
    assert dm.n_train == n_hard
    path = export_run(tmp_path / "run", tmp_path / "field.safetensors")
    p = Planner.from_pretrained("astar-hl", weights=path)
    assert p.model.config.mode == "field"
    t = open_dataset(tiny_data, "test")[0]
    assert p.plan(t.grid, t.start, t.goal).found


def test_diverse_classes_are_deterministic_and_plannable():
    maps = generate_diverse_split("train", 4, seed=2)
    assert tuple(maps) == DIVERSE_CLASSES
    for cls, arr in maps.items():
        assert arr.shape == (4, 32, 32) and arr.dtype == bool
        np.testing.assert_array_equal(arr, generate_diverse(cls, 4, 2, "train"))
        assert not np.array_equal(arr, generate_diverse(cls, 4, 2, "val"))
        density = arr.mean()
        assert 0.02 < density < 0.75, (cls, density)
    with pytest.raises(TranspathError, match="unknown map class"):
        generate_diverse("nope", 1)


def test_diverse_source_builds(diverse_data):
    ds = open_dataset(diverse_data, "train")
    assert ds.config["source"] == "diverse"
    assert len(ds) == 8 * 16 * 2
    assert np.isfinite(np.asarray(ds.tasks["optimal_cost"])).all()


@pytest.mark.parametrize("seed", range(3))
def test_ppm_never_marks_a_worse_route_as_path(seed):
    """Only the Theta* path and the cheapest routes through the distance fields get 1.

    Before the fix the ratio was normalised by the Theta* cost, which can exceed the
    cheapest c(s,n) + c(n,g); such off-path cells were clipped to 1.
    """
    rng = np.random.default_rng(seed)
    found = 0
    for _ in range(40):
        grid = rng.random((24, 24)) < 0.3
        free = np.argwhere(~grid)
        s, g = (tuple(int(v) for v in free[i]) for i in rng.choice(len(free), 2, replace=False))
        if not np.isfinite(G.hstar_map(grid, g)[s]):
            continue
        found += 1
        ppm = G.ppm_map(grid, s, g, threshold=0.0)
        assert (ppm <= 1.0).all()
        den = G.anyangle_distance(grid, s) + G.anyangle_distance(grid, g)
        best = den[np.isfinite(den)].min()
        ones = (ppm >= 1.0 - 1e-6) & ~G.theta_path_mask(grid, s, g)
        assert np.all(den[ones] <= best * (1 + 1e-9) + 1e-9)
    assert found > 10


def test_mode_tables_agree():
    from transpath.data.dataset import MODE_HEADS as DATA_HEADS
    from transpath.nn.model import MODE_HEADS

    assert DATA_HEADS == MODE_HEADS


def test_field_mode_goal_only_input_and_planners(tiny_data):
    field = TorchTaskDataset(tiny_data, "train", "field")
    x, y = field.arrays(3)
    assert y.shape == (2, 64, 64)
    t = open_dataset(tiny_data, "train")[3]
    assert x[1].sum() == 1 and x[1][t.goal] == 1  # the goal only
    torch.manual_seed(1)
    model = build_model("compact", "field", **TINY).eval()
    with torch.no_grad():
        out = model(torch.from_numpy(x)[None])
    assert out.shape == (1, 2, 64, 64)
    cf = Planner("wastar-cf", model).predict(t.grid[None], np.array([t.start]),
                                             np.array([t.goal]))[0]
    np.testing.assert_allclose(cf, out[0, 0].numpy(), rtol=1e-4, atol=1e-4)  # channels_last
    h = Planner("astar-hl", model).predict(t.grid[None], np.array([t.start]),
                                           np.array([t.goal]))[0]
    np.testing.assert_allclose(h, octile_map((64, 64), t.goal) + 32.0 * out[0, 1].numpy(),
                               rtol=2e-4, atol=1e-3)
    with pytest.raises(TranspathError, match="needs a 'ppm'"):
        Planner("gbfs-ppm", model)
    cfg = TrainConfig(mode="field", head_weights=(0.0, 1.0, 2.0))
    module = TransPathModule(cfg, model_config=cfg.model_config().__class__.preset(
        "compact", "field", **TINY))
    p, yy = torch.rand(2, 2, 8, 8), torch.rand(2, 2, 8, 8)
    expected = (p[:, 0] - yy[:, 0]).square().mean() + 2 * (p[:, 1] - yy[:, 1]).square().mean()
    assert torch.allclose(module.loss(p, yy), expected)


def test_lines_class_is_opt_in_and_its_solid_walls_stop_corner_cutting_moves(tmp_path):
    import json

    from transpath.data.build import BuildConfig, build_dataset
    from transpath.data.diverse import ALL_DIVERSE_CLASSES, OPT_IN_CLASSES, _segment
    from transpath.search import astar

    assert "lines" in ALL_DIVERSE_CLASSES and "lines" not in DIVERSE_CLASSES
    assert OPT_IN_CLASSES == ("lines",)
    a, b = generate_diverse("lines", 5, seed=4), generate_diverse("lines", 5, seed=4)
    assert np.array_equal(a, b) and a.any(axis=(1, 2)).all()
    # a solid diagonal wall across the map: no path from one side to the other, even with
    # corner cutting; a 1-cell chain (not solid) lets a diagonal move through
    for solid, passable in ((True, False), (False, True)):
        g = np.zeros((32, 32), bool)
        _segment(g, -1.0, -1.0, 33.0, 33.0, solid)
        r = astar(g, (0, 31), (31, 0), corner_cutting=True)
        assert r.found == passable
    out = tmp_path / "lines"
    build_dataset(out, BuildConfig(source="diverse", base_maps=3, tasks_per_map=1, seed=2,
                                   classes=("lines", "rooms")), progress=False)
    cfg = json.loads((out / "manifest.json").read_text())["config"]
    assert cfg["classes"] == ["lines", "rooms"]
    with pytest.raises(TranspathError, match="--classes"):
        BuildConfig(source="diverse", classes=("nope",)).validate()
    with pytest.raises(TranspathError, match="--classes"):
        BuildConfig(source="mp", classes=("lines",)).validate()


def test_default_diverse_manifest_has_no_classes_key(diverse_data):
    import json

    assert "classes" not in json.loads((diverse_data / "manifest.json").read_text())["config"]
