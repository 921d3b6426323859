"""Tests for transpath.nn.weights: safetensors round trip and clear errors."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch
from safetensors.torch import load_file, save_file

from transpath.errors import TranspathError
from transpath.nn.model import ModelConfig, TransPathNet, build_model, make_input
from transpath.nn.weights import load_weights, read_metadata, save_weights

torch.set_num_threads(1)


@pytest.fixture(scope="module")
def model() -> TransPathNet:
    torch.manual_seed(1)
    return build_model("compact", "cf").eval()


@pytest.fixture(scope="module")
def x() -> torch.Tensor:
    rng = np.random.default_rng(3)
    g = rng.random((2, 32, 32)) < 0.25
    g[:, 5, 7] = False
    return make_input(g, None, np.array([[5, 7], [5, 7]]), "cf")


@pytest.mark.parametrize("dtype,tol", [("fp32", 0.0), ("fp16", 5e-3)])
def test_round_trip(tmp_path, model, x, dtype, tol):
    path = tmp_path / "w.safetensors"
    save_weights(path, model, model.config, dtype=dtype,
                 extra_metadata={"corner_cutting": "true", "val_metrics": {"loss": 0.5}})
    loaded, md = load_weights(path)
    assert not loaded.training
    assert loaded.config == model.config
    assert md["dtype"] == dtype and md["corner_cutting"] == "true"
    assert json.loads(md["val_metrics"]) == {"loss": 0.5}
    assert all(p.dtype == torch.float32 for p in loaded.parameters())
    with torch.no_grad():
        diff = float((loaded(x) - model(x)).abs().max())
    assert diff <= tol
    if dtype == "fp16":
        assert diff > 0  # really stored at half precision
    assert list(tmp_path.iterdir()) == [path]  # no temporary file left behind


def test_channels_last_model_saves(tmp_path, x):
    m = build_model("cnn", "h").eval().to(memory_format=torch.channels_last)
    save_weights(tmp_path / "cl.safetensors", m)
    loaded, _ = load_weights(tmp_path / "cl.safetensors")
    ref = m.state_dict()
    assert all(torch.equal(v, ref[k]) for k, v in loaded.state_dict().items())
    with torch.no_grad():  # memory format only changes the conv algorithm
        assert torch.allclose(loaded(x), m(x), atol=1e-5)


def test_missing_file(tmp_path):
    with pytest.raises(TranspathError, match="nope.safetensors: weights file not found"):
        load_weights(tmp_path / "nope.safetensors")


def test_truncated_file(tmp_path, model):
    path = tmp_path / "w.safetensors"
    save_weights(path, model)
    data = path.read_bytes()
    for cut in (len(data) // 2, 20, 4):
        bad = tmp_path / f"cut{cut}.safetensors"
        bad.write_bytes(data[:cut])
        with pytest.raises(TranspathError, match=f"cut{cut}.safetensors: not a valid safetensors"):
            load_weights(bad)


def test_garbage_and_foreign_files(tmp_path):
    junk = tmp_path / "junk.safetensors"
    junk.write_bytes(b"\x00" * 100)
    with pytest.raises(TranspathError, match="junk.safetensors"):
        load_weights(junk)
    plain = tmp_path / "plain.safetensors"
    save_file({"a": torch.zeros(2)}, str(plain))
    with pytest.raises(TranspathError, match="not a transpath weights file"):
        load_weights(plain)


def _rewrite(src, dst, *, metadata=None, tensors=None):
    from safetensors import safe_open

    with safe_open(str(src), framework="pt") as f:
        md = dict(f.metadata())
    t = load_file(str(src))
    if tensors is not None:
        t = tensors(t)
    if metadata is not None:
        md = metadata(md)
    save_file(t, str(dst), metadata=md)


def test_wrong_config(tmp_path, model):
    path = tmp_path / "w.safetensors"
    save_weights(path, model)
    # config of another preset: tensors no longer match
    other = tmp_path / "other.safetensors"
    _rewrite(path, other, metadata=lambda md: {
        **md, "config": ModelConfig.preset("paper", "cf").to_json()})
    with pytest.raises(TranspathError, match="other.safetensors: tensors do not match"):
        load_weights(other)
    # unparsable config
    broken = tmp_path / "broken.safetensors"
    _rewrite(path, broken, metadata=lambda md: {**md, "config": "{not json"})
    with pytest.raises(TranspathError, match="broken.safetensors: bad model config"):
        load_weights(broken)
    # invalid config value
    badmode = tmp_path / "badmode.safetensors"
    cfg = json.loads(read_metadata(path)["config"])
    cfg["mode"] = "focal"
    _rewrite(path, badmode, metadata=lambda md: {**md, "config": json.dumps(cfg)})
    with pytest.raises(TranspathError, match="badmode.safetensors: bad model config.*mode"):
        load_weights(badmode)
    # future format
    future = tmp_path / "future.safetensors"
    _rewrite(path, future, metadata=lambda md: {**md, "transpath_format": "99"})
    with pytest.raises(TranspathError, match="unsupported transpath_format"):
        load_weights(future)


def test_wrong_shape_and_extra_tensor(tmp_path, model):
    path = tmp_path / "w.safetensors"
    save_weights(path, model)
    shaped = tmp_path / "shape.safetensors"
    _rewrite(path, shaped, tensors=lambda t: {
        **t, "decoder.conv_out.bias": torch.zeros(2)})
    with pytest.raises(TranspathError, match=r"'decoder.conv_out.bias' has shape \(2,\)"):
        load_weights(shaped)
    extra = tmp_path / "extra.safetensors"
    _rewrite(path, extra, tensors=lambda t: {**t, "surprise": torch.zeros(1)})
    with pytest.raises(TranspathError, match=r"unexpected \['surprise'\]"):
        load_weights(extra)


def test_save_errors(tmp_path, model):
    with pytest.raises(TranspathError, match="dtype must be"):
        save_weights(tmp_path / "a.safetensors", model, dtype="int8")
    with pytest.raises(TranspathError, match="reserved"):
        save_weights(tmp_path / "a.safetensors", model, extra_metadata={"config": "x"})
    with pytest.raises(TranspathError, match="does not match"):
        save_weights(tmp_path / "a.safetensors", model, ModelConfig.preset("paper", "cf"))
    with pytest.raises(FileNotFoundError):
        save_weights(tmp_path / "no_dir" / "a.safetensors", model)
    assert list(tmp_path.iterdir()) == []
