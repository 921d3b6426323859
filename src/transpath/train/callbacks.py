"""Training, callbacks: :class:`RunCheckpoint` (checkpoints, snapshots, time budget, Ctrl-C) and :class:`LineProgress`."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import sys
import threading
import time
from pathlib import Path
from typing import Any

import lightning.pytorch as pl
import torch

from transpath.io.atomic import atomic_write_text
from transpath.train.config import CHECKPOINT_NAME, VAL_HISTORY_NAME, VAL_METRICS_NAME
from transpath.train.module import TransPathModule
from transpath.train.rundir import write_snapshot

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
    """

    def __init__(
        self,
        run_dir: Path,
        every_minutes: float = 5.0,
        every_steps: int | None = None,
        max_minutes: float | None = None,
    ):
        self.run_dir = Path(run_dir)
        self.every_s = every_minutes * 60.0
        self.every_steps = every_steps
        self.max_s = None if max_minutes is None else max_minutes * 60.0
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
            write_snapshot(self.run_dir, pl_module, trainer.global_step, self.val_metrics)
        trainer.strategy.barrier("transpath_checkpoint")
        self._last_save = time.perf_counter()
        self.last_saved_step = trainer.global_step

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
