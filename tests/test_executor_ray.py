"""Builds and evaluations on a Ray cluster (one local 2-CPU instance shared by the module):
the same bytes and numbers as the local runs, a worker killed mid-build, a killed driver.

Every Ray driver runs in a subprocess (the CLI, or a short script) that connects to the
module's instance by address, so this process never holds Ray's threads (later tests
fork worker pools). Skipped when Ray (the extra ``transpath[cluster]``) is not installed.
"""

from __future__ import annotations

import hashlib
import json
import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

pytest.importorskip("ray", reason="Ray not installed (pip install 'transpath[cluster]')")

import torch  # noqa: E402

torch.set_num_threads(1)
#: the tiny_data fixture's settings (tests/conftest.py): 4 chunks (2 train, 1 val, 1 test)
BUILD_ARGS = ["--source", "procedural", "--base-maps", "20", "--tasks-per-map", "2",
              "--seed", "3", "--no-progress"]
ENV = {**os.environ, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "NUMBA_NUM_THREADS": "1",
       "RAY_DISABLE_USAGE_STATS": "1"}
HEAD = textwrap.dedent("""
    import sys, ray
    ray.init(num_cpus=2, include_dashboard=False, logging_level="WARNING")
    print("ADDRESS", ray.get_runtime_context().gcs_address, flush=True)
    sys.stdin.read()  # until the test module closes our stdin
    ray.shutdown()
""")


@pytest.fixture(scope="module")
def ray_address():
    """A local Ray instance with 2 CPUs (in its own process group) for the module."""
    p = subprocess.Popen([sys.executable, "-c", HEAD], stdin=subprocess.PIPE,
                         stdout=subprocess.PIPE, text=True, env=ENV, start_new_session=True)
    try:
        line = p.stdout.readline()
        assert line.startswith("ADDRESS "), f"Ray did not start: {line!r}"
        yield line.split()[1]
    finally:
        p.stdin.close()
        try:
            p.wait(timeout=60)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait()


def _files(folder: Path) -> dict[str, str]:
    """sha256 of every file of a dataset folder, by relative path."""
    return {str(f.relative_to(folder)): hashlib.sha256(f.read_bytes()).hexdigest()
            for f in sorted(folder.rglob("*")) if f.is_file()}


def _run(args: list[str], timeout: float = 300) -> subprocess.CompletedProcess:
    p = subprocess.run([sys.executable, *args], env=ENV, capture_output=True, text=True,
                       timeout=timeout)
    assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-3000:]
    return p


def test_ray_build_same_bytes(ray_address, tiny_data, tmp_path):
    """``transpath data build --executor ray`` writes the local build's files."""
    out = tmp_path / "ray"
    p = _run(["-m", "transpath.cli", "data", "build", "--out", str(out), *BUILD_ARGS,
              "--executor", "ray", "--address", ray_address])
    assert "dataset ready" in p.stdout
    assert _files(out) == _files(tiny_data)


KILL_ONE_WORKER = textwrap.dedent("""
    import os, signal, sys
    from transpath.data.build import BuildConfig, build_dataset
    from transpath.executor import RayExecutor

    address, out, marker = sys.argv[1:4]

    def kill_first_attempt(job):  # pickled by value (defined in __main__)
        try:  # the first task to get here kills its own worker process, once
            fd = os.open(marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        except FileExistsError:
            from transpath.data.build import _chunk_job
            return _chunk_job(job)
        os.write(fd, str(os.getpid()).encode())
        os.close(fd)
        os.kill(os.getpid(), signal.SIGKILL)

    class KillOnce(RayExecutor):
        def map_unordered(self, fn, items):
            return super().map_unordered(kill_first_attempt, items)

    with KillOnce(address, max_retries=2) as ex:
        build_dataset(out, BuildConfig(source="procedural", base_maps=20, tasks_per_map=2,
                                       seed=3), progress=False, executor=ex, shared_out=True)
    print("BUILT BY", os.getpid())
""")


def test_ray_build_survives_a_killed_worker(ray_address, tiny_data, tmp_path):
    """A worker SIGKILLed mid-task: Ray retries the task, the build is whole and the same
    (workers write their chunks themselves here: --shared-out)."""
    script = tmp_path / "kill_worker.py"
    script.write_text(KILL_ONE_WORKER)
    marker = tmp_path / "killed"
    p = _run([str(script), ray_address, str(tmp_path / "ds"), str(marker)])
    driver = int(p.stdout.split("BUILT BY")[1].split()[0])
    assert int(marker.read_text()) not in (0, driver)  # a worker was killed, not the driver
    assert _files(tmp_path / "ds") == _files(tiny_data)


KILL_DRIVER = textwrap.dedent("""
    import os, signal, sys
    from transpath.data.build import BuildConfig, build_dataset
    from transpath.executor import RayExecutor

    address, out, kill_after = sys.argv[1], sys.argv[2], int(sys.argv[3])
    built = []

    def on_chunk(k):
        built.append(k)
        if k == kill_after:  # the driver dies: its Ray tasks are dropped with it
            os.kill(os.getpid(), signal.SIGKILL)

    with RayExecutor(address) as ex:
        build_dataset(out, BuildConfig(source="procedural", base_maps=20, tasks_per_map=2,
                                       seed=3), progress=False, executor=ex,
                      on_chunk=on_chunk)
    print("CHUNKS", len(built))
""")


def test_ray_build_resumes_after_a_killed_driver(ray_address, tiny_data, tmp_path):
    script = tmp_path / "kill_driver.py"
    script.write_text(KILL_DRIVER)
    out = tmp_path / "ds"
    p = subprocess.run([sys.executable, str(script), ray_address, str(out), "2"], env=ENV,
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == -signal.SIGKILL, p.stderr[-3000:]
    assert len(list((out / ".parts").glob("*.npz"))) == 2 and not (out / "manifest.json").exists()
    p = _run([str(script), ray_address, str(out), "0"])
    assert "CHUNKS 2" in p.stdout  # only the two missing chunks were built
    assert _files(out) == _files(tiny_data)


EVALUATE = textwrap.dedent("""
    import json, sys
    import torch
    torch.set_num_threads(1)
    from transpath.assets import example_map, example_scen
    from transpath.evaluate import run_evaluation
    from transpath.evaluate.movingai import run_evaluation_movingai
    from transpath.evaluate.ood import run_evaluation_ood
    from transpath.executor import RayExecutor

    address, data, out = sys.argv[1:4]
    settings = json.loads(sys.argv[4])
    with RayExecutor(address) as ex:
        run_evaluation(data, out + "/eval", executor=ex, chunk_tasks=16, **settings["eval"])
        run_evaluation_ood(out + "/ood", maps=[str(example_map())], executor=ex, chunk_tasks=8,
                           **settings["ood"])
        run_evaluation_movingai(out + "/movingai", [str(example_map())],
                                scens=[str(example_scen())], executor=ex, chunk_tasks=4,
                                **settings["movingai"])
""")
EVAL_SETTINGS = {
    "eval": dict(split="test", planners=["astar", "focal-ppm", "wastar-cf", "oracle-focal-ppm"],
                 min_hardness=1.0, limit=40, batch_size=8, progress=False),
    "ood": dict(sizes=[32, 48], n_tasks=10, planners=["astar", "gbfs-ppm"], min_hardness=1.0,
                batch_size=4, progress=False),
    "movingai": dict(buckets=0, per_bucket=None, min_hardness=1.0, planners=["astar", "focal-ppm"],
                     precision="fp32", batch_size=2, progress=False),
}


def test_ray_evaluations_same_numbers(ray_address, tiny_data, tmp_path):
    """evaluate, evaluate-ood (two groups) and evaluate-movingai on Ray in chunks of a few
    batches: summary.json and tasks.csv equal to the runs in this process."""
    from transpath.assets import example_map, example_scen
    from transpath.evaluate import run_evaluation
    from transpath.evaluate.movingai import run_evaluation_movingai
    from transpath.evaluate.ood import run_evaluation_ood

    script = tmp_path / "evaluate.py"
    script.write_text(EVALUATE)
    _run([str(script), ray_address, str(tiny_data), str(tmp_path / "ray"),
          json.dumps(EVAL_SETTINGS)])
    local = tmp_path / "local"
    run_evaluation(tiny_data, local / "eval", **EVAL_SETTINGS["eval"])
    run_evaluation_ood(local / "ood", maps=[str(example_map())], **EVAL_SETTINGS["ood"])
    run_evaluation_movingai(local / "movingai", [str(example_map())],
                            scens=[str(example_scen())], **EVAL_SETTINGS["movingai"])
    for name in ("eval", "ood", "movingai"):
        ray_dir, local_dir = tmp_path / "ray" / name, local / name
        assert json.loads((ray_dir / "summary.json").read_text()) == \
            json.loads((local_dir / "summary.json").read_text()), name
        assert (ray_dir / "tasks.csv").read_bytes() == (local_dir / "tasks.csv").read_bytes()
        assert json.loads((ray_dir / "meta.json").read_text())["executor"] == "ray"
