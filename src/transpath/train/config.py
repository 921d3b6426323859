"""Training, the training configuration (:class:`TrainConfig`) and the run folder's file names."""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field, fields
from typing import Any

from transpath.errors import TranspathError
from transpath.nn.model import MODES, PRESETS, ModelConfig

CHECKPOINT_NAME = "last.ckpt"
TRAIN_CONFIG_NAME = "train_config.json"
VAL_METRICS_NAME = "val_metrics.json"
VAL_HISTORY_NAME = "val_history.jsonl"
TRAIN_PRECISIONS = ("auto", "32-true", "bf16-mixed", "16-mixed")
#: Training objectives: the heads' ground truth, or through differentiable A* (Neural A*).
OBJECTIVES = ("direct", "diff-astar")
#: The modes ``objective='diff-astar'`` trains.
DIFF_ASTAR_MODES = ("cost", "cf")
# Fields of TrainConfig that may change when a run is resumed (they do not affect
# the result, only how fast / how long this session runs).
RUNTIME_FIELDS = frozenset(
    {"threads", "workers", "checkpoint_minutes", "checkpoint_every_steps", "max_minutes",
     "progress", "compile", "search_checkpoint"}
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
    ``objective``: ``'direct'`` (the heads' ground truth) or ``'diff-astar'`` (Neural A*:
    the network's map drives :class:`transpath.nn.neural_astar.DifferentiableAstar`, the
    loss is L1 between its CLOSED map and an optimal path; modes ``cost`` -- Neural
    A*'s cost map -- and ``cf`` -- f = g + octile / cf). ``search_tmax``: the
    differentiable search's iterations at most, as a fraction of H * W (Neural A*'s
    Tmax); ``search_tau``: its softmax temperature (None: sqrt(W), Neural A*'s);
    ``search_checkpoint``: keep the search's state for backward only every this many
    iterations and recompute the rest (bounded memory on large maps; None: keep all).
    ``teacher``: distillation: a ``.safetensors`` network of the same mode (any
    architecture) whose output on each training input becomes the target, blended with
    the ground truth as ``distill_weight * teacher + (1 - distill_weight) * truth``
    (validation still scores against the ground truth).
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
    num_nodes: int = 1
    checkpoint_minutes: float = 5.0
    checkpoint_every_steps: int | None = None
    max_minutes: float | None = None
    plan_minutes: float | None = None
    init_weights: str | None = None
    teacher: str | None = None
    distill_weight: float = 1.0
    progress: bool | None = None
    objective: str = "direct"
    search_tmax: float = 0.25
    search_tau: float | None = None
    search_checkpoint: int | None = None
    model_overrides: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.validate()

    def validate(self) -> None:
        """Raise :class:`TranspathError` naming the first bad field."""
        if self.mode not in MODES:
            raise TranspathError(f"train config: --mode must be one of {MODES}, got {self.mode!r}")
        if self.objective not in OBJECTIVES:
            raise TranspathError(f"train config: --objective must be one of {OBJECTIVES}, "
                                 f"got {self.objective!r}")
        if self.objective == "diff-astar" and self.mode not in DIFF_ASTAR_MODES:
            raise TranspathError(f"train config: --objective diff-astar needs --mode "
                                 f"{' or '.join(DIFF_ASTAR_MODES)}, got {self.mode!r}")
        if self.mode == "cost" and self.objective != "diff-astar":
            raise TranspathError("train config: --mode cost (Neural A*'s cost map) has no "
                                 "ground truth; use --objective diff-astar")
        if not 0 < self.search_tmax <= 1:
            raise TranspathError(f"train config: search_tmax must be in (0, 1], got "
                                 f"{self.search_tmax}")
        if self.search_tau is not None and not self.search_tau > 0:
            raise TranspathError(f"train config: search_tau must be > 0, got {self.search_tau}")
        if self.preset not in PRESETS:
            raise TranspathError(
                f"train config: --preset must be one of {PRESETS}, got {self.preset!r}"
            )
        positive_ints = {"epochs": self.epochs, "batch_size": self.batch_size,
                         "num_nodes": self.num_nodes}
        for name, v in positive_ints.items():
            if not isinstance(v, int) or v < 1:
                raise TranspathError(f"train config: {name} must be an integer >= 1, got {v!r}")
        for name in ("samples_per_epoch", "val_samples", "checkpoint_every_steps", "threads",
                     "search_checkpoint"):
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
        if self.precision not in TRAIN_PRECISIONS:
            raise TranspathError(
                f"train config: precision must be one of {TRAIN_PRECISIONS}, got {self.precision!r}"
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
        if isinstance(self.distill_weight, bool) or not (
                isinstance(self.distill_weight, (int, float)) and 0 < self.distill_weight <= 1):
            raise TranspathError(f"train config: distill_weight must be in (0, 1], got "
                                 f"{self.distill_weight!r}")
        if self.teacher is not None:
            if self.objective != "direct":
                raise TranspathError("train config: --teacher needs --objective direct")
            if self.positive_weight != 1.0:
                raise TranspathError("train config: --teacher: positive_weight must be 1 (a "
                                     "teacher's map has no zero cells to tell apart)")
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
