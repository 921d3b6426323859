"""The distributed path: Lightning DDP on CPU (2 processes, gloo), a checkpoint, a resume.

It runs ``fit`` in a real launcher process (Lightning starts the second rank by
re-running the script), stops after one step on the time limit, resumes, and checks
that the resume starts from exactly the uninterrupted 2-process run's state and ends
at the same step, schedule position and (closely) the same weights.
"""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import textwrap

import torch

SCRIPT = textwrap.dedent("""
    import json, sys
    import torch
    torch.set_num_threads(1)
    from transpath.train import TrainConfig, fit
    run, data, resume, max_minutes = sys.argv[1], sys.argv[2], sys.argv[3] == "1", sys.argv[4]
    cfg = TrainConfig(mode="ppm", preset="compact", epochs=2, samples_per_epoch=32,
                      batch_size=4, val_samples=8, precision="32-true", threads=1, workers=0,
                      progress=False, accelerator="cpu", devices=2,
                      checkpoint_every_steps=1,
                      max_minutes=None if max_minutes == "none" else float(max_minutes),
                      model_overrides=dict(widths=[8, 8, 16, 16], n_heads=2,
                                           n_transformer_blocks=1))
    res = fit(cfg, run, data_dir=data, resume=resume, deterministic=True)
    import torch.distributed as dist
    rank = dist.get_rank() if dist.is_available() and dist.is_initialized() else 0
    if rank == 0:
        print("RESULT " + json.dumps({"step": res.global_step, "samples": res.samples_seen,
                                      "stopped_on_time": res.stopped_on_time}), flush=True)
""")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _start(script, run, data, resume: bool, max_minutes: str) -> subprocess.Popen:
    """One launch (rank 0, which starts rank 1) on a port of its own, so that two can run
    at once."""
    env = {**os.environ, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
           "NUMBA_NUM_THREADS": "1", "PL_DISABLE_FORK": "1", "MASTER_ADDR": "127.0.0.1",
           "MASTER_PORT": str(_free_port())}
    env.pop("LOCAL_RANK", None)
    return subprocess.Popen([sys.executable, str(script), str(run), str(data),
                             "1" if resume else "0", max_minutes], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _result(p: subprocess.Popen) -> dict:
    try:
        out, err = p.communicate(timeout=300)
    except subprocess.TimeoutExpired:
        p.kill()
        raise
    assert p.returncode == 0, err[-3000:]
    lines = [ln for ln in out.splitlines() if ln.startswith("RESULT ")]
    assert len(lines) == 1, out[-2000:] + err[-2000:]
    return json.loads(lines[0][7:])


def test_ddp_two_processes_checkpoint_and_resume(tiny_data, tmp_path):
    script = tmp_path / "ddp_fit.py"
    script.write_text(SCRIPT)
    # 32 samples per epoch over 2 ranks x batch 4 -> 4 steps per epoch, 8 in all. The
    # uninterrupted run and the one stopped on time run side by side (one core each, most of
    # a launch being imports), then the resume.
    full_run = _start(script, tmp_path / "full", tiny_data, False, "none")
    part_run = _start(script, tmp_path / "part", tiny_data, False, "1e-6")
    full, part = _result(full_run), _result(part_run)
    assert full == {"step": 8, "samples": 64, "stopped_on_time": False}
    assert part["stopped_on_time"] and part["step"] == 1
    done = _result(_start(script, tmp_path / "part", tiny_data, True, "none"))
    assert done["step"] == 8 and done["samples"] == 64
    from safetensors.torch import load_file

    # the checkpoint the resume starts from is exactly the uninterrupted run's step 1
    snap = "snapshots/step_00000001.safetensors"
    one_full, one_part = load_file(tmp_path / "full" / snap), load_file(tmp_path / "part" / snap)
    assert all(torch.equal(v, one_part[k]) for k, v in one_full.items())
    a = torch.load(tmp_path / "full" / "checkpoints" / "last.ckpt", weights_only=True)
    b = torch.load(tmp_path / "part" / "checkpoints" / "last.ckpt", weights_only=True)
    assert a["global_step"] == b["global_step"] == 8
    assert a["lr_schedulers"][0]["last_epoch"] == b["lr_schedulers"][0]["last_epoch"] == 8
    # Unlike a single-process resume (bitwise, tests/test_train.py), the first step after a
    # DDP resume differs in the last bits (DDP's gradient reducer starts afresh), which
    # Adam amplifies on this 8-step toy schedule to ~1e-3: close, not identical.
    for k, v in a["state_dict"].items():
        assert torch.allclose(v, b["state_dict"][k], atol=2e-2), k
