"""Training: a resumable, CPU-first Lightning pipeline for :class:`TransPathNet`.

One function does it all::

    from transpath.train import TrainConfig, fit
    fit(TrainConfig(mode="ppm", preset="compact", epochs=4), "runs/ppm", data_dir="data/tmp")

What it does (the paper's recipe, made fault tolerant):

* **Loss**: L2 for ``ppm`` and ``cf``, L1 for ``h`` (``positive_weight`` > 1 weighs
  the cells with a target > 0 more, for the sparse PPM; 1 = the plain loss). Mode
  ``multi`` trains the three heads of one network at once: the sum of the three
  losses weighted by ``head_weights``. ``mask_blocked`` averages the loss over free
  cells only (blocked cells have a trivial target).
* **Target**: ``ppm_floor`` (e.g. 0.95) rescales the PPM target's band of near-optimal
  cells to ``(v - floor) / (1 - floor)``: a sharper ridge, the same cell ranking.
* **Data**: ``train_min_hardness`` trains on the tasks at least that hard only
  (validation keeps all); ``extra_train_data`` adds the training splits of more
  dataset folders (e.g. ``--source diverse`` maps, for generalisation) to the main
  folder's, whose validation split alone is used.
* **Optimiser**: Adam (``weight_decay`` optional), OneCycleLR stepped per batch up to
  ``max_lr`` (4e-4, the paper's) over ``epochs * batches_per_epoch`` steps.
* **Data order**: epoch ``e`` visits ``samples_per_epoch`` training tasks in an order
  that depends on ``(seed, e)`` only (:class:`EpochSampler`). An epoch may be smaller
  than the training split (a fresh random subset each epoch) or larger (several
  permutations chained).
* **Dropout RNG**: reseeded before every step from ``(seed, global_step, rank)``, so
  a resumed run draws the same dropout masks as an uninterrupted one.
* **Checkpoints**: ``RUN_DIR/checkpoints/last.ckpt`` is rewritten (temp file + rename)
  every ``checkpoint_minutes``, after every validation, and when ``max_minutes``
  runs out (training then stops cleanly). Every checkpoint also leaves a weights
  snapshot ``RUN_DIR/snapshots/step_XXXXXXXX.safetensors``. ``resume=True`` continues
  from ``last.ckpt`` -- also after a ``kill -9`` -- with the same weights, optimiser,
  scheduler, data position and RNG: the result equals an uninterrupted run.
* **Logs**: CSV (``RUN_DIR/logs/csv/version_<session>``) and TensorBoard
  (``RUN_DIR/logs/tb``) -- nothing leaves the machine. Every validation also logs
  ``samples_seen``, ``wall_minutes`` and ``cpu_minutes`` and appends one JSON line to
  ``RUN_DIR/val_history.jsonl`` (the learning curve over all sessions; keep the last
  line of a repeated ``global_step``); ``RUN_DIR/val_metrics.json`` holds the latest.
  Validation metrics: ``val_loss`` / ``val_mse`` / ``val_mae`` on a fixed subset of
  ``val_samples`` val tasks, and the same as ``val_hard_*`` on val tasks with hardness
  >= ``hard_min_hardness`` (1.5; the paper's ablation metric).
* **Time budget**: ``plan_minutes`` measures the speed first and sizes the schedule
  (``epochs``) to the budget, so the one-cycle schedule ends when the time does.
* **Hardware**: on CPU, bf16 autocast when the CPU has native bf16 (AVX512-BF16/AMX)
  and channels_last; on CUDA, ``bf16-mixed`` and all visible GPUs (DDP) by default.

:func:`export_run` turns a run into a ``.safetensors`` file (weights + config,
grid rules, data manifest hash, validation metrics, samples seen, wall time).
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import math
import os
import signal
import sys
import threading
import time
import warnings
from collections.abc import Callable, Iterator, Sequence
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

import lightning.pytorch as pl
import numpy as np
import torch
from torch.utils.data import DataLoader, Dataset, Sampler, Subset

from transpath.errors import TranspathError
from transpath.io.atomic import atomic_write_text
from transpath.model import HEADS, MODES, PRESETS, ModelConfig, TransPathNet, heads

CHECKPOINT_NAME = "last.ckpt"
TRAIN_CONFIG_NAME = "train_config.json"
VAL_METRICS_NAME = "val_metrics.json"
VAL_HISTORY_NAME = "val_history.jsonl"
PRECISIONS = ("auto", "32-true", "bf16-mixed", "16-mixed")
# Fields of TrainConfig that may change when a run is resumed (they do not affect
# the result, only how fast / how long this session runs).
RUNTIME_FIELDS = frozenset(
    {"threads", "workers", "checkpoint_minutes", "checkpoint_every_steps", "max_minutes",
     "progress", "compile"}
)


# -----------------------------------------------------------------------------
# Configuration


@dataclass
class TrainConfig:
    """Everything that defines a training run (saved as ``RUN_DIR/train_config.json``).

    ``samples_per_epoch=None`` means the whole training split. ``threads=None`` keeps
    torch's default; ``workers=None`` picks DataLoader workers automatically.
    ``precision='auto'``: bf16-mixed where the hardware has native bf16, else 32-true.
    ``model_overrides`` are passed to :meth:`ModelConfig.preset` (e.g. ``widths``).
    ``plan_minutes``: when a new run starts, measure the training speed for a few
    steps and set ``epochs`` (and, if one epoch would not fit, ``samples_per_epoch``)
    so that the whole one-cycle schedule takes about that long (see :func:`plan_epochs`).
    """

    mode: str = "ppm"
    preset: str = "compact"
    epochs: int = 10
    samples_per_epoch: int | None = None
    batch_size: int = 64
    max_lr: float = 4e-4
    weight_decay: float = 0.0
    pct_start: float = 0.3
    positive_weight: float = 1.0
    head_weights: tuple[float, float, float] = (1.0, 1.0, 1.0)
    mask_blocked: bool = False
    train_min_hardness: float | None = None
    ppm_floor: float | None = None
    extra_train_data: tuple[str, ...] = ()
    grad_clip: float | None = None
    compile: bool = False
    seed: int = 0
    val_samples: int | None = 2048
    hard_min_hardness: float = 1.5
    threads: int | None = None
    workers: int | None = None
    precision: str = "auto"
    channels_last: bool | None = None
    accelerator: str = "auto"
    devices: int | str = "auto"
    checkpoint_minutes: float = 5.0
    checkpoint_every_steps: int | None = None
    max_minutes: float | None = None
    plan_minutes: float | None = None
    init_weights: str | None = None
    progress: bool | None = None
    model_overrides: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.validate()

    def validate(self) -> None:
        """Raise :class:`TranspathError` naming the first bad field."""
        if self.mode not in MODES:
            raise TranspathError(f"train config: --mode must be one of {MODES}, got {self.mode!r}")
        if self.preset not in PRESETS:
            raise TranspathError(
                f"train config: --preset must be one of {PRESETS}, got {self.preset!r}"
            )
        positive_ints = {"epochs": self.epochs, "batch_size": self.batch_size}
        for name, v in positive_ints.items():
            if not isinstance(v, int) or v < 1:
                raise TranspathError(f"train config: {name} must be an integer >= 1, got {v!r}")
        for name in ("samples_per_epoch", "val_samples", "checkpoint_every_steps", "threads"):
            v = getattr(self, name)
            if v is not None and (not isinstance(v, int) or v < 1):
                raise TranspathError(f"train config: {name} must be an integer >= 1, got {v!r}")
        if self.workers is not None and (not isinstance(self.workers, int) or self.workers < 0):
            raise TranspathError(f"train config: workers must be >= 0, got {self.workers!r}")
        if not (self.max_lr > 0 and math.isfinite(self.max_lr)):
            raise TranspathError(f"train config: max_lr must be > 0, got {self.max_lr!r}")
        if not self.weight_decay >= 0:
            raise TranspathError(f"train config: weight_decay must be >= 0, got {self.weight_decay}")
        if not 0 < self.pct_start < 1:
            raise TranspathError(f"train config: pct_start must be in (0, 1), got {self.pct_start}")
        if self.ppm_floor is not None and not 0.0 <= self.ppm_floor < 1.0:
            raise TranspathError(f"train config: ppm_floor must be in [0, 1), got {self.ppm_floor}")
        if not self.positive_weight > 0:
            raise TranspathError(
                f"train config: positive_weight must be > 0, got {self.positive_weight}"
            )
        if self.precision not in PRECISIONS:
            raise TranspathError(
                f"train config: precision must be one of {PRECISIONS}, got {self.precision!r}"
            )
        if not self.checkpoint_minutes > 0:
            raise TranspathError(
                f"train config: checkpoint_minutes must be > 0, got {self.checkpoint_minutes}"
            )
        if self.max_minutes is not None and not self.max_minutes > 0:
            raise TranspathError(f"train config: max_minutes must be > 0, got {self.max_minutes}")
        if self.plan_minutes is not None and not self.plan_minutes > 0:
            raise TranspathError(
                f"train config: plan_minutes must be > 0, got {self.plan_minutes}")
        if not isinstance(self.model_overrides, dict):
            raise TranspathError("train config: model_overrides must be a dict")
        self.head_weights = tuple(float(v) for v in self.head_weights)  # type: ignore[assignment]
        self.extra_train_data = tuple(str(v) for v in self.extra_train_data)
        if len(self.head_weights) != 3 or not all(v >= 0 for v in self.head_weights) \
                or not any(self.head_weights):
            raise TranspathError("train config: head_weights must be 3 numbers >= 0 (ppm, cf, "
                                 f"h), not all 0; got {self.head_weights}")
        if self.grad_clip is not None and not self.grad_clip > 0:
            raise TranspathError(f"train config: grad_clip must be > 0, got {self.grad_clip}")

    def model_config(self) -> ModelConfig:
        """The network configuration: preset ``preset`` for ``mode`` plus overrides."""
        return ModelConfig.preset(self.preset, self.mode, **self.model_overrides)

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-able dict."""
        d = asdict(self)
        d["model_overrides"] = json.loads(json.dumps(self.model_overrides))
        d["head_weights"] = list(self.head_weights)
        d["extra_train_data"] = list(self.extra_train_data)
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> TrainConfig:
        """Inverse of :meth:`to_dict`; unknown keys raise :class:`TranspathError`."""
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(d) - known)
        if unknown:
            raise TranspathError(f"train config: unknown keys {unknown}")
        return cls(**d)


# -----------------------------------------------------------------------------
# Data order


def _mix_seed(*parts: int) -> int:
    """A 63-bit seed derived from integers (numpy SeedSequence)."""
    return int(np.random.SeedSequence([int(p) & 0xFFFFFFFFFFFF for p in parts])
               .generate_state(2, dtype=np.uint32).view(np.uint64)[0] >> np.uint64(1))


class EpochSampler(Sampler[int]):
    """Deterministic, resumable order of training items.

    Epoch ``e`` visits ``samples_per_epoch`` items (rounded down to whole batches
    over all ranks): chained permutations of ``range(n_items)`` drawn from
    ``(seed, e)``; rank ``r`` of ``world_size`` takes every ``world_size``-th item.

    Resuming mid-epoch: ``position_fn()`` returns the number of optimiser steps done
    so far (Lightning's ``global_step``, restored from the checkpoint); the sampler
    skips the batches of the current epoch already trained on. The position is taken
    from the trainer rather than counted here because DataLoader workers and
    Lightning's prefetching draw indices ahead of the batches actually trained on.
    """

    def __init__(
        self,
        n_items: int,
        samples_per_epoch: int,
        batch_size: int,
        seed: int,
        rank: int = 0,
        world_size: int = 1,
        position_fn: Callable[[], int] | None = None,
    ):
        if n_items < 1:
            raise TranspathError("training split is empty")
        self.n_items = int(n_items)
        self.batch_size = int(batch_size)
        self.seed = int(seed)
        self.rank, self.world_size = int(rank), int(world_size)
        self.batches_per_epoch = int(samples_per_epoch) // (self.batch_size * self.world_size)
        if self.batches_per_epoch < 1:
            raise TranspathError(
                f"samples per epoch ({samples_per_epoch}) is smaller than one batch "
                f"({self.batch_size} x {self.world_size} device(s)); lower --batch-size"
            )
        self.epoch = 0
        self.position_fn = position_fn

    @property
    def total_per_epoch(self) -> int:
        """Items per epoch over all ranks."""
        return self.batches_per_epoch * self.batch_size * self.world_size

    def set_epoch(self, epoch: int) -> None:
        """Select the epoch whose order the next ``iter()`` yields (called by Lightning)."""
        self.epoch = int(epoch)

    def epoch_order(self, epoch: int) -> np.ndarray:
        """All items of ``epoch`` (all ranks), int64 array of length ``total_per_epoch``."""
        rng = np.random.default_rng(_mix_seed(self.seed, epoch, 0x5A3E))
        reps = -(-self.total_per_epoch // self.n_items)
        order = np.concatenate([rng.permutation(self.n_items) for _ in range(reps)])
        return order[: self.total_per_epoch]

    def skip_batches(self) -> int:
        """Batches of the current epoch already trained on (0 unless resuming mid-epoch)."""
        if self.position_fn is None:
            return 0
        done = int(self.position_fn()) - self.epoch * self.batches_per_epoch
        return min(max(done, 0), self.batches_per_epoch)

    def __len__(self) -> int:
        return self.batches_per_epoch * self.batch_size

    def __iter__(self) -> Iterator[int]:
        order = self.epoch_order(self.epoch)[self.rank :: self.world_size]
        start = self.skip_batches() * self.batch_size
        return iter(order[start:].tolist())

    def state_dict(self) -> dict[str, int]:
        """What identifies the order (checked on resume) and the current epoch."""
        return {"n_items": self.n_items, "batch_size": self.batch_size, "seed": self.seed,
                "world_size": self.world_size, "batches_per_epoch": self.batches_per_epoch,
                "epoch": self.epoch}

    def load_state_dict(self, state: dict[str, int]) -> None:
        """Check that the resumed run has the same data order; restore the epoch."""
        for key in ("n_items", "batch_size", "seed", "world_size", "batches_per_epoch"):
            if key in state and int(state[key]) != getattr(self, key):
                raise TranspathError(
                    f"cannot resume: the checkpoint was made with {key}={state[key]}, this run "
                    f"has {key}={getattr(self, key)} (same data, batch size and devices needed)"
                )
        self.epoch = int(state.get("epoch", self.epoch))


class ResumableLoader(DataLoader):
    """A DataLoader whose :class:`EpochSampler` state is saved in Lightning checkpoints.

    Lightning stores ``state_dict()`` of a training loader that has one and calls
    ``load_state_dict()`` on resume; the position itself comes from ``global_step``
    (see :class:`EpochSampler`).
    """

    def state_dict(self) -> dict[str, int]:
        return self.sampler.state_dict()  # type: ignore[attr-defined]

    def load_state_dict(self, state: dict[str, int]) -> None:
        self.sampler.load_state_dict(state)  # type: ignore[attr-defined]


def _worker_init(_: int) -> None:
    """DataLoader worker: one thread each, so workers + trainer do not oversubscribe."""
    torch.set_num_threads(1)
    with contextlib.suppress(Exception):
        import numba

        numba.set_num_threads(1)


def _fixed_subset(ds: Dataset, n: int | None, seed: int) -> Dataset:
    """At most ``n`` items of ``ds``, a fixed random choice (sorted), for validation."""
    size = len(ds)  # type: ignore[arg-type]
    if n is None or size <= n:
        return ds
    idx = np.sort(np.random.default_rng(_mix_seed(seed, 0xA11)).choice(size, n, replace=False))
    return Subset(ds, idx.tolist())


def _open_split(data_dir: Path, split: str, mode: str, min_hardness: float | None = None,
                ppm_floor: float | None = None) -> Dataset:
    """``TorchTaskDataset(data_dir, split, mode)`` with a clear error for a bad folder."""
    from transpath.data import TorchTaskDataset

    kw: dict[str, Any] = {}
    if min_hardness is not None:
        kw["min_hardness"] = min_hardness
    if ppm_floor is not None:
        kw["ppm_floor"] = ppm_floor
    return TorchTaskDataset(data_dir, split, mode, **kw)


class TaskDataModule(pl.LightningDataModule):
    """Training and validation loaders over a dataset folder, or over given datasets.

    Validation has one or two loaders: all val tasks (a fixed subset of at most
    ``val_samples``) and, when available, the hard ones (hardness >=
    ``hard_min_hardness``), the paper's ablation metric.
    """

    def __init__(
        self,
        config: TrainConfig,
        data_dir: str | os.PathLike[str] | None = None,
        *,
        train_dataset: Dataset | None = None,
        val_dataset: Dataset | None = None,
        val_hard_dataset: Dataset | None = None,
    ):
        super().__init__()
        self.config = config
        self.data_dir = Path(data_dir) if data_dir is not None else None
        self.train_ds = train_dataset
        self.val_ds = val_dataset
        self.val_hard_ds = val_hard_dataset
        if self.data_dir is None and self.train_ds is None:
            raise TranspathError("training needs a dataset folder (--data) or a train_dataset")
        if self.data_dir is not None:
            check_data_dir(self.data_dir)
            pf = config.ppm_floor
            self.train_ds = _open_split(self.data_dir, "train", config.mode,
                                        min_hardness=config.train_min_hardness, ppm_floor=pf)
            if config.extra_train_data:
                from torch.utils.data import ConcatDataset

                parts = [self.train_ds]
                for extra in config.extra_train_data:
                    check_data_dir(Path(extra))
                    parts.append(_open_split(Path(extra), "train", config.mode,
                                             min_hardness=config.train_min_hardness,
                                             ppm_floor=pf))
                self.train_ds = ConcatDataset(parts)
            self.val_ds = _open_split(self.data_dir, "val", config.mode, ppm_floor=pf)
            try:
                self.val_hard_ds = _open_split(
                    self.data_dir, "val", config.mode, min_hardness=config.hard_min_hardness,
                    ppm_floor=pf)
            except TypeError:  # a TorchTaskDataset without a min_hardness filter
                self.val_hard_ds = None
            if self.val_hard_ds is not None and len(self.val_hard_ds) == 0:  # type: ignore[arg-type]
                self.val_hard_ds = None
        assert self.train_ds is not None
        if self.val_ds is None or len(self.val_ds) == 0:  # type: ignore[arg-type]
            raise TranspathError("training needs a non-empty validation split")
        self.n_train = len(self.train_ds)  # type: ignore[arg-type]
        if self.n_train == 0:
            raise TranspathError("the training split has no tasks")
        self.sampler: EpochSampler | None = None

    @property
    def workers(self) -> int:
        """DataLoader workers: the configured number, else automatic.

        Automatic: on a GPU, ``min(8, cores - 1)``; on a CPU, 0 up to 4 cores (the
        ground truth costs 0.05 ms (ppm) to 0.35 ms (cf, h: one Dijkstra) per sample,
        a few percent of a CPU training step, and a worker would compete with the
        trainer's threads), else ``min(4, cores // 4)``.
        """
        cuda = self.trainer is not None and self.trainer.strategy.root_device.type == "cuda"
        return self.auto_workers(self.config.workers, cuda)

    @staticmethod
    def auto_workers(workers: int | None, cuda: bool) -> int:
        """``workers`` if given, else the automatic choice (see :attr:`workers`)."""
        if workers is not None:
            return workers
        cores = os.cpu_count() or 1
        if cuda:
            return max(0, min(8, cores - 1))
        return 0 if cores <= 4 else min(4, cores // 4)

    def _loader_kwargs(self) -> dict[str, Any]:
        k = self.workers
        cuda = self.trainer is not None and self.trainer.strategy.root_device.type == "cuda"
        kw: dict[str, Any] = dict(num_workers=k, pin_memory=cuda)
        if k > 0:
            kw.update(worker_init_fn=_worker_init, persistent_workers=True, prefetch_factor=4)
        return kw

    def batches_per_epoch(self, world_size: int = 1) -> int:
        """Optimiser steps per epoch with ``world_size`` devices."""
        spe = self.config.samples_per_epoch or self.n_train
        return max(spe // (self.config.batch_size * world_size), 0)

    def train_dataloader(self) -> DataLoader:
        cfg, tr = self.config, self.trainer
        rank = tr.global_rank if tr is not None else 0
        world = tr.world_size if tr is not None else 1
        spe = cfg.samples_per_epoch or self.n_train
        self.sampler = EpochSampler(
            self.n_train, spe, cfg.batch_size, cfg.seed, rank, world,
            position_fn=(lambda: tr.global_step) if tr is not None else None,
        )
        if tr is not None:  # iter() may run before Lightning's set_epoch (workers prefetch)
            self.sampler.set_epoch(tr.fit_loop.epoch_progress.current.processed)
        return ResumableLoader(
            self.train_ds, batch_size=cfg.batch_size, sampler=self.sampler, drop_last=True,
            generator=torch.Generator().manual_seed(cfg.seed), **self._loader_kwargs(),
        )

    def val_dataloader(self) -> list[DataLoader]:
        cfg = self.config
        out = []
        for ds in (self.val_ds, self.val_hard_ds):
            if ds is None or len(ds) == 0:  # type: ignore[arg-type]
                continue
            ds = _fixed_subset(ds, cfg.val_samples, cfg.seed)
            kw = self._loader_kwargs()
            kw.pop("persistent_workers", None)
            kw.pop("prefetch_factor", None)
            kw.pop("worker_init_fn", None)
            kw["num_workers"] = 0
            out.append(DataLoader(ds, batch_size=cfg.batch_size, shuffle=False, **kw))
        return out

    @property
    def val_names(self) -> list[str]:
        """Metric prefixes of the validation loaders, in order."""
        names = []
        if self.val_ds is not None and len(self.val_ds) > 0:  # type: ignore[arg-type]
            names.append("val")
        if self.val_hard_ds is not None and len(self.val_hard_ds) > 0:  # type: ignore[arg-type]
            names.append("val_hard")
        return names


def check_data_dir(data_dir: Path) -> None:
    """Raise a clear error unless ``data_dir`` looks like a built dataset folder."""
    if not data_dir.exists():
        raise FileNotFoundError(f"--data {data_dir}: no such folder (build one with "
                                "`transpath data build`)")
    if not data_dir.is_dir():
        raise TranspathError(f"--data {data_dir}: not a folder")
    if not (data_dir / "manifest.json").is_file():
        raise TranspathError(f"--data {data_dir}: no manifest.json (not a complete dataset; "
                             "build it with `transpath data build`)")


# -----------------------------------------------------------------------------
# The LightningModule


def _resolve_precision(config: TrainConfig, accelerator: str) -> str:
    if config.precision != "auto":
        return config.precision
    if accelerator == "cuda":
        return "bf16-mixed" if torch.cuda.is_bf16_supported() else "16-mixed"
    try:
        native_bf16 = bool(torch.cpu._is_avx512_bf16_supported()) or bool(
            getattr(torch.cpu, "_is_amx_tile_supported", lambda: False)()
        )
    except Exception:
        native_bf16 = False
    return "bf16-mixed" if native_bf16 else "32-true"


class TransPathModule(pl.LightningModule):
    """Wraps :class:`TransPathNet` with the loss, optimiser, schedule and bookkeeping.

    Batches are ``(x, y)``: x float32 (B, 2, H, W) (channel 0: 1.0 = blocked), y float32
    (B, 1, H, W) in [0, 1]. Keeps a training clock (wall and CPU seconds, summed over
    resumed sessions) that is saved in checkpoints.
    """

    def __init__(self, config: TrainConfig, model_config: ModelConfig | None = None,
                 channels_last: bool | None = None):
        super().__init__()
        self.config = config
        self.model_config = model_config or config.model_config()
        self.model = TransPathNet(self.model_config)
        self.channels_last = bool(config.channels_last if channels_last is None else channels_last)
        self.val_names: list[str] = ["val", "val_hard"]
        self._wall_before = 0.0
        self._cpu_before = 0.0
        self._t0: float | None = None
        self._c0 = 0.0
        self._sps: float | None = None
        self._t_last: float | None = None
        self._compiled: Any = None

    # --- clock -----------------------------------------------------------------
    def wall_seconds(self) -> float:
        """Training wall time so far, over all sessions of this run."""
        now = 0.0 if self._t0 is None else time.perf_counter() - self._t0
        return self._wall_before + now

    def cpu_seconds(self) -> float:
        """CPU time of the training process so far (all its threads; not worker processes)."""
        now = 0.0 if self._t0 is None else time.process_time() - self._c0
        return self._cpu_before + now

    def samples_seen(self) -> int:
        """Training samples consumed so far (all devices)."""
        world = self.trainer.world_size if self._trainer is not None else 1
        return int(self.global_step) * self.config.batch_size * world

    def on_fit_start(self) -> None:
        self._t0, self._c0 = time.perf_counter(), time.process_time()
        if self.channels_last:
            self.model.to(memory_format=torch.channels_last)
        if self.config.compile and self._compiled is None:
            # kept out of the module tree (object.__setattr__): the state dict stays the model's
            object.__setattr__(self, "_compiled", torch.compile(self.model))

    def on_save_checkpoint(self, checkpoint: dict[str, Any]) -> None:
        checkpoint["transpath"] = {
            "train_config": self.config.to_dict(),
            "model_config": self.model_config.to_dict(),
            "wall_seconds": self.wall_seconds(),
            "cpu_seconds": self.cpu_seconds(),
            "samples_seen": self.samples_seen(),
        }

    def on_load_checkpoint(self, checkpoint: dict[str, Any]) -> None:
        info = checkpoint.get("transpath", {})
        self._wall_before = float(info.get("wall_seconds", 0.0))
        self._cpu_before = float(info.get("cpu_seconds", 0.0))

    # --- steps -----------------------------------------------------------------
    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if self.channels_last:
            x = x.contiguous(memory_format=torch.channels_last)
        return (self.model if self._compiled is None else self._compiled)(x)

    def head_errors(self, pred: torch.Tensor, y: torch.Tensor) -> torch.Tensor:
        """Per-cell loss terms (B, C, H, W): L2 for ppm and cf, L1 for h (L2 for the
        ``multi`` h head, a residual scaled like cf, see :func:`transpath.model.residual_scale`).

        The PPM channel's cells with y > 0 are weighted by ``positive_weight``.
        """
        pred = pred.float()
        errs = []
        for k, head in enumerate(heads(self.config.mode)):
            d = pred[:, k:k + 1] - y[:, k:k + 1]
            e = d.abs() if head == "h" and self.config.mode == "h" else d.square()
            if head == "ppm" and self.config.positive_weight != 1.0:
                e = e * torch.where(y[:, k:k + 1] > 0, self.config.positive_weight, 1.0)
            errs.append(e)
        return torch.cat(errs, dim=1)

    def loss(self, pred: torch.Tensor, y: torch.Tensor, x: torch.Tensor | None = None
             ) -> torch.Tensor:
        """The training loss: mean per-cell error (over free cells with ``mask_blocked``,
        which needs the input ``x``), heads summed with ``head_weights`` for ``multi``."""
        err = self.head_errors(pred, y)
        if self.config.mask_blocked and x is not None:
            free = (x[:, 0:1] < 0.5).float()
            per_head = (err * free).sum(dim=(0, 2, 3)) / free.sum().clamp_min(1.0)
        else:
            per_head = err.mean(dim=(0, 2, 3))
        names = heads(self.config.mode)
        if len(names) == 1:
            return per_head[0]
        w = torch.tensor([self.config.head_weights[HEADS.index(h)] for h in names],
                         dtype=per_head.dtype, device=per_head.device)
        return (per_head * w).sum()

    def on_train_batch_start(self, batch: Any, batch_idx: int) -> None:
        # dropout masks depend on (seed, step, rank) only -> exact resume
        torch.manual_seed(_mix_seed(self.config.seed, self.global_step, self.global_rank))

    def training_step(self, batch: tuple[torch.Tensor, torch.Tensor], batch_idx: int) -> torch.Tensor:
        x, y = batch
        loss = self.loss(self(x), y, x)
        self.log("train_loss", loss, prog_bar=True, on_step=True, on_epoch=False,
                 batch_size=x.shape[0])
        return loss

    def on_train_batch_end(self, outputs: Any, batch: Any, batch_idx: int) -> None:
        now = time.perf_counter()
        if self._t_last is not None:
            sps = self.config.batch_size * self.trainer.world_size / max(now - self._t_last, 1e-9)
            self._sps = sps if self._sps is None else 0.9 * self._sps + 0.1 * sps
            self.log("samples_per_s", self._sps, prog_bar=True, on_step=True, on_epoch=False,
                     logger=False)
        self._t_last = now

    def validation_step(
        self, batch: tuple[torch.Tensor, torch.Tensor], batch_idx: int, dataloader_idx: int = 0
    ) -> None:
        x, y = batch
        pred = self(x).float()
        name = self.val_names[dataloader_idx] if dataloader_idx < len(self.val_names) else (
            f"val{dataloader_idx}")
        n = x.shape[0]
        log = dict(on_step=False, on_epoch=True, batch_size=n, add_dataloader_idx=False,
                   sync_dist=True)
        self.log(f"{name}_loss", self.loss(pred, y, x), prog_bar=(name == "val"), **log)
        self.log(f"{name}_mse", (pred - y).square().mean(), **log)
        self.log(f"{name}_mae", (pred - y).abs().mean(), **log)
        if len(heads(self.config.mode)) > 1:
            # per head, over free cells (what the planners read; blocked cells may be
            # anything with mask_blocked)
            free = x[:, 0] < 0.5
            for k, head in enumerate(heads(self.config.mode)):
                d = (pred[:, k] - y[:, k])[free]
                self.log(f"{name}_{head}_mse", d.square().mean(), **log)
                self.log(f"{name}_{head}_mae", d.abs().mean(), **log)

    def on_validation_epoch_end(self) -> None:
        if self.trainer.sanity_checking:
            return
        log = dict(on_step=False, on_epoch=True, add_dataloader_idx=False, rank_zero_only=True)
        self.log("samples_seen", float(self.samples_seen()), **log)
        self.log("wall_minutes", self.wall_seconds() / 60.0, **log)
        self.log("cpu_minutes", self.cpu_seconds() / 60.0, **log)

    def on_validation_model_eval(self) -> None:
        super().on_validation_model_eval()
        self._t_last = None  # validation time is not training throughput

    def configure_optimizers(self) -> Any:
        cfg = self.config
        opt = torch.optim.Adam(self.model.parameters(), lr=cfg.max_lr, weight_decay=cfg.weight_decay)
        # not trainer.estimated_stepping_batches: it would build (and with workers,
        # start) the training iterator before a checkpoint's position is restored
        dm = self.trainer.datamodule
        total = self.config.epochs * (
            dm.batches_per_epoch(self.trainer.world_size) if isinstance(dm, TaskDataModule)
            else int(self.trainer.estimated_stepping_batches) // self.config.epochs
        )
        sched = torch.optim.lr_scheduler.OneCycleLR(
            opt, max_lr=cfg.max_lr, total_steps=max(total, 2), pct_start=cfg.pct_start
        )
        return {"optimizer": opt, "lr_scheduler": {"scheduler": sched, "interval": "step"}}


# -----------------------------------------------------------------------------
# Checkpointing, time limit, progress


def _fsync_file(path: Path) -> None:
    with contextlib.suppress(OSError), open(path, "rb") as f:
        os.fsync(f.fileno())


class RunCheckpoint(pl.Callback):
    """Writes ``last.ckpt`` (temp + rename) + a weights snapshot; enforces the time limit.

    Saves after every ``every_steps`` steps (if set), every ``every_minutes`` of wall
    time, after each epoch's validation, and -- then training stops -- when
    ``max_minutes`` (this session) runs out, on SIGTERM, or on a first Ctrl-C (a second
    one aborts at once). Writes ``val_metrics.json`` after each validation.
    ``kill_after_step`` (tests only): SIGKILL this process right after the checkpoint
    saved at that step, as a crash would.
    """

    def __init__(
        self,
        run_dir: Path,
        every_minutes: float = 5.0,
        every_steps: int | None = None,
        max_minutes: float | None = None,
        kill_after_step: int | None = None,
    ):
        self.run_dir = Path(run_dir)
        self.every_s = every_minutes * 60.0
        self.every_steps = every_steps
        self.max_s = None if max_minutes is None else max_minutes * 60.0
        self.kill_after_step = kill_after_step
        self.stop_reason: str | None = None  # 'time' | 'signal'
        self._interrupted = False
        self._old_sigint: Any = None
        self._session_t0 = time.perf_counter()
        self._last_save = self._session_t0
        self.val_metrics: dict[str, float] = {}
        self.val_step = -1
        self.last_saved_step = -1

    @property
    def ckpt_path(self) -> Path:
        return self.run_dir / "checkpoints" / CHECKPOINT_NAME

    def state_dict(self) -> dict[str, Any]:
        return {"val_metrics": dict(self.val_metrics), "val_step": self.val_step}

    def load_state_dict(self, state_dict: dict[str, Any]) -> None:
        self.val_metrics = {k: float(v) for k, v in state_dict.get("val_metrics", {}).items()}
        self.val_step = int(state_dict.get("val_step", -1))

    @property
    def stopped_on_time(self) -> bool:
        return self.stop_reason == "time"

    def _on_sigint(self, signum: int, frame: Any) -> None:
        if self._interrupted:  # second Ctrl-C: abort now
            signal.signal(signal.SIGINT, self._old_sigint or signal.default_int_handler)
            raise KeyboardInterrupt
        self._interrupted = True
        print("\n[train] Ctrl-C: stopping after this batch with a checkpoint "
              "(press Ctrl-C again to abort at once)", file=sys.stderr, flush=True)

    def on_fit_start(self, trainer: pl.Trainer, pl_module: pl.LightningModule) -> None:
        self._session_t0 = self._last_save = time.perf_counter()
        if threading.current_thread() is threading.main_thread():
            self._old_sigint = signal.signal(signal.SIGINT, self._on_sigint)

    def teardown(self, trainer: pl.Trainer, pl_module: pl.LightningModule, stage: str) -> None:
        if self._old_sigint is not None and \
                threading.current_thread() is threading.main_thread():
            signal.signal(signal.SIGINT, self._old_sigint)
            self._old_sigint = None

    def save(self, trainer: pl.Trainer, pl_module: pl.LightningModule) -> None:
        """Write the checkpoint atomically, then the weights snapshot (rank 0 writes)."""
        final = self.ckpt_path
        tmp = final.with_name(final.name + ".tmp")
        if trainer.is_global_zero:
            final.parent.mkdir(parents=True, exist_ok=True)
        trainer.save_checkpoint(tmp, weights_only=False)  # collective; only rank 0 writes
        if trainer.is_global_zero:
            _fsync_file(tmp)
            os.replace(tmp, final)
            assert isinstance(pl_module, TransPathModule)
            _write_snapshot(self.run_dir, pl_module, trainer.global_step, self.val_metrics)
        trainer.strategy.barrier("transpath_checkpoint")
        self._last_save = time.perf_counter()
        self.last_saved_step = trainer.global_step
        if self.kill_after_step is not None and trainer.global_step >= self.kill_after_step:
            os.kill(os.getpid(), signal.SIGKILL)

    @staticmethod
    def _at_epoch_end(trainer: pl.Trainer) -> bool:
        n = trainer.num_training_batches
        return trainer.global_step > 0 and isinstance(n, int) and trainer.global_step % n == 0

    def on_train_batch_end(self, trainer: pl.Trainer, pl_module: pl.LightningModule,
                           outputs: Any, batch: Any, batch_idx: int) -> None:
        now = time.perf_counter()
        step = trainer.global_step
        out_of_time = self.max_s is not None and now - self._session_t0 >= self.max_s
        signalled = self._interrupted or trainer.received_sigterm
        due = (now - self._last_save >= self.every_s) or (
            self.every_steps is not None and step % self.every_steps == 0)
        flags = trainer.strategy.broadcast((bool(out_of_time), bool(signalled), bool(due)), src=0)
        out_of_time, signalled, due = flags
        stop = out_of_time or signalled
        if stop and self.stop_reason is None:
            self.stop_reason = "time" if out_of_time else "signal"
            trainer.should_stop = True
        # The last batch of an epoch is checkpointed after the validation that follows
        # it (Lightning's well-trodden resume point), never in between.
        if (due or stop) and not self._at_epoch_end(trainer):
            self.save(trainer, pl_module)

    def on_validation_end(self, trainer: pl.Trainer, pl_module: pl.LightningModule) -> None:
        if trainer.sanity_checking:
            return
        metrics = {k: float(v) for k, v in trainer.callback_metrics.items()
                   if k.startswith("val") and torch.as_tensor(v).numel() == 1}
        self.val_metrics, self.val_step = metrics, trainer.global_step
        if trainer.is_global_zero:
            assert isinstance(pl_module, TransPathModule)
            record = {
                "global_step": trainer.global_step,
                "epoch": trainer.current_epoch,
                "samples_seen": pl_module.samples_seen(),
                "wall_minutes": pl_module.wall_seconds() / 60.0,
                "cpu_minutes": pl_module.cpu_seconds() / 60.0,
                "metrics": metrics,
            }
            atomic_write_text(self.run_dir / VAL_METRICS_NAME,
                              json.dumps(record, indent=1, sort_keys=True) + "\n")
            # the learning curve over all sessions (after a crash a step may repeat:
            # readers keep the last line of each global_step)
            with open(self.run_dir / VAL_HISTORY_NAME, "a") as f:
                f.write(json.dumps(record, sort_keys=True) + "\n")
        # a validation run after a mid-epoch time-limit stop is not an epoch end: the
        # checkpoint was already written at the last batch
        if self._at_epoch_end(trainer):
            self.save(trainer, pl_module)


class LineProgress(pl.Callback):
    """Plain progress lines (for logs / non-interactive runs) every ``every_s`` seconds."""

    def __init__(self, every_s: float = 30.0, stream: Any = None):
        self.every_s = every_s
        self.stream = stream or sys.stderr
        self._t = 0.0
        self._t0 = 0.0
        self._s0 = 0

    def on_train_start(self, trainer: pl.Trainer, pl_module: pl.LightningModule) -> None:
        self._t = self._t0 = time.perf_counter()
        self._s0 = trainer.global_step

    def on_train_batch_end(self, trainer: pl.Trainer, pl_module: pl.LightningModule,
                           outputs: Any, batch: Any, batch_idx: int) -> None:
        now = time.perf_counter()
        if now - self._t < self.every_s or not trainer.is_global_zero:
            return
        self._t = now
        steps = trainer.global_step - self._s0
        rate = steps / max(now - self._t0, 1e-9)
        total = trainer.estimated_stepping_batches
        eta = (total - trainer.global_step) / rate if rate > 0 else float("nan")
        bs = pl_module.config.batch_size * trainer.world_size  # type: ignore[attr-defined]
        loss = trainer.callback_metrics.get("train_loss")
        val = trainer.callback_metrics.get("val_loss")
        print(f"[train] epoch {trainer.current_epoch} step {trainer.global_step}/{total} "
              f"samples {trainer.global_step * bs} {rate * bs:.1f} samples/s "
              f"loss {float(loss) if loss is not None else float('nan'):.5f} "
              f"val_loss {float(val) if val is not None else float('nan'):.5f} "
              f"eta {eta / 60:.1f} min", file=self.stream, flush=True)


# -----------------------------------------------------------------------------
# Snapshots, run folder, export


def _grid_rules_and_hash(data_dir: str | None) -> dict[str, str]:
    """Metadata about the training data: manifest sha256 and corner-cutting rule."""
    if not data_dir:
        return {}
    manifest = Path(data_dir) / "manifest.json"
    if not manifest.is_file():
        return {}
    raw = manifest.read_bytes()
    out = {"data_manifest_sha256": hashlib.sha256(raw).hexdigest()}
    with contextlib.suppress(Exception):
        m = json.loads(raw)
        cc = _find_key(m, "corner_cutting")
        if cc is not None:
            out["corner_cutting"] = json.dumps(bool(cc))
        src = _find_key(m, "source")
        if isinstance(src, str):
            out["data_source"] = src
    return out


def _find_key(obj: Any, key: str) -> Any:
    """First value stored under ``key`` anywhere in nested dicts (breadth first)."""
    queue = [obj]
    while queue:
        o = queue.pop(0)
        if isinstance(o, dict):
            if key in o:
                return o[key]
            queue.extend(o.values())
    return None


def _run_metadata(module: TransPathModule, step: int, val_metrics: dict[str, float],
                  data_dir: str | None) -> dict[str, str]:
    md = {
        "source": "transpath train",
        "train_config": json.dumps(module.config.to_dict(), sort_keys=True),
        "global_step": str(int(step)),
        "samples_seen": str(int(step) * module.config.batch_size *
                            (module.trainer.world_size if module._trainer is not None else 1)),
        "wall_time_s": f"{module.wall_seconds():.1f}",
        "val_metrics": json.dumps(val_metrics, sort_keys=True),
    }
    md.update(_grid_rules_and_hash(data_dir))
    return md


def _write_snapshot(run_dir: Path, module: TransPathModule, step: int,
                    val_metrics: dict[str, float]) -> Path | None:
    """``RUN_DIR/snapshots/step_XXXXXXXX.safetensors`` (fp32) for learning curves."""
    try:
        from transpath.weights import save_weights
    except ImportError:  # pragma: no cover - weights I/O not installed
        warnings.warn("transpath.weights missing: no weights snapshot written", stacklevel=2)
        return None
    path = run_dir / "snapshots" / f"step_{int(step):08d}.safetensors"
    path.parent.mkdir(parents=True, exist_ok=True)
    data_dir = _read_run_info(run_dir).get("data_dir")
    save_weights(path, module.model, module.model_config, dtype="fp32",
                 extra_metadata=_run_metadata(module, step, val_metrics, data_dir))
    return path


def _read_run_info(run_dir: Path) -> dict[str, Any]:
    p = run_dir / TRAIN_CONFIG_NAME
    if not p.is_file():
        return {}
    try:
        return json.loads(p.read_text())
    except (OSError, json.JSONDecodeError):
        return {}


def _prepare_run_dir(run_dir: Path, config: TrainConfig, data_dir: str | None,
                     resume: bool) -> TrainConfig:
    """Create/check the run folder; returns the config to use (the saved one on resume)."""
    ckpt = run_dir / "checkpoints" / CHECKPOINT_NAME
    info_path = run_dir / TRAIN_CONFIG_NAME
    if resume:
        if not ckpt.is_file():
            raise FileNotFoundError(f"--resume: no checkpoint {ckpt} (nothing to resume; "
                                    "start without --resume)")
        info = _read_run_info(run_dir)
        if "train_config" not in info:
            raise TranspathError(f"--resume: {info_path} is missing or unreadable")
        saved = TrainConfig.from_dict(info["train_config"])
        sd, cd = saved.to_dict(), config.to_dict()
        if saved.plan_minutes is not None and saved.plan_minutes == config.plan_minutes:
            for k in ("epochs", "samples_per_epoch"):  # chosen by the plan
                cd[k] = sd[k]
        diffs = [k for k in sd if k not in RUNTIME_FIELDS and sd[k] != cd[k]]
        if diffs:
            raise TranspathError(
                f"--resume: {', '.join(diffs)} differ(s) from the run in {run_dir} "
                f"(saved: {', '.join(f'{d}={getattr(saved, d)!r}' for d in diffs)}); only "
                f"{', '.join(sorted(RUNTIME_FIELDS))} may change on resume"
            )
        for name in RUNTIME_FIELDS:
            setattr(saved, name, getattr(config, name))
        saved_data = info.get("data_dir")
        if data_dir is not None and saved_data is not None and \
                Path(data_dir).resolve() != Path(saved_data).resolve():
            warnings.warn(f"resuming with --data {data_dir}, the run used {saved_data}",
                          stacklevel=2)
        return saved
    if ckpt.exists():
        raise TranspathError(f"--out {run_dir} already holds a run ({ckpt}); pass --resume to "
                             "continue it or choose another folder")
    run_dir.mkdir(parents=True, exist_ok=True)
    return config


def _write_run_info(run_dir: Path, config: TrainConfig, data_dir: str | None,
                    extra: dict[str, Any] | None = None) -> None:
    info = {"train_config": config.to_dict(), "model_config": config.model_config().to_dict(),
            "data_dir": str(Path(data_dir).resolve()) if data_dir is not None else None,
            **(extra or {})}
    atomic_write_text(run_dir / TRAIN_CONFIG_NAME, json.dumps(info, indent=1, sort_keys=True)
                      + "\n")


def _init_training_hours(path: str) -> tuple[float | None, float | None]:
    """``(training_hours, training_cpu_hours)`` recorded in an ``--init`` weights file
    (None where unknown: the official weights, or a file without the metadata)."""
    if path == "official":
        return None, None
    try:
        from safetensors import safe_open

        with safe_open(path, framework="pt") as f:
            meta = f.metadata() or {}
        h = float(meta["training_hours"])
    except Exception:  # noqa: BLE001 - missing file or key: unknown, said so in the metadata
        return None, None
    try:
        cpu = float(meta.get("training_cpu_hours", "nan"))
    except ValueError:
        cpu = None
    return h, (cpu if cpu == cpu else None)


def _load_init_weights(module: TransPathModule, path: str) -> None:
    """Copy weights from a .safetensors file (``'official'``: the official port)."""
    from transpath.weights import load_weights

    if path == "official":
        from transpath.official import official_weights_path

        p = official_weights_path(module.config.mode)
        if not p.is_file():
            raise FileNotFoundError(f"--init official: {p} is missing; run "
                                    "`transpath weights fetch-official` first")
        path = str(p)
    model, _ = load_weights(path)
    # A warm start may come from another mode (e.g. h from cf: same inputs, same shapes);
    # everything else about the architecture must match.
    theirs = {k: v for k, v in model.config.to_dict().items() if k != "mode"}
    ours = {k: v for k, v in module.model_config.to_dict().items() if k != "mode"}
    if theirs != ours:
        raise TranspathError(
            f"--init {path}: its architecture ({model.config.name}) does not match the "
            f"run's ({module.model_config.name}); only the mode may differ"
        )
    module.model.load_state_dict(model.state_dict())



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
    kw: dict[str, Any] = {"worker_init_fn": _worker_init} if workers else {}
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
            loss = module.loss(module(x), y, x)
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
    _kill_after_step: int | None = None,
) -> FitResult:
    """Train (or resume) a run in ``run_dir``; returns where it stands at the end.

    Data comes from a dataset folder (``data_dir``, built by ``transpath data build``)
    or from given datasets yielding ``(x (2,H,W) float32, y (1,H,W) float32)``.
    ``resume=True`` continues ``run_dir/checkpoints/last.ckpt`` with the run's saved
    config (only the fields in :data:`RUNTIME_FIELDS` may differ).
    """
    run_dir = Path(run_dir)
    data_str = str(data_dir) if data_dir is not None else None
    if data_dir is not None:
        check_data_dir(Path(data_dir))
    config = _prepare_run_dir(run_dir, config, data_str, resume)
    if resume:  # a clear error for an unreadable checkpoint, before Lightning starts
        load_checkpoint(run_dir / "checkpoints" / CHECKPOINT_NAME)
    if config.threads is not None:
        torch.set_num_threads(config.threads)

    dm = TaskDataModule(config, data_dir, train_dataset=train_dataset, val_dataset=val_dataset,
                        val_hard_dataset=val_hard_dataset)
    accelerator = config.accelerator
    if accelerator == "auto":
        accelerator = "cuda" if torch.cuda.is_available() else "cpu"
    if accelerator == "cuda":
        torch.set_float32_matmul_precision("high")  # TF32 for the fp32 parts
    precision = _resolve_precision(config, accelerator)
    channels_last = config.channels_last
    if channels_last is None:
        channels_last = accelerator == "cpu" or precision != "32-true"
    if not resume:
        extra: dict[str, Any] = {}
        child = int(os.environ.get("LOCAL_RANK", "0")) > 0  # a DDP worker process
        if config.plan_minutes is not None and child:  # use rank 0's plan
            saved = _read_run_info(run_dir).get("train_config", {})
            config.epochs = int(saved.get("epochs", config.epochs))
            config.samples_per_epoch = saved.get("samples_per_epoch", config.samples_per_epoch)
        elif config.plan_minutes is not None:
            assert dm.train_ds is not None
            sps = measure_speed(config, dm.train_ds, accelerator, precision, channels_last)
            world = _device_count(accelerator, config.devices)
            config.epochs, config.samples_per_epoch = plan_epochs(
                config, dm.n_train, sps * world, world)
            extra["plan"] = {"measured_samples_per_s": sps * world, "devices": world,
                             "epochs": config.epochs,
                             "samples_per_epoch": config.samples_per_epoch}
            print(f"[train] measured {sps * world:.1f} samples/s: planning {config.epochs} "
                  f"epoch(s) of {config.samples_per_epoch} samples for ~{config.plan_minutes:g} "
                  "min", file=sys.stderr, flush=True)
        _write_run_info(run_dir, config, data_str, extra)
    torch.manual_seed(_mix_seed(config.seed, 0x1417))  # weight init depends on the seed only
    module = TransPathModule(config, channels_last=channels_last)
    module.val_names = dm.val_names
    if config.init_weights and not resume:
        _load_init_weights(module, config.init_weights)

    progress = config.progress if config.progress is not None else sys.stderr.isatty()
    ckpt_cb = RunCheckpoint(run_dir, config.checkpoint_minutes, config.checkpoint_every_steps,
                            config.max_minutes, kill_after_step=_kill_after_step)
    cbs: list[pl.Callback] = [ckpt_cb, *callbacks]
    if not progress:
        cbs.append(LineProgress())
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
    trainer = pl.Trainer(
        accelerator=accelerator, devices=devices, precision=precision,  # type: ignore[arg-type]
        max_epochs=config.epochs, logger=loggers, callbacks=cbs,
        enable_checkpointing=False, enable_progress_bar=progress, enable_model_summary=False,
        num_sanity_val_steps=0, log_every_n_steps=min(50, 10 ** 9), use_distributed_sampler=False,
        deterministic=deterministic, default_root_dir=str(run_dir),
        gradient_clip_val=config.grad_clip,
    )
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


def load_checkpoint(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Read one of our Lightning checkpoints (``torch.load(weights_only=True)``)."""
    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"{p}: no such checkpoint")
    try:
        ckpt = torch.load(p, map_location="cpu", weights_only=True)
    except Exception as e:
        raise TranspathError(f"{p}: not a readable transpath checkpoint ({e})") from None
    if not isinstance(ckpt, dict) or "state_dict" not in ckpt or "transpath" not in ckpt:
        raise TranspathError(f"{p}: not a transpath training checkpoint")
    return ckpt


def _machine_description(tcfg: dict[str, Any]) -> str:
    """Where a run is exported (assumed to be where it trained): CPU/GPU, cores, threads."""
    import platform

    dev = "cuda" if tcfg.get("accelerator") == "cuda" or (
        tcfg.get("accelerator") == "auto" and torch.cuda.is_available()) else "cpu"
    if dev == "cuda":
        return f"cuda ({torch.cuda.get_device_name(0)})"
    return (f"cpu ({platform.machine()}, {os.cpu_count()} cores, "
            f"{tcfg.get('threads') or 'default'} torch threads)")


def export_run(
    run_dir: str | os.PathLike[str],
    out: str | os.PathLike[str],
    *,
    dtype: str = "fp32",
    checkpoint: str | os.PathLike[str] | None = None,
) -> Path:
    """Write the run's latest weights (or ``checkpoint``'s) to ``out`` (.safetensors).

    The file's metadata holds the model config (preset, mode), grid rules
    (corner_cutting), data manifest sha256, validation metrics, samples seen and
    training wall time; load it with :func:`transpath.weights.load_weights`.
    """
    from transpath.weights import save_weights

    run = Path(run_dir)
    if not run.is_dir():
        raise FileNotFoundError(f"{run}: no such run folder")
    ck_path = Path(checkpoint) if checkpoint is not None else run / "checkpoints" / CHECKPOINT_NAME
    if not ck_path.is_file():
        raise FileNotFoundError(f"{ck_path}: no checkpoint (has `transpath train --out {run}` "
                                "saved one yet?)")
    if dtype not in ("fp32", "fp16"):
        raise TranspathError(f"--dtype must be fp32 or fp16, got {dtype!r}")
    ckpt = load_checkpoint(ck_path)
    info = ckpt["transpath"]
    mcfg = ModelConfig.from_dict(info["model_config"])
    model = TransPathNet(mcfg)
    prefix = "model."
    sd = {k[len(prefix):]: v.contiguous() for k, v in ckpt["state_dict"].items()
          if k.startswith(prefix)}
    try:
        model.load_state_dict(sd)
    except RuntimeError as e:
        raise TranspathError(f"{ck_path}: weights do not match the saved model config ({e})") from None
    model.eval()
    step = int(ckpt.get("global_step", 0))
    val_metrics: dict[str, float] = {}
    for key, state in ckpt.get("callbacks", {}).items():
        if "RunCheckpoint" in str(key) and isinstance(state, dict):
            val_metrics = dict(state.get("val_metrics", {}))
    vm_file = run / VAL_METRICS_NAME
    with contextlib.suppress(Exception):
        vm = json.loads(vm_file.read_text())
        if int(vm["global_step"]) == step:
            val_metrics = dict(vm["metrics"])
    tcfg = info.get("train_config", {})
    samples_seen = int(info.get("samples_seen", 0))
    md = {
        "source": f"transpath train ({run.name})",
        "train_config": json.dumps(tcfg, sort_keys=True),
        "global_step": str(step),
        "epoch": str(int(ckpt.get("epoch", 0))),
        "samples_seen": str(samples_seen),
        "wall_time_s": f"{float(info.get('wall_seconds', 0.0)):.1f}",
        # the training budget, as the project counts it: wall-clock hours of training
        # (resumed sessions summed; data building and evaluation not included)
        "training_hours": f"{float(info.get('wall_seconds', 0.0)) / 3600.0:.3f}",
        "training_cpu_hours": f"{float(info.get('cpu_seconds', 0.0)) / 3600.0:.3f}",
        "training_machine": _machine_description(tcfg),
        "val_metrics": json.dumps(val_metrics, sort_keys=True),
    }
    init = tcfg.get("init_weights")
    if init:
        # a warm start counts the training that made its starting weights: the budget is
        # "from scratch", so training_hours sums this run and its --init chain
        own_h = float(info.get("wall_seconds", 0.0)) / 3600.0
        own_cpu = float(info.get("cpu_seconds", 0.0)) / 3600.0
        prev_h, prev_cpu = _init_training_hours(str(init))
        md["init_weights"] = str(init)
        md["init_training_hours"] = "unknown" if prev_h is None else f"{prev_h:.3f}"
        if prev_h is not None:
            md["training_hours"] = f"{own_h + prev_h:.3f}"
            md["training_cpu_hours"] = f"{own_cpu + (prev_cpu or 0.0):.3f}"
    md.update(_grid_rules_and_hash(_read_run_info(run).get("data_dir")))
    extra_hashes = {}
    for d in tcfg.get("extra_train_data", []) or []:
        with contextlib.suppress(Exception):
            from transpath.data import manifest_sha256

            extra_hashes[str(d)] = manifest_sha256(d)
    if extra_hashes:
        md["extra_data_manifest_sha256"] = json.dumps(extra_hashes, sort_keys=True)
    out_path = Path(out)
    if out_path.parent and not out_path.parent.exists():
        raise FileNotFoundError(f"--out {out_path}: folder {out_path.parent} does not exist")
    save_weights(out_path, model, mcfg, dtype=dtype, extra_metadata=md)
    return out_path
