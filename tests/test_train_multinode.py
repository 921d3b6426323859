"""Training across machines through Lightning's own cluster environments, on this machine:
two "nodes" of one CPU process each (gloo), started by torchrun (TorchElasticEnvironment)
and by hand with SLURM's variables (SLURMEnvironment), as docs/at_scale.md runs them.

Both runs must see a world of 2 (4 optimiser steps: 2 epochs x 16 samples / (4 x 2)),
and the two launchers must give the same weights.
"""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys

import pytest
import torch

pytestmark = pytest.mark.slow

TRAIN = ["-m", "transpath.cli", "train", "--num-nodes", "2", "--devices", "1",
         "--accelerator", "cpu", "--preset", "compact", "--model-set", "widths=[8,8,16,16]",
         "--model-set", "n_heads=2", "--model-set", "n_transformer_blocks=1", "--epochs", "2",
         "--samples-per-epoch", "16", "--batch-size", "4", "--val-samples", "8",
         "--precision", "32-true", "--threads", "1", "--workers", "0", "--no-progress"]
#: launcher variables that must not leak in from the environment running the tests
LAUNCH_VARS = ("LOCAL_RANK", "RANK", "WORLD_SIZE", "NODE_RANK", "GROUP_RANK", "MASTER_ADDR",
               "MASTER_PORT", "TORCHELASTIC_RUN_ID")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _env(**extra: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items()
           if k not in LAUNCH_VARS and not k.startswith("SLURM_")}
    env.update(OMP_NUM_THREADS="1", MKL_NUM_THREADS="1", NUMBA_NUM_THREADS="1",
               PL_DISABLE_FORK="1", **extra)
    return env


def _torchrun(node: int, port: int, data, out) -> subprocess.Popen:
    """One node's ``torchrun --nnodes 2 --nproc-per-node 1`` agent."""
    return subprocess.Popen(
        [sys.executable, "-m", "torch.distributed.run", "--nnodes", "2", "--node-rank",
         str(node), "--nproc-per-node", "1", "--master-addr", "127.0.0.1", "--master-port",
         str(port), *TRAIN, "--data", str(data), "--out", str(out)],
        env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _srun_task(rank: int, port: int, data, out) -> subprocess.Popen:
    """What ``srun --nodes 2 --ntasks-per-node 1`` would start on node ``rank``."""
    slurm = dict(SLURM_NTASKS="2", SLURM_NTASKS_PER_NODE="1", SLURM_NNODES="2",
                 SLURM_PROCID=str(rank), SLURM_LOCALID="0", SLURM_NODEID=str(rank),
                 SLURM_JOB_NAME="transpath-test", SLURM_JOB_ID="4242",
                 SLURM_NODELIST="localhost", MASTER_ADDR="127.0.0.1", MASTER_PORT=str(port))
    return subprocess.Popen([sys.executable, *TRAIN, "--data", str(data), "--out", str(out)],
                            env=_env(**slurm), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)


def _finish(procs: list[subprocess.Popen]) -> list[tuple[str, str]]:
    outs = []
    for p in procs:
        try:
            out, err = p.communicate(timeout=400)
        except subprocess.TimeoutExpired:
            for q in procs:
                q.kill()
            raise
        assert p.returncode == 0, err[-3000:]
        outs.append((out, err))
    return outs


def test_two_nodes_torchrun_and_slurm(tiny_data, tmp_path):
    runs = {"torchrun": tmp_path / "torchrun", "slurm": tmp_path / "slurm"}
    p1, p2 = _free_port(), _free_port()
    procs = [_torchrun(0, p1, tiny_data, runs["torchrun"]),
             _torchrun(1, p1, tiny_data, runs["torchrun"]),
             _srun_task(0, p2, tiny_data, runs["slurm"]),
             _srun_task(1, p2, tiny_data, runs["slurm"])]
    outs = _finish(procs)
    for i, (out, err) in enumerate(outs):
        rank = i % 2
        assert f"GLOBAL_RANK: {rank}, MEMBER: {rank + 1}/2" in err, err[-2000:]
        res = json.loads(out[out.index("{"):])
        assert res["global_step"] == 4 and res["samples_seen"] == 32, res  # a world of 2
    states = []
    for run in runs.values():
        info = json.loads((run / "train_config.json").read_text())
        assert info["train_config"]["num_nodes"] == 2
        states.append(torch.load(run / "checkpoints" / "last.ckpt", weights_only=True))
    assert states[0]["global_step"] == states[1]["global_step"] == 4
    a, b = states[0]["state_dict"], states[1]["state_dict"]
    assert a.keys() == b.keys() and all(torch.equal(v, b[k]) for k, v in a.items())


def test_plan_minutes_refused_across_nodes(tiny_data, tmp_path, capsys, monkeypatch):
    from transpath.cli import main

    monkeypatch.setattr(sys, "argv", ["transpath", "train", "--data", str(tiny_data), "--out",
                                      str(tmp_path / "r"), "--num-nodes", "2",
                                      "--plan-minutes", "5"])
    with pytest.raises(SystemExit) as e:
        main()
    err = capsys.readouterr().err
    assert e.value.code == 2 and "--plan-minutes: not with torchrun" in err, err
    assert not (tmp_path / "r").exists()
