"""Training, the LightningModule: :class:`TransPathModule` (loss, optimiser, validation metrics)."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import lightning.pytorch as pl
import torch

from transpath.errors import TranspathError
from transpath.nn.model import HEADS, ModelConfig, TransPathNet, heads, native_bf16
from transpath.train.config import TrainConfig
from transpath.train.data import TaskDataModule, mix_seed

# The LightningModule


def resolve_train_precision(config: TrainConfig, accelerator: str) -> str:
    """Lightning's precision for ``config.precision`` on ``accelerator``: ``'auto'`` =
    bf16 mixed where :func:`transpath.nn.model.native_bf16` says so, else 16-bit mixed on
    CUDA and 32-bit on the CPU."""
    if config.precision != "auto":
        return config.precision
    if native_bf16(accelerator):
        return "bf16-mixed"
    return "16-mixed" if accelerator == "cuda" else "32-true"


def load_teacher(path: str, model_config: ModelConfig) -> TransPathNet:
    """The frozen teacher network of a distillation run (``TrainConfig.teacher``): a
    .safetensors file (its config and shapes checked before anything is built) of the
    run's mode, any architecture; eval mode, no gradients."""
    from transpath.nn.weights import load_weights

    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"--teacher {p}: no such file")
    model, _ = load_weights(p)
    if (model.config.mode, model.config.in_channels) != (model_config.mode,
                                                         model_config.in_channels):
        raise TranspathError(f"--teacher {p}: a {model.config.mode!r} network; this run "
                             f"trains {model_config.mode!r} (the teacher must have its mode)")
    model.eval().requires_grad_(False)
    return model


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
        # distillation: the frozen teacher, kept out of the module tree (object.__setattr__)
        # so that checkpoints and the state dict hold the student only
        teacher = None
        if config.teacher:
            teacher = load_teacher(config.teacher, self.model_config)
        object.__setattr__(self, "_teacher", teacher)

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
        if self._teacher is not None:
            self._teacher.to(self.device)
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
        ``field`` h head, a residual scaled like cf, see :func:`transpath.nn.model.residual_scale`).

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
        which needs the input ``x``), heads summed with ``head_weights`` for ``field``."""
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

    def search_loss(self, pred: torch.Tensor, x: torch.Tensor, y: torch.Tensor
                    ) -> tuple[torch.Tensor, Any]:
        """``objective='diff-astar'`` (Neural A*): run the differentiable search on the
        network's map and return (L1 between its CLOSED map and the optimal path, the
        :class:`transpath.nn.neural_astar.DiffAstarResult`).

        ``y`` is the ``target='path'`` triple (path, start, goal maps, see
        :class:`transpath.data.TorchTaskDataset`). Mode ``cost``: the map is Neural A*'s
        cost, summed in g instead of the move lengths; mode ``cf``: f = g + octile /
        max(cf, CF_FLOOR), WA*+CF's key, g the path cost.
        The search runs in float32 outside autocast.
        """
        from transpath.nn.neural_astar import DifferentiableAstar, octile_maps
        from transpath.search import CF_FLOOR

        cfg = self.config
        b, _, h, w = pred.shape
        dm = self.trainer.datamodule if self._trainer is not None else None
        cc = bool(getattr(dm, "corner_cutting", True))
        da = DifferentiableAstar(
            tau=cfg.search_tau if cfg.search_tau is not None else float(w) ** 0.5,
            corner_cutting=cc, max_iters=max(1, int(cfg.search_tmax * h * w)),
            checkpoint_every=cfg.search_checkpoint, move_costs=cfg.mode != "cost")
        grids = x[:, 0] > 0.5
        starts = y[:, 1].flatten(1).argmax(1)
        goals = y[:, 2].flatten(1).argmax(1)
        starts = torch.stack([starts // w, starts % w], 1)
        goals = torch.stack([goals // w, goals % w], 1)
        with torch.autocast(device_type=pred.device.type, enabled=False):
            m = pred[:, 0].float()
            if cfg.mode == "cost":
                out = da(m, grids, starts, goals)
            else:
                hmap = octile_maps(goals, h, w, m.dtype, m.device) / m.clamp_min(CF_FLOOR)
                out = da(torch.zeros_like(m), grids, starts, goals, heuristic=hmap)
            loss = (out.histories - y[:, 0]).abs().mean()
        return loss, out

    def targets(self, x: torch.Tensor, y: torch.Tensor) -> torch.Tensor:
        """The training targets of a batch: the ground truth ``y``, or with a teacher
        ``distill_weight * teacher(x) + (1 - distill_weight) * y`` (float32)."""
        if self._teacher is None:
            return y
        with torch.no_grad():
            t = self._teacher(x).float()
        w = float(self.config.distill_weight)
        return t if w == 1.0 else w * t + (1.0 - w) * y

    def step_loss(self, x: torch.Tensor, y: torch.Tensor) -> torch.Tensor:
        """The training loss of a batch under the configured objective."""
        if self.config.objective == "diff-astar":
            return self.search_loss(self(x), x, y)[0]
        return self.loss(self(x), self.targets(x, y), x)

    def on_train_batch_start(self, batch: Any, batch_idx: int) -> None:
        # dropout masks depend on (seed, step, rank) only -> exact resume
        torch.manual_seed(mix_seed(self.config.seed, self.global_step, self.global_rank))

    def training_step(self, batch: tuple[torch.Tensor, torch.Tensor], batch_idx: int) -> torch.Tensor:
        x, y = batch
        loss = self.step_loss(x, y)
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
        if self.config.objective == "diff-astar":
            loss, out = self.search_loss(pred, x, y)
            self.log(f"{name}_loss", loss, prog_bar=(name == "val"), **log)
            self.log(f"{name}_expanded", out.expansions.float().mean(), **log)
            self.log(f"{name}_found", out.found.float().mean(), **log)
            return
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
