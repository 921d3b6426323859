"""What a new user hits: exit codes, one-line errors, nothing half-written, input checks."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from transpath.errors import TranspathError

ENV = {**os.environ, "OMP_NUM_THREADS": "1", "NUMBA_NUM_THREADS": "1"}


def _cli(*args: str, **kw) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "transpath.cli", *args], capture_output=True,
                          text=True, env=ENV, timeout=300, **kw)


def test_ctrl_c_exits_130_and_the_build_stays_resumable(tmp_path):
    out = tmp_path / "b"
    # start with Python's own SIGINT handler even when this test runs in the background
    p = subprocess.Popen([sys.executable, "-m", "transpath.cli", "data", "build", "--source",
                          "procedural", "--base-maps", "400", "--out", str(out),
                          "--no-progress"], env=ENV, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.time() + 120
    while time.time() < deadline and not list((out / ".parts").glob("*.npz")):
        time.sleep(0.2)
    assert list((out / ".parts").glob("*.npz")), "no chunk written in time"
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 130, err[-2000:]
    assert "Interrupted" in err and "Traceback" not in err
    assert not (out / "manifest.json").exists()


def test_memory_errors_are_one_line(monkeypatch, capsys):
    import transpath.cli as cli
    import transpath.data.build as build

    def boom(*a, **k):
        raise MemoryError("Unable to allocate 38.1 GiB for an array")

    monkeypatch.setattr(build, "build_dataset", boom)
    monkeypatch.setattr(sys, "argv", ["transpath", "data", "build", "--source", "procedural",
                                      "--out", "/tmp/never-written", "--no-progress"])
    with pytest.raises(SystemExit) as e:
        cli.main()
    assert e.value.code == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: out of memory") and "38.1 GiB" in err and "\n" not in err


def test_absurd_base_maps_one_line_and_nothing_written(tmp_path):
    for n in ("100000000", "999999999999999999999"):
        r = _cli("data", "build", "--source", "procedural", "--base-maps", n, "--out",
                 str(tmp_path / "x"), "--no-progress")
        assert r.returncode == 2 and r.stderr.startswith("error: --base-maps")
        assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1
        assert not (tmp_path / "x").exists()


def test_solve_unreachable_goal_exits_1(tmp_path):
    m = tmp_path / "wall.map"
    m.write_text("type octile\nheight 3\nwidth 5\nmap\n..@..\n..@..\n..@..\n")
    r = _cli("solve", str(m), "--start", "0,0", "--goal", "0,4")
    assert r.returncode == 1, r.stderr
    assert "no path" in (r.stdout + r.stderr)
    r = _cli("solve", str(m), "--start", "0,0", "--goal", "2,1")
    assert r.returncode == 0, r.stderr


def test_library_rejects_fractional_cells():
    from transpath.search import astar

    grid = np.zeros((8, 8), dtype=bool)
    with pytest.raises(ValueError, match="two integers"):
        astar(grid, (0.5, 0.0), (3, 3))
    with pytest.raises(ValueError, match="two integers"):
        astar(grid, (0, 0), (3, True))
    assert astar(grid, (0.0, 0.0), (np.int64(3), 3)).found  # integral values are fine


def test_non_ascii_map_cells_are_named(tmp_path):
    from transpath.io import read_map

    p = tmp_path / "u.map"
    p.write_bytes("type octile\nheight 2\nwidth 3\nmap\n...\n.\u00e9.\n".encode())
    with pytest.raises(TranspathError, match=r"u\.map:6: non-ASCII character 'é' \(U\+00E9\)"):
        read_map(p)
    p.write_bytes(b"type octile\nheight 2\nwidth 3\nmap\n...\n.\xff.\n")
    with pytest.raises(TranspathError, match=r":6: non-ASCII character byte 0xFF in column 2"):
        read_map(p)


def test_weights_and_data_paths_say_what_they_are(tmp_path):
    from transpath.data import open_dataset
    from transpath.nn.weights import read_metadata
    from transpath.planning.network import load_planner_model

    with pytest.raises(TranspathError, match="is a folder, not a weights file"):
        load_planner_model("ppm", tmp_path)
    with pytest.raises(TranspathError, match="is a folder"):
        read_metadata(tmp_path)
    f = tmp_path / "file.txt"
    f.write_text("x")
    with pytest.raises(TranspathError, match="is a file, not a dataset folder"):
        open_dataset(f, "test")
    import torch

    pth = tmp_path / "model.pth"
    torch.save({"w": torch.zeros(2)}, pth)
    with pytest.raises(TranspathError, match="looks like a PyTorch checkpoint"):
        read_metadata(pth)


def test_search_batch_weights_agree_with_the_planners():
    from transpath.search import search_batch

    rng = np.random.default_rng(1)
    grid = rng.random((32, 32)) < 0.25
    grid[0, 0] = grid[31, 31] = False
    g, s, t = grid[None], np.array([[0, 0]]), np.array([[31, 31]])
    w2 = search_batch("astar", g, s, t, weight=2.0)[0]
    assert search_batch("wastar", g, s, t)[0].expansions == w2.expansions  # default w = 2
    assert search_batch("astar", g, s, t)[0].cost <= w2.cost
    score = -np.ones((1, 32, 32))
    for name in ("gbfs", "cf", "hl", "theta"):
        with pytest.raises(TranspathError, match="takes no weight"):
            search_batch(name, g, s, t, score if name != "theta" else None, weight=2.0)


def test_evaluate_refuses_a_file_as_out_before_the_work(tmp_path, monkeypatch):
    from transpath import evaluate

    f = tmp_path / "report"
    f.write_text("x")
    called = []
    monkeypatch.setattr(evaluate, "evaluate_planners", lambda *a, **k: called.append(1))
    with pytest.raises(TranspathError, match="exists and is not a folder"):
        evaluate.run_evaluation(tmp_path / "no-data", f)
    assert not called


def test_evaluate_ood_skips_a_degenerate_map_up_front(tmp_path):
    from transpath.evaluate.ood import run_evaluation_ood

    good = tmp_path / "good.map"
    rng = np.random.default_rng(0)
    g = rng.random((32, 32)) < 0.2
    rows = ["".join("@" if v else "." for v in row) for row in g]
    good.write_text("type octile\nheight 32\nwidth 32\nmap\n" + "\n".join(rows) + "\n")
    bad = tmp_path / "bad.map"  # a checkerboard of walls: no two connected free cells at 16
    rows = ["".join("@" if (r + c) % 2 else "." for c in range(32)) for r in range(32)]
    bad.write_text("type octile\nheight 32\nwidth 32\nmap\n" + "\n".join(rows) + "\n")
    logs: list[str] = []
    ev, files = run_evaluation_ood(tmp_path / "out", maps=[str(bad), str(good)], sizes=[16],
                                   n_tasks=5, planners=["astar", "wastar"], progress=False,
                                   log=logs.append)
    assert any("bad@16" in m and "skipped" in m for m in logs), logs
    assert (files["table.md"]).is_file() and ev.n > 0
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(TranspathError, match="not a folder"):
        run_evaluation_ood(f, maps=[str(good)], sizes=[16], n_tasks=2, planners=["astar"],
                           progress=False)


def test_license_file_matches_the_declared_license():
    import tomllib

    root = Path(__file__).resolve().parents[1]
    declared = tomllib.loads((root / "pyproject.toml").read_text())["project"]["license"]
    assert (root / "LICENSE").read_text().startswith(f"{declared['text']} License")


def test_warmup_compiles_the_batch_kernels():
    from transpath.search import ALGORITHMS, search_batch, warmup
    from transpath.search import _kernels as K

    warmup()
    kernels = [*K._BATCHES.values(), K.theta_star_batch]
    before = [len(k.signatures) for k in kernels]
    grid = np.zeros((5, 6), bool)
    maps = np.ones((1, 5, 6))
    for name in ALGORITHMS:  # every batch kernel a search can call: none compiles again
        search_batch(name, grid[None], np.array([[0, 0]]), np.array([[4, 5]]), maps,
                     return_expanded=True)
    assert [len(k.signatures) for k in kernels] == before and all(before)


def test_help_is_readable_at_80_columns():
    cmds = [[], ["solve"], ["evaluate"], ["evaluate-ood"], ["demo"], ["train"], ["export"],
            ["data"], ["data", "build"], ["weights"]]
    env = {**ENV, "COLUMNS": "80", "TERM": "dumb"}
    for c in cmds:
        r = subprocess.run([sys.executable, "-m", "transpath.cli", *c, "--help"],
                           capture_output=True, text=True, env=env, timeout=120)
        assert r.returncode == 0, (c, r.stderr[-500:])
        assert "…" not in r.stdout, (c, [ln for ln in r.stdout.splitlines() if "…" in ln])
        assert max(len(ln) for ln in r.stdout.splitlines()) <= 80, c


def test_fetch_movingai_verifies_and_is_found_by_name(tmp_path, monkeypatch):
    from conftest import require_shared
    from transpath.data.movingai import MOVINGAI_FILES, fetch_movingai
    from transpath.evaluate.ood import resolve_map

    shared = require_shared("movingai")
    out = fetch_movingai(["Berlin_1_256", "maze512-32-0.map"], dest=tmp_path / "mai",
                         from_dir=shared)
    assert sorted(p.name for p in out.iterdir()) == [
        "Berlin_1_256.map", "Berlin_1_256.map.scen", "maze512-32-0.map",
        "maze512-32-0.map.scen"]
    monkeypatch.setenv("TRANSPATH_MOVINGAI_DIR", str(out))
    assert resolve_map("Berlin_1_256") == out / "Berlin_1_256.map"
    with pytest.raises(TranspathError, match="unknown MovingAI map"):
        fetch_movingai(["Nowhere"], dest=tmp_path / "x")
    # a wrong file is refused and nothing is left under the target name
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "arena.map").write_text("type octile\n")
    with pytest.raises(TranspathError, match="sha256"):
        fetch_movingai(["arena"], dest=tmp_path / "y", from_dir=bad)
    assert not (tmp_path / "y" / "arena.map").exists()
    assert len(MOVINGAI_FILES) == 15
    with pytest.raises(TranspathError, match="fetch-movingai Nowhere"):
        resolve_map("Nowhere")


def test_huge_map_for_the_network_is_refused_before_allocating(tmp_path):
    from transpath.nn.model import ModelConfig
    from transpath.planning.network import check_network_memory

    cfg = ModelConfig.preset("compact", "ppm")
    check_network_memory(cfg, 256, 256)  # 1,024 tokens: fine
    with pytest.raises(TranspathError, match=r"grid 2048x2048: .*attention over 65,536 cells"):
        check_network_memory(cfg, 2048, 2048)
    m = tmp_path / "big.map"
    m.write_text("type octile\nheight 2048\nwidth 2048\nmap\n" + ("." * 2048 + "\n") * 2048)
    # a network on the whole grid (cf, h, cost maps) is refused in one line ...
    r = _cli("solve", str(m), "--start", "0,0", "--goal", "2047,2047", "--planner", "wastar-cf")
    assert r.returncode == 2 and r.stderr.startswith("error: grid 2048x2048")
    assert "Traceback" not in r.stderr
    # ... while the PPM planners guide it through 64x64 tiles (transpath.planning.pyramid)
    r = _cli("solve", str(m), "--start", "0,0", "--goal", "2047,2047", "--planner", "gbfs-ppm")
    assert r.returncode == 0, r.stderr
    assert "2047,2047" in r.stdout and "yes" in r.stdout


def test_ctrl_c_inside_a_compiled_kernel_also_exits_130(monkeypatch, capsys):
    """A SIGINT landing inside numba code surfaces as a SystemError chained to it."""
    import transpath.cli as cli
    import transpath.data.build as build

    def interrupted_kernel(*a, **k):
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as e:
            raise SystemError("CPUDispatcher(<function theta_field>) returned a result "
                              "with an exception set") from e

    monkeypatch.setattr(build, "build_dataset", interrupted_kernel)
    monkeypatch.setattr(sys, "argv", ["transpath", "data", "build", "--source", "procedural",
                                      "--out", "/tmp/never-written-2", "--no-progress"])
    with pytest.raises(SystemExit) as e:
        cli.main()
    assert e.value.code == 130
    assert capsys.readouterr().err.strip() == "Interrupted."
