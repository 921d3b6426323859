"""Tests for transpath.nn.model: presets, shapes, output range, errors, inputs."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch

from transpath.errors import TranspathError
from transpath.nn.model import (
    MODES,
    PRESETS,
    ModelConfig,
    TransPathNet,
    build_model,
    coordinate_grid,
    h_scale,
    make_input,
    out_channels,
)

torch.set_num_threads(1)


@pytest.fixture(scope="module")
def models() -> dict[tuple[str, str], TransPathNet]:
    torch.manual_seed(0)
    return {(p, m): build_model(p, m).eval() for p in PRESETS for m in MODES}


def _random_input(b: int, h: int, w: int, mode: str, seed: int = 0) -> torch.Tensor:
    rng = np.random.default_rng(seed)
    grids = rng.random((b, h, w)) < 0.3
    starts = np.array([[0, 0]] * b)
    goals = np.array([[h - 1, w - 1]] * b)
    grids[:, 0, 0] = False
    grids[:, h - 1, w - 1] = False
    return make_input(grids, starts, goals, mode)


@pytest.mark.parametrize("preset", PRESETS)
@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("size", [(64, 64), (128, 128), (32, 32), (32, 64)])
def test_forward_shapes_and_range(models, preset, mode, size):
    model = models[(preset, mode)]
    x = _random_input(2, *size, mode)
    with torch.no_grad():
        y = model(x)
    assert y.shape == (2, out_channels(mode), *size)
    assert y.dtype == torch.float32
    assert torch.isfinite(y).all()
    assert float(y.min()) >= 0.0 and float(y.max()) <= 1.0


@pytest.mark.parametrize("preset", PRESETS)
def test_non_divisible_size_raises(models, preset):
    x = torch.zeros(1, 2, 60, 64)
    with pytest.raises(TranspathError, match="60x64 is not divisible by 8"):
        models[(preset, "ppm")](x)


def test_wrong_channel_count_raises(models):
    with pytest.raises(TranspathError, match="expected shape"):
        models[("paper", "cf")](torch.zeros(1, 3, 64, 64))


def test_paper_parameter_count():
    model = build_model("paper", "ppm")
    # The official files hold 945,281 values: these learnable parameters plus the
    # two fixed 8x8x4 coordinate grids, which transpath recomputes instead of storing.
    assert model.num_parameters() + 2 * 8 * 8 * 4 == 945_281
    assert len(model.state_dict()) == 158 - 2


def test_cnn_preset_is_paper_without_transformer():
    paper = build_model("paper", "cf").state_dict()
    cnn = build_model("cnn", "cf").state_dict()
    assert set(cnn) == {k for k in paper if not k.startswith("transformer.")}
    assert all(cnn[k].shape == paper[k].shape for k in cnn)


def test_compact_is_narrow_at_full_resolution_and_has_skips():
    cfg = ModelConfig.preset("compact", "ppm")
    assert cfg.widths[0] < cfg.widths[-1] and cfg.skip_connections
    sd = build_model("compact", "ppm").state_dict()
    assert sd["encoder.layers.0.weight"].shape[0] == cfg.widths[0]
    assert any(k.startswith("decoder.fuse.") for k in sd)
    assert any(k.startswith("transformer.transformer_blocks.3.") for k in sd)


def test_bf16_autocast_and_channels_last(models):
    model = models[("compact", "ppm")]
    x = _random_input(2, 64, 64, "ppm").to(memory_format=torch.channels_last)
    with torch.no_grad():
        ref = model(x.contiguous())
        with torch.autocast("cpu", dtype=torch.bfloat16):
            y = model(x)
    assert y.shape == (2, 1, 64, 64)
    assert float(y.min()) >= 0.0 and float(y.max()) <= 1.0
    assert float((y.float() - ref).abs().max()) < 0.05


def test_backward_reaches_every_parameter():
    model = build_model("compact", "cf").train()
    x = _random_input(2, 32, 32, "cf")
    model(x).square().mean().backward()
    missing = [n for n, p in model.named_parameters() if p.grad is None]
    assert not missing


def test_output_depends_on_goal_channel(models):
    model = models[("paper", "cf")]
    g = np.zeros((1, 64, 64), dtype=bool)
    a = make_input(g, None, np.array([[5, 5]]), "cf")
    b = make_input(g, None, np.array([[50, 40]]), "cf")
    with torch.no_grad():
        assert float((model(a) - model(b)).abs().max()) > 1e-4


def test_config_round_trip_and_errors():
    for p in PRESETS:
        cfg = ModelConfig.preset(p, "h")
        d = json.loads(json.dumps(cfg.to_dict()))
        assert ModelConfig.from_dict(d) == cfg
    with pytest.raises(TranspathError, match="unknown model preset"):
        ModelConfig.preset("huge", "ppm")
    with pytest.raises(TranspathError, match="mode must be one of"):
        ModelConfig.preset("paper", "focal")
    with pytest.raises(TranspathError, match="widths needs"):
        ModelConfig(widths=(64, 64), n_downsample=3)
    with pytest.raises(TranspathError, match="unknown keys"):
        ModelConfig.from_dict({"name": "paper", "colour": 3})
    assert ModelConfig.preset("compact", "cf", cnn_dropout=0.1).cnn_dropout == 0.1


def test_coordinate_grid_matches_official_build_grid():
    # official: np.linspace(0, 1, n) per axis, 'ij' meshgrid, float32, then 1 - v
    for h, w in [(8, 8), (16, 8), (1, 3)]:
        ys, xs = np.meshgrid(np.linspace(0, 1, h), np.linspace(0, 1, w), indexing="ij")
        g = np.stack([ys, xs], -1).astype(np.float32)[None]
        ref = np.concatenate([g, 1.0 - g], axis=-1)
        assert np.array_equal(coordinate_grid(h, w).numpy(), ref)


def test_make_input_channels():
    grids = np.zeros((2, 8, 8), dtype=bool)
    grids[:, 3, :] = True
    starts = np.array([[0, 1], [7, 7]])
    goals = np.array([[6, 2], [0, 0]])
    x = make_input(grids, starts, goals, "ppm")
    assert x.shape == (2, 2, 8, 8) and x.dtype == torch.float32
    assert torch.equal(x[:, 0], torch.from_numpy(grids.astype(np.float32)))
    assert x[0, 1, 0, 1] == 1 and x[0, 1, 6, 2] == 1 and float(x[0, 1].sum()) == 2
    xc = make_input(grids, starts, goals, "cf")
    assert xc[0, 1, 6, 2] == 1 and float(xc[0, 1].sum()) == 1  # goal only
    single = make_input(grids[0], (0, 1), (6, 2), "ppm")
    assert torch.equal(single, x[:1])


def test_make_input_errors():
    g = np.zeros((1, 8, 8), dtype=bool)
    g[0, 4, 4] = True
    with pytest.raises(TranspathError, match="needs starts"):
        make_input(g, None, np.array([[0, 0]]), "ppm")
    with pytest.raises(TranspathError, match=r"goals\[0\] = \(4, 4\) is a blocked cell"):
        make_input(g, None, np.array([[4, 4]]), "cf")
    with pytest.raises(TranspathError, match="outside the 8x8 grid"):
        make_input(g, np.array([[0, 9]]), np.array([[0, 0]]), "ppm")
    with pytest.raises(TranspathError, match="shape"):
        make_input(g, None, np.array([[0, 0], [1, 1]]), "cf")
    with pytest.raises(TranspathError, match="mode must be"):
        make_input(g, None, np.array([[0, 0]]), "k")


def test_h_scale():
    assert h_scale(64, 64) == 256.0
    assert h_scale(64, 128) == h_scale(128, 32) == 512.0
