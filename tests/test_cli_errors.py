"""Usage errors, exit statuses and hostile input through the real entry point.

Each case runs ``python -m transpath.cli`` in a subprocess (what a user's shell runs): a
usage error must give click's usage line and exit 2, never a traceback; the statuses are
those of ``transpath.cli.EXIT_CODES`` (0, 1 unreachable, 2, 130, 141 closed pipe). Most
cases do not import torch or a kernel, so a subprocess costs a fraction of a second.
"""

from __future__ import annotations

import json
import os
import re
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from transpath.errors import TranspathError

ROOT = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "OMP_NUM_THREADS": "1", "NUMBA_NUM_THREADS": "1", "COLUMNS": "100"}
PROC = Path("/proc")  # a folder where nothing can be created, even by root


def _cli(*args: str, **kw) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "transpath.cli", *args], capture_output=True,
                          text=True, env=ENV, timeout=300, **kw)


def _no_traceback(r: subprocess.CompletedProcess) -> None:
    assert "Traceback" not in r.stderr and "Traceback" not in r.stdout, r.stderr[-3000:]


# --- usage errors ------------------------------------------------------------------------


@pytest.mark.parametrize("args, needle", [
    (["--bogus"], "No such option: --bogus"),
    (["nosuchcmd"], "No such command 'nosuchcmd'"),
    (["weights", "nosuch"], "No such command 'nosuch'"),
    (["solve", "example", "-a", "nope"], "Invalid value for '--algorithm'"),
    (["solve", "example", "--limit", "0"], "Invalid value for '--limit'"),
    (["solve", "example", "--limit", "abc"], "Invalid value for '--limit'"),
    (["solve"], "Missing argument 'MAP'"),
    (["data", "build"], "Missing option '--out'"),
    (["serve", "--port", "70000"], "Invalid value for '--port'"),
    (["serve", "--threads", "0"], "Invalid value for '--threads'"),
])
def test_usage_errors_print_the_usage_line_and_exit_2(args: list[str], needle: str) -> None:
    r = _cli(*args)
    _no_traceback(r)
    assert r.returncode == 2, r.stderr
    assert r.stderr.startswith("Usage: ") and "Try '" in r.stderr, r.stderr
    assert needle in r.stderr, r.stderr


@pytest.mark.parametrize("args", [[], ["--help"], ["data"], ["weights"]])
def test_a_group_without_a_command_prints_its_help_and_exits_0(args: list[str]) -> None:
    r = _cli(*args)
    _no_traceback(r)
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("Usage: ") and "Commands:" in r.stdout and r.stderr == ""


def test_version_is_the_package_version() -> None:
    import transpath

    r = _cli("--version")
    assert r.returncode == 0 and r.stderr == "", r.stderr
    project = re.search(r'^version = "([^"]+)"', (ROOT / "pyproject.toml").read_text(),
                        re.M).group(1)
    assert r.stdout == f"transpath {transpath.__version__}\n" and transpath.__version__ == project


def _click_modules() -> list[str]:
    out = []
    for name in ("typer._click.exceptions", "click.exceptions"):
        try:
            __import__(name)
            out.append(name)
        except ImportError:
            pass
    return out


@pytest.mark.parametrize("module", _click_modules())
def test_usage_errors_of_either_click_exit_2(module: str, monkeypatch, capsys) -> None:
    """typer >= 0.29 raises its vendored click's exceptions, older typers click's: the
    entry point must turn both into the usage message and exit 2 (the cause of issue 25)."""
    import importlib

    import transpath.cli as cli

    exc = importlib.import_module(module)

    def raise_usage(**kw):
        raise exc.UsageError("bad usage here")

    monkeypatch.setattr(cli, "app", raise_usage)
    with pytest.raises(SystemExit) as e:
        cli.main()
    assert e.value.code == 2
    assert "bad usage here" in capsys.readouterr().err


# --- output that cannot be written -------------------------------------------------------


def test_a_closed_pipe_exits_141_not_1() -> None:
    """`transpath solve ... | head -1`: the reader went away. Not 1 (goal unreachable)."""
    p = subprocess.Popen([sys.executable, "-m", "transpath.cli", "solve", "example", "--json"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV)
    p.stdout.close()  # before the child writes anything: its first write gets EPIPE
    _, err = p.communicate(timeout=300)
    assert p.returncode == 141, err[-3000:]
    assert "Traceback" not in err and "Exception ignored" not in err, err


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="no /dev/full")
def test_a_full_output_is_one_line_exit_2() -> None:
    with open("/dev/full", "w") as full:
        r = subprocess.run([sys.executable, "-m", "transpath.cli", "solve", "example", "--json"],
                           stdout=full, stderr=subprocess.PIPE, text=True, env=ENV, timeout=300)
    assert r.returncode == 2, r.stderr
    assert "Traceback" not in r.stderr and "Exception ignored" not in r.stderr, r.stderr
    assert r.stderr.strip().endswith(
        "error: cannot write to standard output: No space left on device"), r.stderr


# --- paths that name the wrong thing or come too late -------------------------------------


def test_a_folder_as_map_or_scen_names_the_argument(tmp_path: Path) -> None:
    d = tmp_path / "maps.map"
    d.mkdir()
    r = _cli("solve", str(d), "--start", "0,0", "--goal", "1,1")
    assert r.returncode == 2 and r.stderr == f"error: MAP {d}: is a folder, not a .map file\n"
    r = _cli("solve", "example", "--scen", str(d))
    assert r.returncode == 2 and r.stderr == f"error: --scen {d}: is a folder, not a .scen file\n"


@pytest.mark.skipif(not PROC.is_dir(), reason="needs /proc (a folder nobody can write in)")
@pytest.mark.parametrize("args, label", [
    (["solve", "example", "--plot", "/proc/x.png"], "--plot /proc/x.png"),
    (["data", "show", "no-data", "--out", "/proc/x.png"], "--out /proc/x.png"),
    (["data", "build", "--source", "procedural", "--base-maps", "3", "--out", "/proc/x",
      "--no-progress"], "--out /proc/x"),
    (["evaluate", "--data", "no-data", "--out", "/proc/x"], "--out /proc/x"),
    (["demo", "--out", "/proc/x/demo"], "--out /proc/x/demo"),
    (["export", "no-run", "--out", "/proc/x.safetensors"], "--out /proc/x.safetensors"),
    (["data", "fetch-mp", "--from-dir", ".", "--dest", "/proc/x"], "--dest /proc/x"),
    (["weights", "fetch-official", "--from", ".", "--dest", "/proc/x"], "--dest /proc/x"),
])
def test_an_unwritable_output_is_refused_before_the_work(args: list[str], label: str) -> None:
    r = _cli(*args)
    _no_traceback(r)
    assert r.returncode == 2, r.stderr
    assert r.stderr.startswith(f"error: {label}: cannot write in /proc"), r.stderr
    assert r.stdout == "", r.stdout  # nothing was solved, built or printed first


def test_train_out_a_file_is_one_line_exit_2(tmp_path: Path) -> None:
    f = tmp_path / "run"
    f.write_text("not a folder")
    for out in (f, f / "sub"):
        r = _cli("train", "--data", str(tmp_path / "no-data"), "--out", str(out))
        _no_traceback(r)
        assert r.returncode == 2, r.stderr
        assert r.stderr == f"error: --out {out}: {f} is a file, not a folder\n", r.stderr


def test_a_failed_fetch_leaves_no_empty_destination(tmp_path: Path) -> None:
    from transpath.data.movingai import fetch_movingai
    from transpath.data.mp import fetch_mp
    from transpath.nn.official import fetch_official

    empty = tmp_path / "empty"
    empty.mkdir()
    for fetch in (lambda d: fetch_mp(dest=d, from_dir=empty, progress=False),
                  lambda d: fetch_movingai(dest=d, from_dir=empty, progress=False),
                  lambda d: fetch_official(dest=d, from_dir=empty, progress=False)):
        with pytest.raises(TranspathError, match="not found"):
            fetch(tmp_path / "new" / "dest")
        assert not (tmp_path / "new").exists()
    # an existing destination (and what it holds) stays
    keep = tmp_path / "keep"
    keep.mkdir()
    (keep / "other.txt").write_text("x")
    with pytest.raises(TranspathError):
        fetch_mp(dest=keep, from_dir=empty, progress=False)
    assert (keep / "other.txt").is_file()


def test_made_folder_removes_only_the_folders_it_created(tmp_path: Path) -> None:
    from transpath.io.atomic import made_folder

    with pytest.raises(RuntimeError), made_folder(tmp_path / "a" / "b" / "c"):
        raise RuntimeError("transfer failed")
    assert list(tmp_path.iterdir()) == []
    with pytest.raises(RuntimeError), made_folder(tmp_path / "a" / "b") as d:
        (d / "partial").write_text("kept: not empty")
        raise RuntimeError("transfer failed")
    assert (tmp_path / "a" / "b" / "partial").is_file()
    with made_folder(tmp_path / "ok" / "d") as d:
        pass
    assert d.is_dir()


# --- oracle planners on an unreachable goal ------------------------------------------------


WALL = "type octile\nheight 8\nwidth 8\nmap\n" + "...@....\n" * 8


@pytest.mark.parametrize("name", ["oracle-wastar-cf", "oracle-focal-ppm", "oracle-gbfs-ppm",
                                  "oracle-astar-hl"])
def test_oracle_planners_report_an_unreachable_goal_as_not_found(name: str) -> None:
    from transpath.planning.planners import plan

    g = np.zeros((8, 8), dtype=bool)
    g[:, 3] = True
    r = plan(g, (0, 0), (0, 6), name)
    assert not r.found and r.expansions >= 24  # every cell left of the wall, at least once
    assert plan(g, (0, 0), (7, 1), name).found


def test_solve_with_an_oracle_on_an_unreachable_goal_exits_1(tmp_path: Path) -> None:
    m = tmp_path / "wall.map"
    m.write_text(WALL)
    r = _cli("solve", str(m), "--start", "0,0", "--goal", "0,6", "--planner", "oracle-gbfs-ppm",
             "--json")
    _no_traceback(r)
    assert r.returncode == 1, r.stderr
    assert json.loads(r.stdout)["found"] is False and "no path" in r.stderr


# --- help text ------------------------------------------------------------------------------


def test_help_lists_every_planner_and_points_the_right_way() -> None:
    from transpath.algorithms import PLANNER_NAMES, PLANNERS

    solve = _cli("solve", "--help").stdout
    planner_help = " ".join(solve.split("--planner NAME")[1].split("--weights")[0].split())
    for name in PLANNERS:
        assert name in planner_help, name
    assert "see below" not in solve and "described above" in solve
    flat = " ".join(_cli("evaluate", "--help").stdout.split()).replace("- ", "-")
    for name in PLANNER_NAMES:
        assert name in flat, name


# --- crafted weights files -----------------------------------------------------------------


def _crafted(path: Path, tensors: dict | None = None, **config: object) -> Path:
    import torch
    from safetensors.torch import save_file

    from transpath.nn.model import ModelConfig

    cfg = {**ModelConfig.preset("paper", "ppm").to_dict(), **config}
    save_file(tensors or {"x": torch.zeros(1)}, str(path),
              metadata={"transpath_format": "1", "config": json.dumps(cfg), "dtype": "fp32"})
    return path


@pytest.fixture
def no_real_network(monkeypatch):
    """Fail the test if a TransPathNet is built anywhere but on torch's meta device."""
    import torch

    import transpath.nn.weights as w

    real = w.TransPathNet

    def guarded(config):
        assert torch.get_default_device().type == "meta", "a network was built off meta"
        return real(config)

    monkeypatch.setattr(w, "TransPathNet", guarded)


@pytest.mark.parametrize("config, needle", [
    ({"n_transformer_blocks": 100000}, "n_transformer_blocks = 100000 is outside [0, 64]"),
    ({"widths": [100000] * 4}, "widths = 100000 is outside"),
    ({"n_heads": "4"}, "n_heads must be an integer"),
    ({"skip_connections": 1}, "skip_connections must be true or false"),
    ({"widths": 64}, "widths must be a list"),
    ({"widths": [1024] * 4, "n_transformer_blocks": 64}, "parameters (at most 100,000,000"),
    ({}, "tensors do not match"),
])
def test_a_crafted_weights_file_is_refused_before_any_network_is_built(
        tmp_path: Path, no_real_network, config: dict, needle: str) -> None:
    from transpath.nn.weights import check_weights, load_weights

    f = _crafted(tmp_path / "crafted.safetensors", **config)
    t0 = time.process_time()
    for fn in (check_weights, load_weights):
        with pytest.raises(TranspathError) as e:
            fn(f)
        assert str(e.value).startswith(f"{f}: ") and needle in str(e.value), str(e.value)
    assert time.process_time() - t0 < 30  # not a model build: a header read (generous bound)


def test_a_tensor_of_the_wrong_shape_is_refused_from_the_header(tmp_path: Path,
                                                                no_real_network) -> None:
    import torch

    from transpath.nn.model import ModelConfig
    from transpath.nn.weights import expected_tensors, load_weights

    shapes = expected_tensors(ModelConfig.preset("paper", "ppm"))
    tensors = {k: torch.zeros(s) for k, s in shapes.items()}
    tensors["decoder.conv_out.weight"] = torch.zeros(1, 64, 3, 5)
    f = _crafted(tmp_path / "shape.safetensors", tensors)
    with pytest.raises(TranspathError, match=r"'decoder.conv_out.weight' has shape \(1, 64, 3, 5\)"):
        load_weights(f)


@pytest.mark.parametrize("args", [
    ["weights", "info", "{f}"],
    ["solve", "example", "--planner", "gbfs-ppm", "--weights", "{f}"],
    ["serve", "--port", "0", "--weights", "ppm={f}"],
])
def test_a_crafted_weights_file_is_one_line_with_bounded_memory(tmp_path: Path,
                                                                args: list[str]) -> None:
    """The file that grew past 20 GB (n_transformer_blocks = 100000): now refused in one
    line, under a 4 GiB address-space limit (a regression fails fast instead of taking the
    machine), with a small peak RSS; serve refuses it before it listens."""
    f = _crafted(tmp_path / "huge.safetensors", n_transformer_blocks=100000)
    limit = 4 << 30
    with open(tmp_path / "out", "w+") as out, open(tmp_path / "err", "w+") as err:
        p = subprocess.Popen(
            [sys.executable, "-m", "transpath.cli", *(a.format(f=f) for a in args)],
            stdout=out, stderr=err, env=ENV,
            preexec_fn=lambda: resource.setrlimit(resource.RLIMIT_AS, (limit, limit)))
        deadline = time.monotonic() + 300
        pid = 0
        while pid == 0 and time.monotonic() < deadline:  # os.wait4: this child's own rusage
            pid, status, usage = os.wait4(p.pid, os.WNOHANG)
            time.sleep(0.05)
        if pid == 0:
            p.kill()
            p.wait()
            pytest.fail("still running after 300 s (serving?)")
        p.returncode = os.waitstatus_to_exitcode(status)
    out, err = (tmp_path / "out").read_text(), (tmp_path / "err").read_text()
    assert p.returncode == 2, err[-3000:]
    assert "Traceback" not in err and "n_transformer_blocks = 100000 is outside" in err, err
    assert str(f) in err and "playground on" not in out
    assert usage.ru_maxrss < 2 * 2**20  # KiB (Linux): its peak RSS stayed under 2 GiB


def test_model_config_limits_keep_the_presets() -> None:
    from transpath.nn.model import CONFIG_LIMITS, PRESETS, ModelConfig, TransPathNet

    for preset in PRESETS:
        TransPathNet(ModelConfig.preset(preset, "ppm"))
    assert set(CONFIG_LIMITS) <= {f for f in ModelConfig.__dataclass_fields__}
    with pytest.raises(TranspathError, match="n_downsample = 9 is outside"):
        ModelConfig(widths=(8,) * 10, n_downsample=9)
    assert ModelConfig(widths=(np.int64(64),) * 4).widths == (64, 64, 64, 64)
