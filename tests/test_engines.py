"""ONNX export and the openvino / onnxruntime engines agree with the torch network."""

import subprocess
import sys

import numpy as np
import pytest
import torch

from transpath.errors import TranspathError
from transpath.grid import path_cost
from transpath.nn.model import make_input
from transpath.planning.network import load_planner_model
from transpath.planning.planners import Planner


def _inputs(b, h, w, seed=0):
    rng = np.random.default_rng(seed)
    g = rng.random((b, h, w)) < 0.3
    s = rng.integers(0, min(h, w), (b, 2))
    t = rng.integers(0, min(h, w), (b, 2))
    g[np.arange(b), s[:, 0], s[:, 1]] = False
    g[np.arange(b), t[:, 0], t[:, 1]] = False
    return g, s, t


@pytest.fixture(scope="module")
def ppm_model():
    return load_planner_model("ppm", None)[0].float().eval()


def test_onnx_export_matches_torch(tmp_path, ppm_model):
    onnx = pytest.importorskip("onnx")
    ort = pytest.importorskip("onnxruntime")
    from transpath.nn.onnx import export_onnx

    path = export_onnx(ppm_model, tmp_path / "ppm.onnx")
    meta = {p.key: p.value for p in onnx.load(str(path)).metadata_props}
    assert '"mode": "ppm"' in meta["transpath_config"]
    sess = ort.InferenceSession(str(path), providers=["CPUExecutionProvider"])
    for b, h, w in ((3, 64, 64), (1, 128, 96)):  # batch, height and width are dynamic
        x = make_input(*_inputs(b, h, w), "ppm")
        with torch.no_grad():
            ref = ppm_model(x).numpy()
        y = sess.run(None, {"x": x.numpy()})[0]
        assert y.shape == ref.shape
        assert np.abs(y - ref).max() < 2e-3


def test_export_cli(tmp_path):
    pytest.importorskip("onnx")
    out = tmp_path / "ppm.onnx"
    from transpath.planning.network import shipped_weights_path

    r = subprocess.run([sys.executable, "-m", "transpath.cli", "export",
                        str(shipped_weights_path("ppm")), "--format", "onnx", "--out", str(out)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert out.stat().st_size > 1_000_000
    r = subprocess.run([sys.executable, "-m", "transpath.cli", "export", str(tmp_path / "no"),
                        "--format", "onnx", "--out", str(tmp_path / "x.onnx")],
                       capture_output=True, text=True)
    assert r.returncode == 2 and r.stderr.startswith("error:") and "Traceback" not in r.stderr
    assert not (tmp_path / "x.onnx").exists()


@pytest.mark.parametrize("engine", ["openvino", "onnxruntime"])
def test_planner_engines_agree_with_torch(engine, ppm_model):
    pytest.importorskip("onnx")
    pytest.importorskip(engine)
    g, s, t = _inputs(5, 64, 64, seed=3)
    ref = Planner("gbfs-ppm", ppm_model, precision="fp32").predict(g, s, t)
    p = Planner("gbfs-ppm", ppm_model, precision="fp32", engine=engine)
    got = p.predict(g, s, t)
    assert got.shape == ref.shape and np.abs(got - ref).max() < 2e-3
    # on torch's maps the engine planner's searches are torch's, path for path; on its own
    # (within 2e-3) every path is valid and of the reported cost
    res_t = Planner("gbfs-ppm", ppm_model, precision="fp32").plan_batch(g, s, t)
    same = p.plan_batch(g, s, t, [r.predicted for r in res_t])
    for a, b in zip(res_t, same, strict=True):
        assert (a.found, a.cost, a.expansions) == (b.found, b.cost, b.expansions)
        np.testing.assert_array_equal(a.path, b.path)
    res_e = p.plan_batch(g, s, t)
    assert [r.found for r in res_t] == [r.found for r in res_e]
    for grid, r in zip(g, res_e, strict=True):
        if r.found:
            assert path_cost(grid, r.path, True) == pytest.approx(r.cost)
    if engine == "openvino":  # bf16 on OpenVINO, as the planners' bf16 on torch
        b = Planner("gbfs-ppm", ppm_model, precision="bf16", engine=engine).predict(g, s, t)
        assert np.abs(b - ref).max() < 0.1


def test_engine_errors():
    with pytest.raises(TranspathError, match="engine: expected one of"):
        Planner("astar", engine="tensorrt")


def test_auto_engine_picks_the_fastest_installed(monkeypatch, ppm_model):
    import importlib.util

    from transpath.nn import engines

    real = importlib.util.find_spec

    def only(*present):
        monkeypatch.setattr(importlib.util, "find_spec",
                            lambda name, *a: real(name, *a) if name in present else None)

    only("onnx", "onnxruntime", "openvino")
    assert engines.resolve_engine("auto") == "onnxruntime"
    assert engines.resolve_engine("auto", "cuda") == "torch"
    assert engines.resolve_engine("openvino") == "openvino"
    only("onnx", "openvino")
    assert engines.resolve_engine("auto") == "openvino"
    only("onnxruntime", "openvino")  # no onnx: nothing to export with
    assert engines.resolve_engine("auto") == "torch"
    only()
    assert engines.resolve_engine("auto") == "torch"
    assert Planner("gbfs-ppm", ppm_model, engine="auto").engine == "torch"
    assert Planner("astar", engine="auto").engine == "torch"
    monkeypatch.undo()
    if real("onnx") is not None and real("onnxruntime") is not None:
        p = Planner("gbfs-ppm", ppm_model, engine="auto", device="cpu")
        assert p.engine == "onnxruntime"
        g, s, t = _inputs(3, 64, 64, seed=5)
        ref = Planner("gbfs-ppm", ppm_model).predict(g, s, t)
        assert np.abs(p.predict(g, s, t) - ref).max() < 2e-3
