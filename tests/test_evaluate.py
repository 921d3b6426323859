"""Evaluation harness, out-of-distribution evaluation and the demo, on tiny inputs."""

from __future__ import annotations

import csv
import json
import math
import sys
from types import SimpleNamespace

import numpy as np
import pytest
import torch

from conftest import require_shared
from transpath.errors import TranspathError
from transpath.evaluate import (
    OFFICIAL_LABELS,
    SUMMARY_KEYS,
    Evaluation,
    evaluate_planners,
    parse_planner_label,
    run_evaluation,
    select_tasks,
)
from transpath.evaluate.ood import ood_tasks, run_evaluation_ood
from transpath.grid import blocked_fraction, rescale_grid
from transpath.nn.model import ModelConfig, TransPathNet
from transpath.nn.weights import save_weights
from transpath.planning.planners import PLANNER_NAMES, Planner, planner_spec

torch.set_num_threads(1)
PNG = b"\x89PNG\r\n\x1a\n"
REPORT_FILES = ("table.md", "summary.json", "tasks.csv", "boxplots.png", "examples.png",
                "meta.json")


@pytest.fixture(scope="session")
def tiny_data(tmp_path_factory):
    """A procedural dataset of 3 base maps, 2 tasks per map (32 test tasks)."""
    from transpath.data import BuildConfig, build_dataset

    d = tmp_path_factory.mktemp("data") / "tmp"
    build_dataset(d, BuildConfig(source="procedural", base_maps=3, tasks_per_map=2),
                  progress=False)
    return d


@pytest.fixture(scope="session")
def tiny_weights(tmp_path_factory):
    d = tmp_path_factory.mktemp("w")
    for i, mode in enumerate(("ppm", "cf", "h", "cost")):
        torch.manual_seed(i)
        cfg = ModelConfig.preset("compact", mode, widths=(8, 8, 16, 16), n_transformer_blocks=1)
        save_weights(d / f"{mode}.safetensors", TransPathNet(cfg))
    return d


def check_report(out, expected_keys):
    for name in REPORT_FILES:
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    for name in ("boxplots.png", "examples.png"):
        assert (out / name).read_bytes()[:8] == PNG
    summary = json.loads((out / "summary.json").read_text())
    assert list(summary) == list(expected_keys)
    for v in summary.values():
        assert tuple(v) == SUMMARY_KEYS
    assert not list(out.glob(".*.tmp*"))  # nothing half-written left behind
    return summary


# --------------------------------------------------------------------------- metrics


def test_summary_metrics_by_hand():
    specs = {k: planner_spec(k) for k in ("astar", "focal-ppm", "gbfs-ppm")}
    a_cost = np.array([10.0, 10.0, 20.0, 5.0])
    ev = Evaluation(
        labels=list(specs), specs=specs, hardness=np.array([1.1, 1.2, 1.6, 2.5]),
        astar_cost=a_cost, astar_expansions=np.array([100, 50, 200, 10]),
        found={k: np.ones(4, bool) for k in specs},
        cost={"astar": a_cost.copy(), "focal-ppm": np.array([10.0, 12.0, 20.0, 11.0]),
              "gbfs-ppm": np.array([10.0 + 1e-9, 11.0, 30.0, 5.0])},
        expansions={"astar": np.array([100, 50, 200, 10]),
                    "focal-ppm": np.array([50, 25, 20, 10]),
                    "gbfs-ppm": np.array([10, 5, 20, 1])},
        network_s={"astar": 0.0, "focal-ppm": 0.5, "gbfs-ppm": 0.5},
        search_s={"astar": 0.004, "focal-ppm": 0.002, "gbfs-ppm": 0.001},
        group=np.full(4, "", dtype=object))
    s = ev.summary()
    assert s["astar"]["optimal_found_pct"] == 100.0 and s["astar"]["bound_violations"] == 0
    f = s["focal-ppm"]
    ratios = np.array([100.0, 120.0, 100.0, 220.0])
    assert f["n"] == 4
    assert f["optimal_found_pct"] == 50.0
    assert f["cost_ratio_mean_pct"] == pytest.approx(ratios.mean())
    assert f["cost_ratio_std_pct"] == pytest.approx(ratios.std())
    assert f["expansions_ratio_mean_pct"] == pytest.approx(np.mean([50, 50, 10, 100]))
    assert f["bound_violations"] == 1  # 11 > 2 * 5
    g = s["gbfs-ppm"]
    assert g["optimal_found_pct"] == 50.0  # 1e-9 off is within the 1e-6 relative tolerance
    assert g["bound_violations"] is None
    rt = ev.runtime()
    assert rt["focal-ppm"]["network_ms_per_64"] == pytest.approx(500.0 / 4 * 64)
    assert rt["astar"]["search_cpu_ms_per_64"] == pytest.approx(4.0 / 4 * 64)
    sub = ev.subset(ev.hardness >= 1.5)
    assert sub.n == 2 and sub.summary()["focal-ppm"]["cost_ratio_mean_pct"] == pytest.approx(160)
    both = Evaluation.concat([sub, ev.subset(ev.hardness < 1.5)])
    assert both.n == 4
    assert both.summary()["focal-ppm"]["optimal_found_pct"] == 50.0


def test_select_tasks():
    h = np.array([1.0, 1.2, 1.04, 1.05, 3.0, 1.5, 1.01])
    np.testing.assert_array_equal(select_tasks(h), [1, 3, 4, 5])
    a = select_tasks(h, min_hardness=1.0, limit=3, seed=7)
    assert len(a) == 3 and np.all(np.diff(a) > 0)
    np.testing.assert_array_equal(a, select_tasks(h, min_hardness=1.0, limit=3, seed=7))
    np.testing.assert_array_equal(select_tasks(h, limit=10), [1, 3, 4, 5])
    with pytest.raises(TranspathError, match="--limit"):
        select_tasks(h, limit=0)


def test_parse_planner_labels():
    assert parse_planner_label("focal-ppm") == ("focal-ppm", "focal-ppm", None)
    assert parse_planner_label("focal-ppm@official") == ("official-focal-ppm", "focal-ppm",
                                                         "official")
    assert parse_planner_label("official-gbfs-ppm")[2] == "official"
    assert parse_planner_label("gbfs-ppm@runs/cnn.safetensors") == (
        "gbfs-ppm@cnn", "gbfs-ppm", "runs/cnn.safetensors")
    assert parse_planner_label("focal-ppm-w4")[0] == "focal-ppm-w4"
    for bad in ("astar@x.safetensors", "nope", "focal-ppm@"):
        with pytest.raises(TranspathError):
            parse_planner_label(bad)


def test_evaluate_planners_computes_missing_ground_truth():
    """Tasks without stored maps: oracle rows compute the ground truth themselves."""
    g = np.zeros((16, 16), bool)
    g[2:14, 8] = True
    tasks = [SimpleNamespace(grid=g, start=(8, 2), goal=(8, 14), hardness=1.3),
             SimpleNamespace(grid=g, start=(1, 1), goal=(14, 14), hardness=1.0)]
    planners = {k: Planner(k) for k in ("astar", "oracle-gbfs-ppm", "oracle-wastar-cf")}
    ev = evaluate_planners(tasks, planners, progress=False, n_examples=1)
    s = ev.summary()
    assert s["oracle-wastar-cf"]["optimal_found_pct"] == 100.0
    assert s["oracle-gbfs-ppm"]["expansions_ratio_mean_pct"] < 100.0
    assert len(ev.examples) == 1 and ev.examples[0].results["astar"].expanded is not None


# --------------------------------------------------------------------------- evaluate


def test_run_evaluation_writes_all_files(tiny_data, tiny_weights, tmp_path):
    out = tmp_path / "eval"
    ev, files = run_evaluation(tiny_data, out, weights_dir=tiny_weights, limit=10,
                               min_hardness=1.0, n_examples=2, progress=False)
    summary = check_report(out, PLANNER_NAMES)
    assert ev.n == 10
    a = summary["astar"]
    assert (a["n"], a["optimal_found_pct"], a["cost_ratio_mean_pct"],
            a["expansions_ratio_mean_pct"], a["bound_violations"]) == (10, 100.0, 100.0, 100.0, 0)
    for name in PLANNER_NAMES:
        s = summary[name]
        assert s["n"] == 10
        assert s["cost_ratio_mean_pct"] >= 100.0 - 1e-9
        bound = planner_spec(name).bound
        assert (s["bound_violations"] is None) == (bound is None)
        if bound is not None:
            assert s["bound_violations"] == 0
    # the dataset's stored optimal costs agree with our A*
    from transpath.data import open_dataset

    ds = open_dataset(tiny_data, "test")
    idx = select_tasks(ds.tasks["hardness"], min_hardness=1.0, limit=10)
    np.testing.assert_allclose(ev.astar_cost, ds.tasks["optimal_cost"][idx], rtol=1e-9)
    rows = list(csv.DictReader((out / "tasks.csv").open()))
    assert len(rows) == 10 * len(PLANNER_NAMES)
    assert {r["planner"] for r in rows} == set(PLANNER_NAMES)
    assert "Optimal Found Ratio (%)" in (out / "table.md").read_text()
    meta = json.loads((out / "meta.json").read_text())
    assert meta["tasks"] == 10 and set(meta["runtime"]) == set(PLANNER_NAMES)
    assert meta["corner_cutting"] is True


def test_run_evaluation_compare_official(tiny_data, tmp_path, monkeypatch):
    src = require_shared("transpath_weights")
    from transpath.nn.official import fetch_official

    monkeypatch.setenv("TRANSPATH_CACHE", str(tmp_path / "cache"))
    fetch_official(from_dir=src, progress=False)
    out = tmp_path / "eval"
    planners = ["astar", "wastar", "oracle-gbfs-ppm", "focal-ppm-w4@official"]
    run_evaluation(tiny_data, out, planners=planners, compare="official", limit=8,
                   min_hardness=1.0, n_examples=1, progress=False)
    keys = ["astar", "wastar", "oracle-gbfs-ppm", "official-focal-ppm-w4", *OFFICIAL_LABELS]
    summary = check_report(out, keys)
    assert summary["official-focal-ppm-w4"]["bound_violations"] == 0
    # the official PPM network beats A* on expansions (paper: ~25%)
    assert summary["official-gbfs-ppm"]["expansions_ratio_mean_pct"] < 80.0


def test_default_run_skips_missing_weights(tiny_data, tmp_path, monkeypatch):
    import transpath.planning.network as P

    monkeypatch.setattr(P, "shipped_weights_path", lambda mode, cc=True: tmp_path / f"{mode}.st")
    notes = []
    run_evaluation(tiny_data, tmp_path / "e", limit=4, min_hardness=1.0, n_examples=1,
                   progress=False, log=notes.append)
    summary = json.loads((tmp_path / "e" / "summary.json").read_text())
    assert list(summary) == [n for n in PLANNER_NAMES if not planner_spec(n).learned]
    n_learned = sum(planner_spec(n).learned for n in PLANNER_NAMES)
    assert len(notes) == n_learned == 6 and all("no shipped weights" in n for n in notes)
    with pytest.raises(TranspathError, match="no shipped weights"):  # asked for explicitly
        run_evaluation(tiny_data, tmp_path / "f", planners=["focal-ppm"], limit=4,
                       progress=False)


def run_cli(monkeypatch, capsys, *args):
    from transpath.cli import main

    monkeypatch.setattr(sys, "argv", ["transpath", *args])
    with pytest.raises(SystemExit) as e:
        main()
    return e.value.code, capsys.readouterr()


def test_cli_evaluate(tiny_data, tiny_weights, tmp_path, monkeypatch, capsys):
    from transpath.cli import main

    out = tmp_path / "cli"
    monkeypatch.setattr(sys, "argv", [
        "transpath", "evaluate", "--data", str(tiny_data), "--out", str(out), "--limit", "5",
        "--min-hardness", "1.0", "--planners", "astar,wastar", "oracle-focal-ppm",
        "--weights-dir", str(tiny_weights), "--ablation", "--no-progress", "--examples", "1"])
    try:
        main()
    except SystemExit as e:
        assert e.code in (0, None)
    text = capsys.readouterr().out
    assert "focal-ppm-w4" in text and "Expansions Ratio" in text
    summary = json.loads((out / "summary.json").read_text())
    assert list(summary) == ["astar", "wastar", "oracle-focal-ppm", "focal-ppm-w4",
                             "oracle-focal-ppm-w4"]
    assert summary["oracle-focal-ppm-w4"]["bound_violations"] == 0


@pytest.mark.parametrize("args, message", [
    (["--data", "/nonexistent/data"], "no such dataset folder"),
    (["--planners", "bogus"], "unknown name 'bogus'"),
    (["--split", "nope"], "split"),
])
def test_cli_evaluate_errors(tiny_data, tmp_path, monkeypatch, capsys, args, message):
    base = ["--data", str(tiny_data), "--out", str(tmp_path / "o"), "--no-progress"]
    code, cap = run_cli(monkeypatch, capsys, "evaluate", *base, *args)
    assert code == 2
    lines = cap.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and message in lines[0]
    assert "Traceback" not in cap.err
    assert not (tmp_path / "o" / "summary.json").exists()


# --------------------------------------------------------------------------- OOD


def test_rescale_grid():
    g = np.zeros((64, 64), bool)
    g[:, 31] = True  # a one-cell wall
    g[10:14, 40:44] = True  # a 4x4 block
    big = rescale_grid(g, 16, method="max")
    assert big.shape == (16, 16) and big[:, 7].all() and big[2:4, 10].all()
    frac = rescale_grid(g, 16, method="fraction")
    assert not frac[:, 7].any()  # a quarter-cell wall vanishes at threshold 0.5
    assert frac[3, 10] and frac[2, 10]  # the 4x4 block covers whole cells (rows 10-13)
    f = blocked_fraction(g, 16)
    np.testing.assert_allclose(f, g.reshape(16, 4, 16, 4).mean(axis=(1, 3)))
    # non-multiple sizes keep the blocked area
    h = np.random.default_rng(0).random((50, 70)) < 0.3
    fr = blocked_fraction(h, (16, 24))
    assert fr.shape == (16, 24)
    assert fr.mean() == pytest.approx(h.mean(), rel=1e-9)
    with pytest.raises(TranspathError, match="--resample"):
        rescale_grid(g, 16, method="nearest")


def test_ood_tasks_rule():
    g = np.zeros((32, 32), bool)
    g[4:28, 16] = True
    tasks = ood_tasks(g, 20, seed=3)
    assert len(tasks) == 20
    for t in tasks:
        assert t.hardness >= 1.05 and not g[t.start] and not g[t.goal]
        assert t.hstar[t.start] == pytest.approx(t.optimal_cost)
        assert t.ppm[t.start] == 1.0 and t.ppm[t.goal] == 1.0
    assert ood_tasks(np.zeros((16, 16), bool), 5, seed=0, max_draws=100) == []  # never hard


def test_run_evaluation_ood(tmp_path):
    from transpath.io import write_map

    g = np.zeros((48, 48), bool)
    g[6:42, 24] = True
    g[6, 10:25] = True
    g[41, 10:25] = True
    write_map(tmp_path / "trap.map", g)
    out = tmp_path / "ood"
    total, files = run_evaluation_ood(out, maps=[tmp_path / "trap.map"], sizes=[16, 24],
                                      n_tasks=6, planners=["astar", "wastar", "oracle-gbfs-ppm"],
                                      progress=False)
    for name in REPORT_FILES:
        assert files[name].is_file()
    summary = json.loads((out / "summary.json").read_text())
    assert list(summary) == ["overall", "trap@16", "trap@24"]
    assert list(summary["overall"]) == ["astar", "wastar", "oracle-gbfs-ppm"]
    assert summary["overall"]["astar"]["n"] == 12 == total.n
    assert summary["trap@16"]["wastar"]["bound_violations"] == 0
    text = (out / "table.md").read_text()
    assert "## Overall" in text and "## trap@24" in text
    with pytest.raises(TranspathError, match="no such map"):
        run_evaluation_ood(out, maps=["no_such_map_anywhere"], progress=False)


# --------------------------------------------------------------------------- demo


def test_demo_with_and_without_weights(tmp_path, tiny_weights, monkeypatch):
    import transpath.planning.network as P
    from transpath.evaluate.demo import run_demo

    monkeypatch.setattr(P, "shipped_weights_path", lambda mode, cc=True: tmp_path / f"{mode}.st")
    logs: list[str] = []
    run_demo(tmp_path / "d1", base_maps=3, limit=6, source="procedural", progress=False,
             log=logs.append, threads=1)
    summary = check_report(tmp_path / "d1", [n for n in PLANNER_NAMES
                                             if not planner_spec(n).learned])
    assert any("no trained weights" in s for s in logs)
    assert summary["oracle-gbfs-ppm"]["n"] >= 1
    logs.clear()
    # the dataset built above is reused
    run_demo(tmp_path / "d1", base_maps=3, limit=6, source="procedural", progress=False,
             log=logs.append, threads=1, weights_dir=tiny_weights, precision="fp32")
    check_report(tmp_path / "d1", PLANNER_NAMES)
    assert not any("no trained weights" in s for s in logs)
    assert any("Expansions Ratio" in s for s in logs)
    assert math.isfinite(json.loads((tmp_path / "d1" / "meta.json").read_text())["elapsed_s"])


def test_planners_share_a_network_pass_only_with_the_same_pyramid():
    """Two PPM planners on one model share predictions in an evaluation only when their
    pyramid settings and the largest side they guide whole agree (on a large grid those
    shape the map)."""
    from transpath.evaluate.core import _net_key
    from transpath.planning.planners import Planner
    from transpath.planning.pyramid import PyramidConfig

    a = Planner.from_pretrained("gbfs-ppm", device="cpu")
    md = a.weights_metadata
    b = Planner("gbfs-ppm", a.model, weights_metadata=md)
    c = Planner("gbfs-ppm", a.model, weights_metadata=md, pyramid=PyramidConfig(tube=0.0))
    d = Planner("focal-ppm-paper", a.model, weights_metadata=md)  # the pyramid above 64
    e = Planner("focal-ppm", a.model, weights_metadata=md)  # whole maps up to 128, as GBFS
    assert _net_key(a) == _net_key(b) == _net_key(e)
    assert _net_key(a) != _net_key(c)
    assert (a.native_side, d.native_side) == (128, 64) and _net_key(a) != _net_key(d)
