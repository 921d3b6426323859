"""The executor seam (transpath.executor) without Ray: the local executor, the chunked
evaluation path against the one-process run, and the errors of the options.

The Ray executor itself is tested in tests/test_executor_ray.py.
"""

from __future__ import annotations

import json
import sys

import pytest
import torch

from transpath.errors import TranspathError
from transpath.evaluate import run_evaluation
from transpath.executor import LocalExecutor, RayExecutor, make_executor

torch.set_num_threads(1)

PLANNERS = ["astar", "wastar", "focal-ppm", "gbfs-ppm", "wastar-cf", "oracle-focal-ppm"]


def _square(x: int) -> int:
    return x * x


@pytest.mark.parametrize("workers", [1, 2])
def test_local_executor_maps_every_item(workers):
    with LocalExecutor(workers) as ex:
        got = sorted(ex.map_unordered(_square, range(7)))
    assert got == [x * x for x in range(7)]


def test_executor_arguments():
    with pytest.raises(TranspathError, match="--workers"):
        LocalExecutor(0)
    with pytest.raises(TranspathError, match="--executor: expected one of local, ray"):
        make_executor("spark")
    with pytest.raises(TranspathError, match="--address: only with --executor ray"):
        make_executor("local", address="127.0.0.1:6379")
    assert isinstance(make_executor("local", workers=3), LocalExecutor)


def test_ray_missing_is_one_line(monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray -> ImportError
    with pytest.raises(TranspathError, match=r"pip install 'transpath\[cluster\]'"):
        RayExecutor()


def test_chunked_evaluation_gives_the_same_numbers(tiny_data, tmp_path):
    """Chunks of whole batches evaluated apart (here in this process) and joined give the
    one-process run's per-task results; the Ray executor uses the same path."""
    common = dict(split="test", planners=PLANNERS, min_hardness=1.0, limit=40, batch_size=8,
                  progress=False)
    ev1, f1 = run_evaluation(tiny_data, tmp_path / "one", **common)
    ev2, f2 = run_evaluation(tiny_data, tmp_path / "chunks", **common,
                             executor=LocalExecutor(1), chunk_tasks=12)  # 16 = 2 batches
    assert ev1.n == ev2.n == 40
    assert json.loads(f1["summary.json"].read_text()) == json.loads(f2["summary.json"].read_text())
    assert f1["tasks.csv"].read_bytes() == f2["tasks.csv"].read_bytes()
    assert [e.index for e in ev1.examples] == [e.index for e in ev2.examples]
    assert json.loads(f2["meta.json"].read_text())["executor"] == "local"


def test_chunked_suite_gives_the_same_numbers(tmp_path):
    from transpath.evaluate.suite import run_evaluation_suite

    common = dict(families=["random", "maze"], movingai=[], sizes=[64], maps_per_family=1,
                  tasks_per_map=5, planners=["astar", "focal-ppm"], batch_size=2,
                  progress=False)
    _, f1 = run_evaluation_suite(tmp_path / "one", **common)
    _, f2 = run_evaluation_suite(tmp_path / "chunks", **common, executor=LocalExecutor(1),
                                 chunk_tasks=2)
    assert json.loads(f1["summary.json"].read_text()) == json.loads(f2["summary.json"].read_text())
    assert f1["tasks.csv"].read_bytes() == f2["tasks.csv"].read_bytes()


def test_prebuilt_planners_do_not_go_out(tiny_data, tmp_path):
    from transpath.planning.planners import Planner

    with pytest.raises(TranspathError, match="needs its planners by name"):
        run_evaluation(tiny_data, tmp_path / "x", prebuilt={"astar": Planner("astar")},
                       min_hardness=1.0, limit=4, progress=False, executor=LocalExecutor(1))


@pytest.mark.parametrize("args, message", [
    (["data", "build", "--out", "X", "--executor", "spark"], "--executor: expected one of"),
    (["data", "build", "--out", "X", "--shared-out"], "--shared-out: only with --executor ray"),
    (["data", "build", "--out", "X", "--address", "h:1"], "--address: only with --executor ray"),
    (["evaluate", "--data", "X", "--out", "Y", "--workers", "2"], "--workers: only with"),
    (["evaluate-ood", "--out", "Y", "--address", "h:1"], "--address: only with"),
])
def test_cli_executor_errors(args, message, tmp_path, monkeypatch, capsys):
    from transpath.cli import main

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "argv", ["transpath", *args])
    with pytest.raises(SystemExit) as e:
        main()
    err = capsys.readouterr().err
    assert e.value.code == 2 and message in err and "Traceback" not in err, err
    assert not (tmp_path / "X").exists()
