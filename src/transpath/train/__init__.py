"""Training: a resumable, CPU-first Lightning pipeline for :class:`TransPathNet`.

One function does it all::

    from transpath.train import TrainConfig, fit
    fit(TrainConfig(mode="ppm", preset="compact", epochs=4), "runs/ppm", data_dir="data/tmp")

What it does (the paper's recipe, made fault tolerant):

* **Loss**: L2 for ``ppm`` and ``cf``, L1 for ``h`` (``positive_weight`` > 1 weighs
  the cells with a target > 0 more, for the sparse PPM; 1 = the plain loss). Mode
  ``field`` trains the two heads (cf, h) of one network at once: the sum of the two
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

The package, in reading order: ``config`` (:class:`TrainConfig`), ``data`` (the data
order and loaders), ``module`` (the LightningModule: loss, optimiser, metrics),
``callbacks`` (checkpoints, snapshots, the time budget), ``rundir`` (the run folder,
warm starts, export) and ``fit`` (the schedule and the entry point).
"""

from transpath.train.callbacks import LineProgress, RunCheckpoint
from transpath.train.config import (
    CHECKPOINT_NAME,
    RUNTIME_FIELDS,
    TRAIN_CONFIG_NAME,
    TRAIN_PRECISIONS,
    VAL_HISTORY_NAME,
    VAL_METRICS_NAME,
    TrainConfig,
)
from transpath.train.data import (
    EpochSampler,
    ResumableLoader,
    TaskDataModule,
    check_data_dir,
)
from transpath.train.fit import FitResult, fit, measure_speed, plan_epochs
from transpath.train.module import TransPathModule
from transpath.train.rundir import (
    export_run,
    load_checkpoint,
    load_init_weights,
    read_run_info,
)

__all__ = [
    "CHECKPOINT_NAME", "TRAIN_PRECISIONS", "RUNTIME_FIELDS", "TRAIN_CONFIG_NAME", "VAL_HISTORY_NAME",
    "VAL_METRICS_NAME", "EpochSampler", "FitResult", "LineProgress", "ResumableLoader",
    "RunCheckpoint", "TaskDataModule", "TrainConfig", "TransPathModule", "check_data_dir",
    "export_run", "fit", "load_checkpoint", "load_init_weights", "measure_speed", "plan_epochs",
    "read_run_info",
]
