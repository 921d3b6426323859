"""Training pipeline: data order, overfitting, exact resume after kill -9, time limit,
export round trip, CLI errors. Tiny model on a tiny procedural dataset (seconds)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest
import torch

from transpath.errors import TranspathError
from transpath.train import (
    EpochSampler,
    TrainConfig,
    TransPathModule,
    export_run,
    fit,
    plan_epochs,
)

# dropout on (the resume test must reproduce the dropout masks); tiny widths for speed
TINY = dict(widths=[8, 8, 16, 16], n_heads=2, n_transformer_blocks=1,
            cnn_dropout=0.1, attn_dropout=0.1)
ENV = {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "NUMBA_NUM_THREADS": "1"}


def tiny_config(**kw: object) -> TrainConfig:
    base = dict(mode="ppm", preset="compact", epochs=2, samples_per_epoch=48, batch_size=8,
                val_samples=16, model_overrides=TINY, precision="32-true", threads=1,
                workers=0, progress=False, checkpoint_every_steps=1000)
    base.update(kw)
    return TrainConfig(**base)  # type: ignore[arg-type]


def final_weights(run_dir) -> dict[str, torch.Tensor]:
    ck = torch.load(run_dir / "checkpoints" / "last.ckpt", map_location="cpu", weights_only=True)
    return ck["state_dict"], ck["optimizer_states"][0], ck["global_step"]


def assert_same_run(a, b) -> None:
    sa, oa, ga = final_weights(a)
    sb, ob, gb = final_weights(b)
    assert ga == gb
    assert sa.keys() == sb.keys()
    for k in sa:
        assert torch.equal(sa[k], sb[k]), k
    for k in oa["state"]:
        assert torch.equal(oa["state"][k]["exp_avg"], ob["state"][k]["exp_avg"])
        assert torch.equal(oa["state"][k]["exp_avg_sq"], ob["state"][k]["exp_avg_sq"])


@pytest.fixture(scope="session")
def full_run(tiny_data, tmp_path_factory: pytest.TempPathFactory):
    run = tmp_path_factory.mktemp("runs") / "full"
    torch.set_num_threads(1)
    res = fit(tiny_config(), run, data_dir=tiny_data, deterministic=True)
    return run, res


# -----------------------------------------------------------------------------


def test_epoch_sampler_order_is_deterministic_and_resumable():
    s = EpochSampler(n_items=10, samples_per_epoch=24, batch_size=4, seed=5)
    assert s.batches_per_epoch == 6 and len(s) == 24
    e0 = list(s)
    assert sorted(e0[:10]) == list(range(10))  # chained permutations
    assert list(EpochSampler(10, 24, 4, seed=5)) == e0  # depends on (seed, epoch) only
    s.set_epoch(1)
    assert list(s) != e0
    assert list(EpochSampler(10, 24, 4, seed=6)) != e0
    # resuming after 2 optimiser steps of epoch 1 skips exactly those 8 items
    pos = {"step": 6 + 2}
    r = EpochSampler(10, 24, 4, seed=5, position_fn=lambda: pos["step"])
    r.set_epoch(1)
    assert list(r) == list(s)[8:]
    # ranks take disjoint shares of the same epoch
    r0 = list(EpochSampler(10, 24, 4, seed=5, rank=0, world_size=2))
    r1 = list(EpochSampler(10, 24, 4, seed=5, rank=1, world_size=2))
    assert len(r0) == len(r1) == 12
    assert sorted(r0 + r1) == sorted(EpochSampler(10, 24, 4, seed=5, world_size=2)
                                     .epoch_order(0).tolist())
    with pytest.raises(TranspathError, match="smaller than one batch"):
        EpochSampler(10, 3, 4, seed=0)
    with pytest.raises(TranspathError, match="batch_size"):
        r.load_state_dict({**r.state_dict(), "batch_size": 8})


def test_plan_epochs_fits_the_budget():
    cfg = tiny_config(plan_minutes=10.0, samples_per_epoch=6000, batch_size=50, val_samples=100)
    epochs, spe = plan_epochs(cfg, n_train=100_000, samples_per_s=100.0)
    assert spe == 6000
    epoch_s = 6000 / 100 + 200 / 300
    assert epochs == int(600 / 1.05 // epoch_s) == 9
    # one epoch of the whole split would overrun: the epoch is shortened
    epochs, spe = plan_epochs(tiny_config(plan_minutes=1.0, samples_per_epoch=None,
                                          batch_size=50), n_train=100_000, samples_per_s=100.0)
    assert epochs == 1 and 0 < spe <= 60 * 100 and spe % 50 == 0


def test_loss_decreases_when_overfitting_a_fixed_batch(tiny_data):
    from transpath.data import TorchTaskDataset

    torch.manual_seed(0)
    ds = TorchTaskDataset(tiny_data, "train", "ppm")
    x, y = (torch.stack(t) for t in zip(*[ds[i] for i in range(4)], strict=True))
    module = TransPathModule(tiny_config(model_overrides={**TINY, "cnn_dropout": 0.0,
                                                           "attn_dropout": 0.0}))
    opt = torch.optim.Adam(module.parameters(), lr=3e-3)
    losses = []
    for _ in range(40):
        loss = module.loss(module(x), y)
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses.append(loss.item())
    assert losses[-1] < 0.5 * losses[0]
    # the positive-cell weight multiplies the error on cells with a target > 0
    pred = torch.full_like(y, 0.5)
    w3 = TransPathModule(tiny_config(positive_weight=3.0)).loss(pred, y)
    expected = ((pred - y) ** 2 * torch.where(y > 0, 3.0, 1.0)).mean()
    assert torch.allclose(w3, expected)


def test_full_run_writes_checkpoint_logs_snapshots(full_run):
    run, res = full_run
    assert res.global_step == 12 and res.samples_seen == 96 and not res.stopped_on_time
    assert {"val_loss", "val_mse", "val_hard_mse"} <= res.val_metrics.keys()
    assert (run / "checkpoints" / "last.ckpt").is_file()
    assert not list((run / "checkpoints").glob("*.tmp"))
    snaps = sorted(p.name for p in (run / "snapshots").glob("*.safetensors"))
    assert snaps == ["step_00000006.safetensors", "step_00000012.safetensors"]
    csv = (run / "logs" / "csv" / "version_0" / "metrics.csv").read_text().splitlines()
    header = csv[0].split(",")
    assert {"val_loss", "samples_seen", "wall_minutes", "cpu_minutes"} <= set(header)
    vm = json.loads((run / "val_metrics.json").read_text())
    assert vm["global_step"] == 12 and vm["samples_seen"] == 96


def test_kill_9_then_resume_equals_uninterrupted(full_run, tiny_data, tmp_path):
    run = tmp_path / "killed"
    # a real process, SIGKILLed right after the checkpoint of step 8 (mid epoch 2): a
    # callback after the run's own, which saved in the same hook just before
    code = textwrap.dedent(f"""
        import os, signal
        import lightning.pytorch as pl
        import torch; torch.set_num_threads(1)
        from transpath.train import TrainConfig, fit

        class Crash(pl.Callback):
            def on_train_batch_end(self, trainer, *args):
                if trainer.global_step >= 8:
                    os.kill(os.getpid(), signal.SIGKILL)

        cfg = TrainConfig(**{tiny_config(checkpoint_every_steps=4).to_dict()!r})
        fit(cfg, {str(run)!r}, data_dir={str(tiny_data)!r}, deterministic=True,
            callbacks=[Crash()])
    """)
    p = subprocess.run([sys.executable, "-c", code], env={**os.environ, **ENV},
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == -9, p.stderr[-2000:]
    assert final_weights(run)[2] == 8
    res = fit(tiny_config(checkpoint_every_steps=4), run, data_dir=tiny_data, resume=True,
              deterministic=True)
    assert res.global_step == 12
    assert_same_run(full_run[0], run)


def test_time_limit_stops_with_checkpoint_and_resume_completes(full_run, tiny_data, tmp_path):
    run = tmp_path / "timed"
    res = fit(tiny_config(max_minutes=1e-6), run, data_dir=tiny_data, deterministic=True)
    assert res.stopped_on_time and res.global_step == 1
    assert final_weights(run)[2] == 1
    with pytest.raises(TranspathError, match="already holds a run"):
        fit(tiny_config(), run, data_dir=tiny_data)
    with pytest.raises(TranspathError, match="epochs"):
        fit(tiny_config(epochs=3), run, data_dir=tiny_data, resume=True)
    res = fit(tiny_config(), run, data_dir=tiny_data, resume=True, deterministic=True)
    assert res.global_step == 12 and not res.stopped_on_time
    assert_same_run(full_run[0], run)
    assert res.wall_seconds >= full_run[1].wall_seconds * 0.2  # summed over both sessions
    # the learning curve survives the resume: one CSV per session + the jsonl history
    assert (run / "logs" / "csv" / "version_0" / "metrics.csv").is_file()
    assert (run / "logs" / "csv" / "version_1" / "metrics.csv").is_file()
    hist = [json.loads(line) for line in (run / "val_history.jsonl").read_text().splitlines()]
    assert [h["global_step"] for h in hist][-2:] == [6, 12]
    assert hist[-1]["samples_seen"] == 96 and "val_loss" in hist[-1]["metrics"]
    # resuming a finished run changes nothing
    again = fit(tiny_config(), run, data_dir=tiny_data, resume=True)
    assert again.global_step == 12
    assert_same_run(full_run[0], run)


def test_export_round_trip(full_run, tiny_data, tmp_path):
    from transpath.data.dataset import manifest_sha256
    from transpath.nn.weights import load_weights

    run, res = full_run
    sd, _, _ = final_weights(run)
    x = torch.from_numpy(np.random.default_rng(0).random((2, 2, 64, 64)).astype(np.float32))
    ref = TransPathModule(tiny_config())
    ref.load_state_dict(sd)
    ref.eval()
    with torch.no_grad():
        expected = ref.model(x)
    for dtype, tol in (("fp32", 0.0), ("fp16", 5e-3)):
        out = export_run(run, tmp_path / f"w_{dtype}.safetensors", dtype=dtype)
        model, md = load_weights(out)
        with torch.no_grad():
            got = model(x)
        assert (got - expected).abs().max().item() <= tol
        assert md["data_manifest_sha256"] == manifest_sha256(tiny_data)
        assert md["corner_cutting"] == "true"
        assert int(md["samples_seen"]) == res.samples_seen == 96
        assert json.loads(md["val_metrics"]) == pytest.approx(res.val_metrics)
        assert json.loads(md["config"])["mode"] == "ppm"
        assert float(md["wall_time_s"]) > 0
        assert json.loads(md["train_map_sizes"]) == [64]  # the planners read it (pyramid)
    with pytest.raises(FileNotFoundError, match="no checkpoint"):
        export_run(tmp_path, tmp_path / "x.safetensors")


def run_cli(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str]:
    from transpath.cli import main

    old = sys.argv
    sys.argv = ["transpath", *args]
    try:
        with pytest.raises(SystemExit) as e:
            main()
    finally:
        sys.argv = old
    return int(e.value.code or 0), capsys.readouterr().err


def test_cli_errors_are_one_line(tmp_path, capsys):
    code, err = run_cli(["train", "--data", str(tmp_path / "missing"), "--out",
                         str(tmp_path / "run")], capsys)
    assert code == 2
    assert err.startswith("error: --data") and "missing" in err and err.count("\n") == 1
    (tmp_path / "empty").mkdir()
    code, err = run_cli(["train", "--data", str(tmp_path / "empty"), "--out",
                         str(tmp_path / "run")], capsys)
    assert code == 2 and "manifest.json" in err and err.count("\n") == 1
    code, err = run_cli(["train", "--resume", "--out", str(tmp_path / "run")], capsys)
    assert code == 2 and "no run to resume" in err
    code, err = run_cli(["export", str(tmp_path / "nothing"), "--out",
                         str(tmp_path / "w.safetensors")], capsys)
    assert code == 2 and err.startswith("error:")
    assert not (tmp_path / "run").exists() and not (tmp_path / "w.safetensors").exists()


def test_init_weights_and_unreadable_checkpoint(full_run, tiny_data, tmp_path):
    from transpath.train import load_init_weights

    run, _ = full_run
    w = export_run(run, tmp_path / "w.safetensors")
    module = TransPathModule(tiny_config())
    load_init_weights(module, str(w))
    sd, _, _ = final_weights(run)
    for k, v in module.state_dict().items():
        assert torch.equal(v, sd[k]), k
    # a warm start from another mode (same architecture) is allowed: h from cf, cf from ppm
    other = TransPathModule(tiny_config(mode="cf"))
    load_init_weights(other, str(w))
    for k, v in other.model.state_dict().items():
        assert torch.equal(v, module.model.state_dict()[k]), k
    assert other.model_config.mode == "cf"
    # another architecture is refused
    with pytest.raises(TranspathError, match="does not match"):
        load_init_weights(TransPathModule(tiny_config(
            model_overrides={**TINY, "widths": [8, 8, 16, 32]})), str(w))
    # a truncated checkpoint is refused with a clear error, not a traceback from Lightning
    broken = tmp_path / "broken"
    (broken / "checkpoints").mkdir(parents=True)
    (broken / "train_config.json").write_text((run / "train_config.json").read_text())
    data = (run / "checkpoints" / "last.ckpt").read_bytes()
    (broken / "checkpoints" / "last.ckpt").write_bytes(data[: len(data) // 2])
    with pytest.raises(TranspathError, match="not a readable transpath checkpoint"):
        fit(tiny_config(), broken, data_dir=tiny_data, resume=True)


def test_warm_start_counts_the_init_weights_training_hours(full_run, tiny_data, tmp_path):
    from transpath.nn.weights import RESERVED_KEYS, load_weights, save_weights

    run, _ = full_run
    model, meta = load_weights(export_run(run, tmp_path / "w.safetensors"))
    # the starting weights say they took 1.5 training hours (CPU: 2.75)
    meta.update(training_hours="1.500", training_cpu_hours="2.750")
    w0 = tmp_path / "w0.safetensors"
    save_weights(w0, model, model.config, extra_metadata={
        k: v for k, v in meta.items() if k not in RESERVED_KEYS})
    _, m0 = load_weights(w0)
    assert m0["training_hours"] == "1.500"
    warm = tmp_path / "warm"
    fit(tiny_config(epochs=1, init_weights=str(w0)), warm, data_dir=tiny_data)
    w1 = export_run(warm, tmp_path / "w1.safetensors")
    _, m1 = load_weights(w1)
    own = float(m1["wall_time_s"]) / 3600.0
    assert m1["init_weights"] == str(w0)
    assert m1["init_training_hours"] == m0["training_hours"]
    assert float(m1["training_hours"]) == pytest.approx(1.5 + own, abs=1e-3)
    assert float(m1["training_cpu_hours"]) >= 2.75


def test_ctrl_c_stops_with_checkpoint_and_resume_completes(full_run, tiny_data, tmp_path):
    import signal

    import lightning.pytorch as pl

    class CtrlCAt(pl.Callback):
        def on_train_batch_end(self, trainer, *args):
            if trainer.global_step == 3:
                os.kill(os.getpid(), signal.SIGINT)

    run = tmp_path / "interrupted"
    # A process started in the background (nohup, CI) may inherit SIGINT ignored:
    # install Python's default handler for this test and put the old one back after.
    inherited = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        res = fit(tiny_config(), run, data_dir=tiny_data, deterministic=True,
                  callbacks=[CtrlCAt()])
        assert res.stop_reason == "signal" and res.global_step == 4  # stops at the next batch
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # handler restored
    finally:
        signal.signal(signal.SIGINT, inherited)
    res = fit(tiny_config(), run, data_dir=tiny_data, resume=True, deterministic=True)
    assert res.global_step == 12 and res.stop_reason is None
    assert_same_run(full_run[0], run)


def test_model_set_parsing(capsys, tmp_path):
    from transpath.cli.train import _parse_model_set

    assert _parse_model_set(["n_transformer_blocks=0", "widths=[8, 16, 32, 64]"]) == {
        "n_transformer_blocks": 0, "widths": [8, 16, 32, 64]}
    cfg = TrainConfig(preset="compact", model_overrides=_parse_model_set(
        ["n_transformer_blocks=0"])).model_config()
    assert cfg.n_transformer_blocks == 0 and cfg.widths == (16, 32, 64, 128)
    for bad in ("nope=1", "n_transformer_blocks", "mode=cf"):
        code, err = run_cli(["train", "--data", str(tmp_path), "--out", str(tmp_path / "r"),
                             "--model-set", bad], capsys)
        assert code == 2 and "--model-set" in err, err
    assert not (tmp_path / "r").exists()


# ----------------------------------------------------------------------------- diff-A*

def test_path_targets_hold_an_optimal_path(tiny_data):
    from transpath.data import TorchTaskDataset, open_dataset
    from transpath.grid import path_cost

    ds = TorchTaskDataset(tiny_data, "val", "cost", target="path")
    tasks = open_dataset(tiny_data, "val")
    for i in range(min(6, len(ds))):
        x, y = ds.arrays(i)
        t = tasks[i]
        assert x[1, t.start[0], t.start[1]] == 1.0 and x[1, t.goal[0], t.goal[1]] == 1.0
        assert y[1, t.start[0], t.start[1]] == 1.0 and y[1].sum() == 1.0
        assert y[2, t.goal[0], t.goal[1]] == 1.0 and y[2].sum() == 1.0
        # walk the marked cells from the start: a connected path whose cost is h*(start)
        cells = [tuple(t.start)]
        left = {tuple(c) for c in np.argwhere(y[0] > 0.5)} - {cells[0]}
        while left:
            r, c = cells[-1]
            nxt = [n for n in left if max(abs(n[0] - r), abs(n[1] - c)) == 1]
            assert len(nxt) == 1
            cells.append(nxt[0])
            left.remove(nxt[0])
        assert cells[-1] == tuple(t.goal)
        cost = path_cost(t.grid, np.array(cells), bool(t.corner_cutting))
        assert cost == pytest.approx(float(t.hstar[t.start]), rel=1e-9)
    with pytest.raises(TranspathError, match="no ground truth"):
        TorchTaskDataset(tiny_data, "val", "cost")


def test_diff_astar_config_is_checked():
    with pytest.raises(TranspathError, match="no ground truth"):
        tiny_config(mode="cost")
    with pytest.raises(TranspathError, match="needs --mode"):
        tiny_config(mode="ppm", objective="diff-astar")
    with pytest.raises(TranspathError, match="objective"):
        tiny_config(objective="rl")
    with pytest.raises(TranspathError, match="search_tmax"):
        tiny_config(mode="cf", objective="diff-astar", search_tmax=0.0)


@pytest.mark.parametrize("mode", ["cost", "cf"])
def test_diff_astar_training_runs_exports_and_plans(mode, tiny_data, tmp_path):
    """Neural A* (mode cost) and cf through differentiable A*: a tiny run, its export,
    and the planner that uses it."""
    from transpath.data import open_dataset
    from transpath.planning.planners import Planner

    torch.set_num_threads(1)
    cfg = tiny_config(mode=mode, objective="diff-astar", epochs=1, samples_per_epoch=16,
                      val_samples=8, search_tmax=0.1)
    res = fit(cfg, tmp_path / "run", data_dir=tiny_data)
    assert res.global_step == 2
    vm = res.val_metrics
    assert np.isfinite(vm["val_loss"]) and 0.0 < vm["val_loss"] < 1.0
    assert 1.0 <= vm["val_expanded"] <= 0.1 * 64 * 64 + 1e-9
    w = export_run(tmp_path / "run", tmp_path / f"{mode}.safetensors")
    name = "neural-astar" if mode == "cost" else "wastar-cf"
    planner = Planner.from_pretrained(name, w)
    ds = open_dataset(tiny_data, "test")
    t = ds[0]
    r = planner.plan(t.grid, t.start, t.goal)
    assert r.found and r.cost >= float(t.hstar[t.start]) - 1e-9
    assert r.predicted is not None and r.predicted.shape == t.grid.shape


def test_train_cli_options_map_one_to_one_onto_the_config():
    import dataclasses
    import inspect
    import typing

    from transpath.cli.train import HAND_WRITTEN, OTHER_FIELDS, train

    fields = {f.name: str(f.type).replace(" | None", "") for f in dataclasses.fields(TrainConfig)}
    params = inspect.signature(train).parameters
    options = {n: p for n, p in params.items() if n not in HAND_WRITTEN}
    assert set(HAND_WRITTEN) <= set(params)
    assert set(options) | set(OTHER_FIELDS) == set(fields)
    assert not set(options) & set(OTHER_FIELDS)
    hints = typing.get_type_hints(train)
    for name, p in options.items():
        kind = [a for a in typing.get_args(hints[name]) if a is not type(None)]
        assert len(kind) == 1 and kind[0].__name__ == fields[name], name
        info = p.default  # typer.Option(None, "--flag", help=...)
        assert info.default is None and info.param_decls[0].startswith("--")
        assert info.help and info.help.endswith("."), name


def test_epoch_sampler_groups_never_mix_map_sizes():
    groups = [(0, 70), (70, 100)]  # e.g. 70 64x64 tasks, then 30 128x128 ones
    for world in (1, 2):
        ranks = [list(EpochSampler(100, 160, 4, seed=3, rank=r, world_size=world,
                                   groups=groups)) for r in range(world)]
        for order in ranks:
            batches = [order[i:i + 4] for i in range(0, len(order), 4)]
            assert all(len({x >= 70 for x in b}) == 1 for b in batches)
        allb = [x for o in ranks for x in o]
        assert len(allb) == 160 // (4 * world) * 4 * world
        big = sum(x >= 70 for x in allb) / len(allb)
        assert 0.2 <= big <= 0.4  # the 128x128 group's share follows its items (30%)
        assert set(allb) >= set(range(70, 100))  # every item of the small group is drawn
    assert list(EpochSampler(100, 160, 4, seed=3, groups=groups)) == list(
        EpochSampler(100, 160, 4, seed=3, groups=groups))
    with pytest.raises(TranspathError, match="partition"):
        EpochSampler(100, 160, 4, seed=3, groups=[(0, 50), (60, 100)])
    from torch.utils.data import ConcatDataset

    from transpath.train.data import size_groups

    class Part(list):
        def __init__(self, n, shape):
            super().__init__(range(n))
            self.map_shape = shape

    cat = ConcatDataset([Part(5, (64, 64)), Part(3, (64, 64)), Part(4, (128, 128))])
    assert size_groups(cat) == [(0, 8), (8, 12)]
    assert size_groups(Part(5, (64, 64))) == [(0, 5)]
