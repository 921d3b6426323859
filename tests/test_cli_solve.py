"""`transpath solve`, the solve helpers and the plot module."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from conftest import require_shared
from transpath.assets import example_map, example_scen
from transpath.cli import app
from transpath.cli.solve import JSON_KEYS
from transpath.errors import TranspathError
from transpath.grid import path_cost
from transpath.io import read_map, read_scen, write_map, write_scen
from transpath.plot import plot_search, save_figure
from transpath.search import astar, dijkstra
from transpath.search import solve as solve_task

runner = CliRunner()


def _json_lines(output: str) -> list[dict]:
    return [json.loads(line) for line in output.splitlines() if line.startswith("{")]


def _run(*args: str):
    return runner.invoke(app, ["solve", *args])


@pytest.fixture()
def squeeze(tmp_path: Path) -> Path:
    """A 3x3 map where (0, 0) -> (1, 1) is a diagonal between two blocked cells."""
    g = np.array([[0, 1, 0], [1, 0, 1], [0, 1, 0]], dtype=bool)
    p = tmp_path / "squeeze.map"
    write_map(p, g)
    return p


def test_example_json_matches_scen() -> None:
    res = _run("example", "--json")
    assert res.exit_code == 0, res.output
    rows = _json_lines(res.stdout)
    entries = read_scen(example_scen())
    assert len(rows) == len(entries) == 12
    for row, e in zip(rows, entries, strict=True):
        assert tuple(row) == JSON_KEYS  # exactly these keys, in this order
        assert row["start"] == list(e.start) and row["goal"] == list(e.goal)
        assert row["found"] is True and row["path_len"] >= 2
        assert row["scen_optimal"] == pytest.approx(e.optimal_length)
        # default with a scen file is the MovingAI rule, so every task matches
        assert e.matches(row["cost"])


def test_example_table_summary_and_note() -> None:
    res = _run("example", "--limit", "3")
    assert res.exit_code == 0, res.output
    assert "matched 3 / 3" in res.stdout
    assert "corner cutting forbidden" in res.stdout


def test_start_goal_json_and_corner_cutting_default(squeeze: Path) -> None:
    res = _run(str(squeeze), "--start", "0,0", "--goal", "1,1", "--json")
    assert res.exit_code == 0, res.output
    (row,) = _json_lines(res.stdout)
    # without a scen file the library default (corner cutting allowed) applies
    assert row == {"start": [0, 0], "goal": [1, 1], "found": True, "cost": pytest.approx(2**0.5),
                   "expansions": row["expansions"], "path_len": 2, "scen_optimal": None,
                   "scanned": None}
    res = _run(str(squeeze), "--start", "0,0", "--goal", "1,1", "--json", "--no-corner-cutting")
    (row,) = _json_lines(res.stdout)
    assert row["found"] is False and row["cost"] is None and row["path_len"] == 0


def test_scen_default_forbids_corner_cutting(squeeze: Path, tmp_path: Path) -> None:
    from transpath.io import ScenEntry

    scen = tmp_path / "squeeze.map.scen"
    write_scen(scen, [ScenEntry(0, "squeeze.map", 3, 3, (0, 0), (1, 1), 2**0.5)])
    (row,) = _json_lines(_run(str(squeeze), "--scen", str(scen), "--json").stdout)
    assert row["found"] is False
    (row,) = _json_lines(_run(str(squeeze), "--scen", str(scen), "--json",
                              "--corner-cutting").stdout)
    assert row["found"] is True and row["cost"] == pytest.approx(2**0.5)


@pytest.mark.parametrize("algorithm", ["astar", "wastar", "focal", "gbfs", "dijkstra", "theta",
                                       "jps", "jps_plus"])
def test_algorithm_is_a_deprecated_alias_of_planner(algorithm: str) -> None:
    """``--algorithm X`` and ``--planner X`` print the same rows, those of
    :func:`transpath.search.solve`."""
    extra = ["--weight", "3"] if algorithm in ("wastar", "focal") else []
    a = _run("example", "--algorithm", algorithm, "--json", *extra)
    p = _run("example", "--planner", algorithm, "--json", *extra)
    assert a.exit_code == p.exit_code == 0, (a.output, p.output)
    assert a.stdout == p.stdout
    grid = read_map(example_map())
    for row, e in zip(_json_lines(p.stdout), read_scen(example_scen()), strict=True):
        r = solve_task(grid, e.start, e.goal, algorithm, corner_cutting=False,
                       weight=3.0 if extra else None)
        assert (row["cost"], row["expansions"], row["path_len"], row["scanned"]) == (
            r.cost, r.expansions, len(r.path), r.scanned)
    both = _run("example", "--algorithm", algorithm, "--planner", "astar")
    assert isinstance(both.exception, TranspathError) and "not both" in str(both.exception)


@pytest.mark.parametrize("algorithm", ["astar", "wastar", "focal", "gbfs", "dijkstra", "theta"])
def test_every_algorithm_on_example(algorithm: str) -> None:
    grid = read_map(example_map())
    e = read_scen(example_scen())[-1]  # the longest task, (0, 0) -> (63, 63)
    opt = astar(grid, e.start, e.goal, corner_cutting=False).cost
    r = solve_task(grid, e.start, e.goal, algorithm, corner_cutting=False, return_expanded=True)
    assert r.found and r.expansions > 0
    assert r.expanded is not None and r.expanded.shape == grid.shape
    if algorithm == "theta":
        assert r.cost <= opt + 1e-9  # any-angle is never longer than 8-connected
        return
    assert path_cost(grid, r.path, corner_cutting=False) == pytest.approx(r.cost)
    assert r.cost >= opt - 1e-9
    if algorithm in ("astar", "dijkstra"):
        assert r.cost == pytest.approx(opt)
    if algorithm in ("wastar", "focal"):
        assert r.cost <= 2.0 * opt + 1e-9


def test_dijkstra_counts_settled_cells() -> None:
    grid = read_map(example_map())
    r = solve_task(grid, (30, 30), (30, 60), "dijkstra")
    dist = dijkstra(grid, (30, 30))
    assert r.expansions == int(np.isfinite(dist).sum())
    assert r.cost == pytest.approx(dist[30, 60])
    assert tuple(r.path[0]) == (30, 30) and tuple(r.path[-1]) == (30, 60)


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["--start", "3;4", "--goal", "1,1"], "--start: expected R,C"),
        (["--start", "0,0", "--goal", "64,0"], "--goal (64, 0) is out of bounds"),
        (["--start", "3,3", "--goal", "1,1"], "--start (3, 3) is a blocked cell"),
        (["--start", "0,0"], "--start and --goal must be given together"),
        (["--weight", "3"], "--weight applies to wastar, wastar-cf, wastar-ppm, focal-ppm, focal-ppm-paper, astar-hl, focal"),
        (["-a", "wastar", "--weight", "0.5"], "must be a number >= 1"),
        (["--start", "0,0", "--goal", "1,1", "--limit", "2"], "--limit applies to --scen"),
        (["--plot", "out.xyz"], "unsupported image format"),
        (["--scen", "nope.scen"], "--scen: no such file"),
    ],
)
def test_bad_arguments(args: list[str], words: str) -> None:
    res = _run("example", *args)
    assert res.exit_code != 0
    assert isinstance(res.exception, TranspathError)
    assert words in str(res.exception)


def test_scen_for_another_map_size(tmp_path: Path) -> None:
    scen = tmp_path / "other.map.scen"
    scen.write_text("version 1\n0\texample.map\t65\t64\t0\t0\t1\t1\t1.41421\n")
    res = _run("example", "--scen", str(scen))
    assert isinstance(res.exception, TranspathError)
    assert "65 x 64" in str(res.exception) and "64 x 64" in str(res.exception)


def test_no_task_for_a_user_map(squeeze: Path) -> None:
    res = _run(str(squeeze))
    assert isinstance(res.exception, TranspathError) and "give a task" in str(res.exception)


def _cli() -> list[str]:
    exe = Path(sys.executable).with_name("transpath")
    return [str(exe)] if exe.exists() else [sys.executable, "-m", "transpath.cli"]


def test_subprocess_error_is_one_line_exit_2() -> None:
    proc = subprocess.run([*_cli(), "solve", "example", "--start", "0,0", "--goal", "99,0"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: --goal (99, 0) is out of bounds")


def test_plot_written(tmp_path: Path) -> None:
    out = tmp_path / "path.png"
    res = _run("example", "--start", "30,30", "--goal", "30,60", "--plot", str(out))
    assert res.exit_code == 0, res.output
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000
    assert [p.name for p in tmp_path.iterdir()] == ["path.png"]  # no temp file left


def test_plot_search_array_in_figure_out(tmp_path: Path) -> None:
    from matplotlib.figure import Figure

    grid = read_map(example_map())
    r = astar(grid, (30, 30), (30, 60), return_expanded=True)
    overlay = np.clip(1.0 - dijkstra(grid, (30, 60)) / 100.0, 0.0, 1.0)
    overlay[~np.isfinite(overlay)] = 0.0
    fig = plot_search(grid, r, overlay=overlay, title="t")
    assert isinstance(fig, Figure) and fig.axes[0].get_title() == "t"
    # the image: blocked cells dark, expanded free cells tinted, overlay blue-ish
    img = fig.axes[0].images[0].get_array()
    assert img.shape == (64, 64, 3)
    assert img[grid].max() < 0.3
    save_figure(fig, tmp_path / "f.svg")
    assert (tmp_path / "f.svg").read_text().lstrip().startswith("<?xml")
    with pytest.raises(ValueError, match="overlay"):
        plot_search(grid, r, overlay=np.full((3, 3), 0.5))
    # drawing on a given axes returns that axes' figure
    fig2 = Figure()
    ax = fig2.add_subplot()
    assert plot_search(grid, None, ax=ax, start=(0, 0), goal=(63, 63)) is fig2


def test_real_movingai_scen_all_matched() -> None:
    root = require_shared("movingai")
    for name, limit in (("Berlin_1_256", 20), ("brc202d", 10), ("AR0011SR", 10)):
        res = _run(str(root / "maps" / f"{name}.map"),
                   "--scen", str(root / "scen" / f"{name}.map.scen"),
                   "--no-corner-cutting", "--limit", str(limit), "--json")
        assert res.exit_code == 0, res.output
        rows = _json_lines(res.stdout)
        entries = read_scen(root / "scen" / f"{name}.map.scen")[:limit]
        assert len(rows) == limit
        assert all(row["found"] and e.matches(row["cost"])
                   for row, e in zip(rows, entries, strict=True)), name
        assert not any(math.isnan(row["cost"]) for row in rows)


def test_path_from_distances_follows_either_field_to_an_optimal_path():
    from transpath.data.groundtruth import hstar_map
    from transpath.grid import path_cost
    from transpath.search import astar, dijkstra, path_from_distances

    rng = np.random.default_rng(4)
    for cc in (True, False):
        for _ in range(20):
            g = rng.random((17, 23)) < 0.3
            free = np.argwhere(~g)
            s, t = (tuple(int(v) for v in free[k]) for k in rng.choice(len(free), 2, replace=False))
            ref = astar(g, s, t, corner_cutting=cc)
            fwd = path_from_distances(g, dijkstra(g, s, corner_cutting=cc), s, t, cc)
            back = path_from_distances(g, hstar_map(g, t, corner_cutting=cc), t, s, cc)[::-1]
            if not ref.found:
                assert len(fwd) == 0 and len(back) == 0
                continue
            for p in (fwd, back):
                assert tuple(p[0]) == s and tuple(p[-1]) == t
                assert path_cost(g, p, cc) == pytest.approx(ref.cost)
