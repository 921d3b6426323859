"""Tests for transpath.nn.official: exact port of the official TransPath weights."""

from __future__ import annotations

import functools
import http.server
import shutil
import threading
from pathlib import Path

import numpy as np
import pytest
import torch

from conftest import require_shared
from transpath.errors import TranspathError
from transpath.io.transpath_xml import read_transpath_xml
from transpath.nn.model import make_input
from transpath.nn.official import (
    OFFICIAL_FILES,
    _load_state_dict,
    convert_official_state_dict,
    fetch_official,
    load_official,
    official_weights_path,
)

torch.set_num_threads(1)

# Measured with the official code (prediction = (out + 1) / 2) on maps/heatmap_<i>_f.xml:
# task: (PPM mean over the map, cf mean over the map, cf at the start cell)
REFERENCE = {
    0: (0.019184, 0.606431, 0.783781),
    1: (0.016834, 0.682084, 0.761791),
    2: (0.020669, 0.642014, 0.945703),
    3: (0.035810, 0.539179, 0.713151),
    4: (0.017383, 0.649202, 0.881174),
    5: (0.032951, 0.561245, 0.944932),
    6: (0.033592, 0.755080, 0.979840),
    7: (0.019467, 0.747250, 0.812859),
    8: (0.028516, 0.769590, 0.916624),
}


@pytest.fixture(scope="module")
def official_dir() -> Path:
    return require_shared("transpath_weights")


@pytest.fixture(scope="module")
def ported(official_dir, tmp_path_factory) -> dict[str, Path]:
    return fetch_official(dest=tmp_path_factory.mktemp("port"), from_dir=official_dir,
                          progress=False)


@pytest.fixture(scope="module")
def tasks():
    folder = require_shared("transpath_examples")
    return {i: read_transpath_xml(folder / f"heatmap_{i}_f.xml") for i in REFERENCE}


def test_port_reproduces_official_predictions(ported, tasks):
    ppm, _ = load_official("ppm", ported["ppm"].parent)
    cf, _ = load_official("cf", ported["cf"].parent)
    grids = np.stack([tasks[i][0] for i in REFERENCE])
    starts = np.array([tasks[i][1] for i in REFERENCE])
    goals = np.array([tasks[i][2] for i in REFERENCE])
    with torch.no_grad():
        p = ppm(make_input(grids, starts, goals, "ppm"))[:, 0].numpy()
        c = cf(make_input(grids, None, goals, "cf"))[:, 0].numpy()
    for j, i in enumerate(REFERENCE):
        ppm_mean, cf_mean, cf_start = REFERENCE[i]
        assert abs(p[j].mean() - ppm_mean) < 1e-4, i
        assert abs(c[j].mean() - cf_mean) < 1e-4, i
        assert abs(c[j][starts[j][0], starts[j][1]] - cf_start) < 1e-4, i


def test_ported_file_metadata(ported):
    from transpath.nn.weights import read_metadata

    md = read_metadata(ported["ppm"])
    assert "AIRI-Institute/TransPath@7e471c8981ac96996eb5806083b9539477c631a0" in md["source"]
    assert md["source_sha256"] == OFFICIAL_FILES["focal.pth"][1]
    assert "MIT" in md["license"] and md["corner_cutting"] == "true"
    assert ported["ppm"].name == "official-ppm.safetensors"
    assert ported["cf"].name == "official-cf.safetensors"


def test_port_runs_on_larger_grids(ported, tasks):
    model, _ = load_official("cf", ported["cf"].parent)
    grid = np.tile(tasks[0][0], (2, 2))  # 128x128
    with torch.no_grad():
        y = model(make_input(grid, None, tasks[0][2], "cf"))
    assert y.shape == (1, 1, 128, 128)
    assert 0.0 <= float(y.min()) and float(y.max()) <= 1.0


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args: object) -> None:
        pass


@pytest.fixture()
def serve(tmp_path):
    """Serve a folder over HTTP on 127.0.0.1; yields a function folder -> base URL."""
    servers = []

    def start(folder: Path) -> str:
        handler = functools.partial(_QuietHandler, directory=str(folder))
        srv = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
        threading.Thread(target=srv.serve_forever, daemon=True).start()
        servers.append(srv)
        return f"http://127.0.0.1:{srv.server_address[1]}/"

    yield start
    for srv in servers:
        srv.shutdown()
        srv.server_close()


def _copy_official(official_dir: Path, folder: Path) -> Path:
    folder.mkdir()
    for name in OFFICIAL_FILES:
        shutil.copy(official_dir / name, folder / name)
    return folder


def test_fetch_over_http_into_cache(official_dir, ported, serve, tmp_path, monkeypatch):
    url = serve(_copy_official(official_dir, tmp_path / "www"))
    monkeypatch.setenv("TRANSPATH_CACHE", str(tmp_path / "cache"))
    paths = fetch_official(base_url=url, progress=False)
    assert paths["ppm"] == official_weights_path("ppm") == tmp_path / "cache" / "weights" / \
        "official-ppm.safetensors"
    assert sorted(p.name for p in (tmp_path / "cache" / "weights").iterdir()) == [
        "official-cf.safetensors", "official-ppm.safetensors"]
    a, _ = load_official("ppm")
    b, _ = load_official("ppm", ported["ppm"].parent)
    sa, sb = a.state_dict(), b.state_dict()
    assert all(torch.equal(sa[k], sb[k]) for k in sa)


def test_corrupted_download_is_refused(official_dir, serve, tmp_path, monkeypatch):
    www = _copy_official(official_dir, tmp_path / "www")
    data = bytearray((www / "cf.pth").read_bytes())
    data[len(data) // 2] ^= 0xFF
    (www / "cf.pth").write_bytes(bytes(data))
    monkeypatch.setenv("TRANSPATH_CACHE", str(tmp_path / "cache"))
    with pytest.raises(TranspathError, match="cf.pth: checksum mismatch"):
        fetch_official(base_url=serve(www), progress=False)
    with pytest.raises(TranspathError, match="cf.pth: checksum mismatch"):
        fetch_official(from_dir=www, progress=False)
    assert not (tmp_path / "cache").exists()  # nothing written, not even focal's port


def test_missing_download_and_missing_local_file(serve, tmp_path):
    (tmp_path / "empty").mkdir()
    with pytest.raises(TranspathError, match="HTTP 404"):
        fetch_official(dest=tmp_path / "out", base_url=serve(tmp_path / "empty"), progress=False)
    with pytest.raises(TranspathError, match="focal.pth: file not found"):
        fetch_official(dest=tmp_path / "out", from_dir=tmp_path / "empty", progress=False)
    assert not (tmp_path / "out").exists()


class _Foreign:
    """Not a tensor: a weights_only unpickler must refuse to build it."""


@pytest.fixture(scope="module")
def official_state(official_dir) -> dict[str, torch.Tensor]:
    return _load_state_dict(official_dir / "focal.pth", "focal.pth")


def test_wrong_keys_and_shapes_are_refused(official_state, tmp_path):
    renamed = dict(official_state)
    renamed["encoder.stem.weight"] = renamed.pop("encoder.layers.0.weight")
    torch.save(renamed, tmp_path / "renamed.pth")
    sd = _load_state_dict(tmp_path / "renamed.pth", "renamed.pth")
    with pytest.raises(TranspathError, match=r"renamed.pth: not the official .*encoder.layers.0"):
        convert_official_state_dict(sd, "ppm", "renamed.pth")

    reshaped = dict(official_state)
    reshaped["decoder.conv_out.weight"] = torch.zeros(2, 64, 3, 3)
    torch.save(reshaped, tmp_path / "reshaped.pth")
    sd = _load_state_dict(tmp_path / "reshaped.pth", "reshaped.pth")
    with pytest.raises(TranspathError, match=r"'decoder.conv_out.weight' has shape \(2, 64, 3, 3\)"):
        convert_official_state_dict(sd, "ppm", "reshaped.pth")

    regrid = dict(official_state)
    regrid["pos.grid"] = torch.zeros(1, 8, 8, 4)
    with pytest.raises(TranspathError, match="not the fixed coordinate grid"):
        convert_official_state_dict(regrid, "ppm")


def test_foreign_pickles_are_refused(tmp_path):
    torch.save({"model": _Foreign()}, tmp_path / "foreign.pth")
    with pytest.raises(TranspathError, match="foreign.pth: refused to load"):
        _load_state_dict(tmp_path / "foreign.pth", "foreign.pth")
    torch.save({"epoch": 3}, tmp_path / "notensors.pth")
    with pytest.raises(TranspathError, match="not a state_dict"):
        _load_state_dict(tmp_path / "notensors.pth", "notensors.pth")
    (tmp_path / "junk.pth").write_bytes(b"not a pickle at all")
    with pytest.raises(TranspathError, match="junk.pth: refused to load"):
        _load_state_dict(tmp_path / "junk.pth", "junk.pth")


def test_load_official_absent_tells_how_to_fetch(tmp_path):
    with pytest.raises(TranspathError, match="transpath weights fetch-official"):
        load_official("cf", tmp_path)
    with pytest.raises(TranspathError, match="modes 'ppm' and 'cf'"):
        official_weights_path("h")


def _run_cli(monkeypatch, *args: str) -> int:
    import sys

    from transpath.cli import main

    monkeypatch.setattr(sys, "argv", ["transpath", *args])
    try:
        main()
    except SystemExit as e:
        return int(e.code or 0)
    return 0


def test_cli_fetch_official(official_dir, tmp_path, monkeypatch, capsys):
    assert _run_cli(monkeypatch, "weights", "fetch-official", "--from", str(official_dir),
                    "--dest", str(tmp_path / "w"), "--quiet") == 0
    out = capsys.readouterr().out
    assert "official-ppm.safetensors" in out and "official-cf.safetensors" in out
    assert _run_cli(monkeypatch, "weights", "info", str(tmp_path / "w" / "official-cf.safetensors")) == 0
    assert "weights/cf.pth" in capsys.readouterr().out
    assert _run_cli(monkeypatch, "weights", "fetch-official", "--from", str(tmp_path / "nowhere"),
                    "--dest", str(tmp_path / "w2")) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: --from") and "nowhere" in err and "Traceback" not in err
    assert not (tmp_path / "w2").exists()


def test_transpath_xml_reader(tasks, tmp_path):
    grid, start, goal, heatmap = tasks[0]
    assert grid.shape == heatmap.shape == (64, 64) and grid.dtype == np.bool_
    assert start == (55, 20) and goal == (33, 44)  # file: startx 20, starty 55, goalx 44, goaly 33
    assert not grid[start] and not grid[goal]
    assert heatmap[start] == 1.0 and heatmap[goal] == 1.0  # both lie on the path
    src = (require_shared("transpath_examples") / "heatmap_0_f.xml").read_text()
    bad = tmp_path / "bad.xml"
    bad.write_text(src.replace("<row>0 0 0 0 0", "<row>0 0 0 0", 1))
    with pytest.raises(TranspathError, match="bad.xml: <map> row 0 has 63 values"):
        read_transpath_xml(bad)
    bad.write_text(src[: len(src) // 2])
    with pytest.raises(TranspathError, match="bad.xml: not valid XML"):
        read_transpath_xml(bad)
    bad.write_text(src.replace("<goalx>44</goalx>", "<goalx>x</goalx>"))
    with pytest.raises(TranspathError, match="<goalx> is not an integer"):
        read_transpath_xml(bad)
