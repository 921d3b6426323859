"""Training, the time-budgeted schedule (:func:`plan_epochs`, :func:`measure_speed`) and :func:`fit`."""

from __future__ import annotations

import contextlib
import os
import sys
import time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import lightning.pytorch as pl
import torch
from torch.utils.data import DataLoader, Dataset

from transpath.errors import TranspathError
from transpath.train.callbacks import LineProgress, RunCheckpoint
from transpath.train.config import CHECKPOINT_NAME, TrainConfig
from transpath.train.data import (
    EpochSampler,
    TaskDataModule,
    check_data_dir,
    mix_seed,
    worker_init,
)
from transpath.train.module import TransPathModule, resolve_train_precision
from transpath.train.rundir import (
    load_checkpoint,
    load_init_weights,
    prepare_run_dir,
    read_run_info,
    write_run_info,
)


def _device_count(accelerator: str, devices: int | str) -> int:
    if isinstance(devices, int):
        return devices
    if accelerator == "cuda" and devices == "auto":
        return max(1, torch.cuda.device_count())
    return int(devices) if str(devices).isdigit() else 1


def plan_epochs(config: TrainConfig, n_train: int, samples_per_s: float,
                world_size: int = 1) -> tuple[int, int]:
    """``(epochs, samples_per_epoch)`` whose schedule fits ``config.plan_minutes``.

    Budget model: an epoch costs ``samples_per_epoch / samples_per_s`` plus validation
    (``2 * val_samples`` forward passes at ~3x the training speed) plus 5% margin.
    Keeps ``config.samples_per_epoch`` (default: the training split) unless even one
    epoch would overrun the budget, then shortens the epoch.
    """
    assert config.plan_minutes is not None
    budget = config.plan_minutes * 60.0 / 1.05
    spe = config.samples_per_epoch or n_train
    val_s = 2 * (config.val_samples or 2048) / (3.0 * samples_per_s)
    epoch_s = spe / samples_per_s + val_s
    epochs = int(budget // epoch_s)
    if epochs < 1:
        epochs = 1
        spe = int(max(budget - val_s, budget * 0.5) * samples_per_s)
    step = config.batch_size * world_size
    return epochs, max(step, spe // step * step)


def measure_speed(config: TrainConfig, dataset: Dataset, accelerator: str, precision: str,
                  channels_last: bool, steps: int = 30, warmup: int = 5) -> float:
    """Training samples/s of this config on one device (a throwaway model, real data)."""
    module = TransPathModule(config, channels_last=channels_last)
    device = torch.device("cuda" if accelerator == "cuda" else "cpu")
    module.to(device)
    if channels_last:
        module.model.to(memory_format=torch.channels_last)
    module.train()
    opt = torch.optim.Adam(module.parameters(), lr=config.max_lr)
    dtype = {"bf16-mixed": torch.bfloat16, "16-mixed": torch.float16}.get(precision)
    sampler = EpochSampler(len(dataset), (steps + warmup) * config.batch_size,  # type: ignore[arg-type]
                           config.batch_size, config.seed + 1)
    workers = TaskDataModule.auto_workers(config.workers, accelerator == "cuda")
    kw: dict[str, Any] = {"worker_init_fn": worker_init} if workers else {}
    loader = DataLoader(dataset, batch_size=config.batch_size, sampler=sampler,
                        num_workers=workers, pin_memory=device.type == "cuda", **kw)
    t0 = 0.0
    for i, (x, y) in enumerate(loader):
        if i == warmup:
            if device.type == "cuda":
                torch.cuda.synchronize()
            t0 = time.perf_counter()
        x, y = x.to(device, non_blocking=True), y.to(device, non_blocking=True)
        with torch.autocast(device.type, dtype=dtype or torch.float32, enabled=dtype is not None):
            loss = module.step_loss(x, y)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
    if device.type == "cuda":
        torch.cuda.synchronize()
    return steps * config.batch_size / (time.perf_counter() - t0)


@dataclass
class FitResult:
    """What :func:`fit` returns."""

    run_dir: Path
    checkpoint: Path
    global_step: int
    samples_seen: int
    wall_seconds: float
    val_metrics: dict[str, float]
    stopped_on_time: bool
    stop_reason: str | None = None  # None (schedule done), 'time' or 'signal'


def _devices(config: TrainConfig) -> tuple[str, str, bool]:
    """(accelerator, Lightning precision, channels_last) of a run."""
    accelerator = config.accelerator
    if accelerator == "auto":
        accelerator = "cuda" if torch.cuda.is_available() else "cpu"
    if accelerator == "cuda":
        torch.set_float32_matmul_precision("high")  # TF32 for the fp32 parts
    precision = resolve_train_precision(config, accelerator)
    channels_last = config.channels_last
    if channels_last is None:
        channels_last = accelerator == "cpu" or precision != "32-true"
    return accelerator, precision, channels_last


def _external_launch() -> bool:
    """Whether torchrun or SLURM's srun started this process as one of several ranks
    (Lightning then starts no processes of its own: every rank runs :func:`fit`)."""
    return "TORCHELASTIC_RUN_ID" in os.environ or int(os.environ.get("SLURM_NTASKS", "1")) > 1


def _plan_schedule(config: TrainConfig, dm: TaskDataModule, run_dir: Path, accelerator: str,
                   precision: str, channels_last: bool) -> dict[str, Any]:
    """With ``plan_minutes``: measure the step speed and set ``config.epochs`` /
    ``samples_per_epoch`` to fill the budget (a DDP worker reads rank 0's plan); returns
    the plan for the run info (empty without ``plan_minutes``)."""
    extra: dict[str, Any] = {}
    child = int(os.environ.get("LOCAL_RANK", "0")) > 0  # a DDP worker process
    if config.plan_minutes is not None and child:  # use rank 0's plan
        saved = read_run_info(run_dir).get("train_config", {})
        config.epochs = int(saved.get("epochs", config.epochs))
        config.samples_per_epoch = saved.get("samples_per_epoch", config.samples_per_epoch)
    elif config.plan_minutes is not None:
        assert dm.train_ds is not None
        # a differentiable-A* step takes seconds: fewer steps measure it well enough
        n = (8, 2) if config.objective == "diff-astar" else (30, 5)
        sps = measure_speed(config, dm.train_ds, accelerator, precision, channels_last,
                            steps=n[0], warmup=n[1])
        world = _device_count(accelerator, config.devices) * config.num_nodes
        config.epochs, config.samples_per_epoch = plan_epochs(
            config, dm.n_train, sps * world, world)
        extra["plan"] = {"measured_samples_per_s": sps * world, "devices": world,
                         "epochs": config.epochs,
                         "samples_per_epoch": config.samples_per_epoch}
        print(f"[train] measured {sps * world:.1f} samples/s: planning {config.epochs} "
              f"epoch(s) of {config.samples_per_epoch} samples for ~{config.plan_minutes:g} "
              "min", file=sys.stderr, flush=True)
    return extra


def _trainer(config: TrainConfig, run_dir: Path, accelerator: str, precision: str,
             callbacks: list[pl.Callback], progress: bool, deterministic: bool) -> pl.Trainer:
    """The Lightning trainer of a run: its loggers (CSV, TensorBoard when installed),
    our callbacks, no Lightning checkpointing (RunCheckpoint does it)."""
    from lightning.pytorch.loggers import CSVLogger, TensorBoardLogger

    # one CSV version per session (version_0, version_1 after a resume...): Lightning's
    # CSV writer would otherwise overwrite the earlier sessions' rows
    loggers: list[Any] = [CSVLogger(run_dir / "logs", name="csv")]
    with contextlib.suppress(Exception):  # tensorboard is optional at run time
        loggers.append(TensorBoardLogger(run_dir / "logs", name="tb", version=0,
                                         default_hp_metric=False))
    devices = config.devices
    if accelerator == "cpu" and devices == "auto":
        devices = 1
    return pl.Trainer(
        accelerator=accelerator, devices=devices, num_nodes=config.num_nodes,
        precision=precision,  # type: ignore[arg-type]
        max_epochs=config.epochs, logger=loggers, callbacks=callbacks,
        enable_checkpointing=False, enable_progress_bar=progress, enable_model_summary=False,
        num_sanity_val_steps=0, log_every_n_steps=min(50, 10 ** 9), use_distributed_sampler=False,
        deterministic=deterministic, default_root_dir=str(run_dir),
        gradient_clip_val=config.grad_clip,
    )


def fit(
    config: TrainConfig,
    run_dir: str | os.PathLike[str],
    *,
    data_dir: str | os.PathLike[str] | None = None,
    resume: bool = False,
    train_dataset: Dataset | None = None,
    val_dataset: Dataset | None = None,
    val_hard_dataset: Dataset | None = None,
    callbacks: Sequence[pl.Callback] = (),
    deterministic: bool = False,
) -> FitResult:
    """Train (or resume) a run in ``run_dir``; returns where it stands at the end.

    Data comes from a dataset folder (``data_dir``, built by ``transpath data build``)
    or from given datasets yielding ``(x (2,H,W) float32, y (1,H,W) float32)``.
    ``callbacks`` run after the run's own checkpoint callback (in its hooks' order).
    ``resume=True`` continues ``run_dir/checkpoints/last.ckpt`` with the run's saved
    config (only the fields in :data:`RUNTIME_FIELDS` may differ).
    """
    run_dir = Path(run_dir)
    if not resume and config.plan_minutes is not None and (
            config.num_nodes > 1 or _external_launch()):
        raise TranspathError("--plan-minutes: not with torchrun, srun or --num-nodes (each "
                             "process would plan alone); give --epochs")
    data_str = str(data_dir) if data_dir is not None else None
    if data_dir is not None:
        check_data_dir(Path(data_dir))
    config = prepare_run_dir(run_dir, config, data_str, resume)
    if resume:  # a clear error for an unreadable checkpoint, before Lightning starts
        load_checkpoint(run_dir / "checkpoints" / CHECKPOINT_NAME)
    if config.threads is not None:
        torch.set_num_threads(config.threads)

    dm = TaskDataModule(config, data_dir, train_dataset=train_dataset, val_dataset=val_dataset,
                        val_hard_dataset=val_hard_dataset)
    accelerator, precision, channels_last = _devices(config)
    if not resume:
        extra = _plan_schedule(config, dm, run_dir, accelerator, precision, channels_last)
        write_run_info(run_dir, config, data_str, extra)
    torch.manual_seed(mix_seed(config.seed, 0x1417))  # weight init depends on the seed only
    module = TransPathModule(config, channels_last=channels_last)
    module.val_names = dm.val_names
    if config.init_weights and not resume:
        load_init_weights(module, config.init_weights)

    progress = config.progress if config.progress is not None else sys.stderr.isatty()
    ckpt_cb = RunCheckpoint(run_dir, config.checkpoint_minutes, config.checkpoint_every_steps,
                            config.max_minutes)
    cbs: list[pl.Callback] = [ckpt_cb, *callbacks]
    if not progress:
        cbs.append(LineProgress())
    trainer = _trainer(config, run_dir, accelerator, precision, cbs, progress, deterministic)
    ckpt_path = ckpt_cb.ckpt_path if resume else None
    from lightning.pytorch.utilities.exceptions import SIGTERMException

    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*does not have many workers.*")
        warnings.filterwarnings("ignore", message=".*The number of training batches.*")
        warnings.filterwarnings("ignore", message=".*LeafSpec.*is deprecated.*")
        try:
            trainer.fit(module, datamodule=dm, ckpt_path=ckpt_path, weights_only=True)
        except SIGTERMException:  # checkpoint written at the last batch; stop cleanly
            ckpt_cb.stop_reason = "signal"
    return FitResult(
        run_dir=run_dir, checkpoint=ckpt_cb.ckpt_path, global_step=trainer.global_step,
        samples_seen=module.samples_seen(), wall_seconds=module.wall_seconds(),
        val_metrics=dict(ckpt_cb.val_metrics), stopped_on_time=ckpt_cb.stopped_on_time,
        stop_reason=ckpt_cb.stop_reason,
    )
