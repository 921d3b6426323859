"""The TransPath network: one readable file, top to bottom (nanoGPT style).

A grid goes in as a 2-channel image, one map of per-cell values in [0, 1] comes out::

    input (B, 2, H, W) float32
      channel 0: the map, 1.0 = blocked, 0.0 = free
      channel 1: one-hot start + goal ('ppm', 'cost') or goal only ('cf', 'h', 'field')
    -> Encoder: stem conv, then per level [ResNet block, stride-2 downsample]
    -> + learned linear map of a fixed (y, x, 1-y, 1-x) coordinate grid
    -> SpatialTransformer: GroupNorm, 1x1 conv, transformer blocks, 1x1 conv, residual
    -> + a second learned coordinate embedding
    -> Decoder: per level [ResNet block, x2 nearest upsample + conv] (+ U-Net skip)
    -> GroupNorm, SiLU, 3x3 conv, tanh;  output = (tanh + 1) / 2 in [0, 1]
    output (B, C, H, W), indexed (row, col) like the grid; C = 1, or 2 for 'field'

What the output means depends on ``mode``:

* ``'ppm'``: path probability map (1 on the any-angle shortest path, lower nearby);
* ``'cf'``:  correction factor cf(n) = octile(n, goal) / h*(n);
* ``'h'``:   h*(n) / :func:`h_scale` (height, width) -- the A*+HL baseline.
* ``'cost'``: Neural A*'s per-cell guidance cost in [0, 1] (start + goal input), added to
  g at every step of the search (:mod:`transpath.nn.neural_astar`, the ``neural-astar``
  planner); it has no ground truth and is trained through differentiable A*;
* ``'field'``: one network, two heads (channels cf, h) from one forward pass on the
  goal-only input (one prediction serves every start). Its ``h`` head is a residual
  over the octile distance, (h*(n) -
  octile(n, goal)) / :func:`residual_scale` >= 0, so that h = octile +
  residual_scale * output is never below the consistent octile bound (residuals
  above the scale saturate at 1). See :data:`MODE_HEADS`.

Presets (:meth:`ModelConfig.preset`):

* ``'paper'``: the official TransPath architecture (AIRI-Institute/TransPath @ 7e471c8)
  exactly; the official ``focal.pth`` / ``cf.pth`` state dicts load into it one-to-one
  (see :mod:`transpath.nn.official`). 944,769 learnable parameters; the official files hold
  945,281 values because they also store the two fixed 8x8x4 coordinate grids
  (2 x 256 values), which here are recomputed for the actual feature-map size.
* ``'compact'``: a CPU-friendly channel pyramid 16-32-64-128 (narrow at full
  resolution, wide at the bottleneck) with U-Net skip connections, 4 transformer
  blocks at the bottleneck and no dropout (about 3x the paper preset's training
  throughput on a CPU; see benchmarks/model_speed.py).
* ``'cnn'``: the paper's ablation, ``'paper'`` without the transformer stage.

Any grid whose height and width are divisible by ``2 ** n_downsample`` runs; the
coordinate grid is normalised to [0, 1] for whatever feature-map size results, so a
model trained on 64x64 maps also runs on 128x128, 256x256... The whole network is
bf16-autocast and channels_last friendly.
"""

from __future__ import annotations

import json
import math
import numbers
from collections.abc import Sequence
from dataclasses import asdict, dataclass, fields

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from transpath.errors import TranspathError
from transpath.grid import as_bool_cells, h_scale, residual_scale  # noqa: F401 - scales re-exported

#: Every head with a ground-truth target (``TrainConfig.head_weights`` order).
HEADS = ("ppm", "cf", "h")
#: The output channels (heads) of a network of each mode, in order.
MODE_HEADS: dict[str, tuple[str, ...]] = {
    "ppm": ("ppm",), "cf": ("cf",), "h": ("h",),
    "field": ("cf", "h"),         # goal-only input: one prediction serves every start
    "cost": ("cost",),            # Neural A*'s guidance cost map (start + goal input); no
                                  # ground truth: learned through differentiable A*
}
MODES = tuple(MODE_HEADS)


def heads(mode: str) -> tuple[str, ...]:
    """The heads of a network of ``mode``, in channel order."""
    if mode not in MODE_HEADS:
        raise TranspathError(f"mode: expected one of {MODES}, got {mode!r}")
    return MODE_HEADS[mode]


def out_channels(mode: str) -> int:
    """Output channels of a network of ``mode`` (its number of heads)."""
    return len(heads(mode))


def uses_start(mode: str) -> bool:
    """Whether the input of a ``mode`` network marks the start (a PPM or cost head)."""
    names = heads(mode)
    return "ppm" in names or "cost" in names


def native_bf16(device: str = "cpu") -> bool:
    """Whether ``device`` computes bf16 natively: CUDA with bf16 support, or a CPU with
    AVX512-BF16 or AMX. The one probe behind ``precision='auto'``, of the planners'
    inference (:func:`transpath.planning.network.resolve_precision`) and of training alike."""
    if str(device).startswith("cuda"):
        return bool(torch.cuda.is_available() and torch.cuda.is_bf16_supported())
    cpu = getattr(torch, "cpu", None)
    for probe in ("_is_avx512_bf16_supported", "_is_amx_tile_supported"):
        fn = getattr(cpu, probe, None)
        try:
            if fn is not None and fn():
                return True
        except Exception:  # private probes may change between torch versions
            continue
    return False


def h_is_residual(mode: str) -> bool:
    """Whether the h head of ``mode`` is a residual over octile (every mode but ``'h'``)."""
    return "h" in heads(mode) and mode != "h"
#: The presets as data: name -> the fields that differ from :class:`ModelConfig`'s defaults
#: (the paper's network). ``compact``: dropout off -- on a CPU the dropout RNG costs ~25%
#: of a training step, and the x16-augmented TMP data regularises; override if needed.
PRESET_FIELDS: dict[str, dict[str, object]] = {
    "paper": {},
    "compact": {"widths": (16, 32, 64, 128), "stem_kernel": 3, "n_heads": 4,
                "norm_groups": 8, "skip_connections": True,
                "cnn_dropout": 0.0, "attn_dropout": 0.0},
    "cnn": {"n_transformer_blocks": 0},
}
PRESETS = tuple(PRESET_FIELDS)
#: Bounds of the integer fields of :class:`ModelConfig` (``widths``: each entry), far
#: above any preset (paper: widths 64, 4 blocks) but small enough that no configuration
#: read from a file can ask for an absurd model: field -> (lowest, highest).
CONFIG_LIMITS: dict[str, tuple[int, int]] = {
    "in_channels": (1, 16),
    "widths": (1, 1024),
    "n_downsample": (0, 8),
    "stem_kernel": (1, 15),
    "n_transformer_blocks": (0, 64),
    "n_heads": (1, 64),
    "ff_mult": (1, 16),
    "norm_groups": (1, 1024),
}


# -----------------------------------------------------------------------------
# Configuration


@dataclass
class ModelConfig:
    """Hyper-parameters of :class:`TransPathNet` (JSON-able via to_dict/from_dict).

    ``widths[i]`` is the channel count at level ``i`` (level 0 = full resolution,
    level ``n_downsample`` = the bottleneck where the transformer runs), so
    ``len(widths) == n_downsample + 1``.
    """

    name: str = "paper"  # the preset this configuration started from
    mode: str = "ppm"
    in_channels: int = 2
    widths: tuple[int, ...] = (64, 64, 64, 64)
    n_downsample: int = 3
    stem_kernel: int = 5
    n_transformer_blocks: int = 4
    n_heads: int = 4
    ff_mult: int = 4
    cnn_dropout: float = 0.15
    attn_dropout: float = 0.15
    norm_groups: int = 32  # GroupNorm uses gcd(norm_groups, channels) groups
    skip_connections: bool = False
    pos_embedding: bool = True

    def __post_init__(self) -> None:
        if not isinstance(self.widths, (list, tuple)):
            raise TranspathError(f"model config: widths must be a list of integers, got "
                                 f"{self.widths!r}")
        self.widths = tuple(int(w) if isinstance(w, numbers.Integral) and not isinstance(w, bool)
                            else w for w in self.widths)
        self.validate()

    def validate(self) -> None:
        """Raise :class:`TranspathError` if the configuration is inconsistent or a field is
        outside :data:`CONFIG_LIMITS` (a crafted weights file must not build a huge model)."""
        self._check_types_and_limits()
        if self.mode not in MODES:
            raise TranspathError(f"model config: mode must be one of {MODES}, got {self.mode!r}")
        if self.n_downsample < 0:
            raise TranspathError(f"model config: n_downsample must be >= 0, got {self.n_downsample}")
        if len(self.widths) != self.n_downsample + 1:
            raise TranspathError(
                f"model config: widths needs n_downsample + 1 = {self.n_downsample + 1} "
                f"entries, got {list(self.widths)}"
            )
        if any(w <= 0 for w in self.widths) or self.in_channels <= 0:
            raise TranspathError("model config: channel counts must be positive")
        if self.n_transformer_blocks < 0:
            raise TranspathError("model config: n_transformer_blocks must be >= 0")
        if self.n_transformer_blocks and self.widths[-1] % self.n_heads:
            raise TranspathError(
                f"model config: bottleneck width {self.widths[-1]} is not divisible by "
                f"n_heads={self.n_heads}"
            )
        if self.stem_kernel % 2 != 1:
            raise TranspathError(f"model config: stem_kernel must be odd, got {self.stem_kernel}")
        for name in ("cnn_dropout", "attn_dropout"):
            if not 0.0 <= getattr(self, name) < 1.0:
                raise TranspathError(f"model config: {name} must be in [0, 1)")

    def _check_types_and_limits(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name in ("name", "mode"):
                if not isinstance(value, str):
                    raise TranspathError(f"model config: {f.name} must be a string, got "
                                         f"{value!r}")
            elif f.type in ("bool", bool):
                if not isinstance(value, bool):
                    raise TranspathError(f"model config: {f.name} must be true or false, got "
                                         f"{value!r}")
            elif f.type in ("float", float):
                if isinstance(value, bool) or not isinstance(value, (int, float)):
                    raise TranspathError(f"model config: {f.name} must be a number, got "
                                         f"{value!r}")
        for name, (lo, hi) in CONFIG_LIMITS.items():
            values = self.widths if name == "widths" else (getattr(self, name),)
            for v in values:
                if isinstance(v, bool) or not isinstance(v, numbers.Integral):
                    raise TranspathError(f"model config: {name} must be an integer, got {v!r}")
                if not lo <= v <= hi:
                    raise TranspathError(f"model config: {name} = {v} is outside [{lo}, {hi}]")

    @classmethod
    def preset(cls, name: str, mode: str = "ppm", **overrides: object) -> ModelConfig:
        """A named configuration: ``'paper'``, ``'compact'`` or ``'cnn'``, for ``mode``."""
        if name not in PRESET_FIELDS:
            raise TranspathError(f"unknown model preset {name!r}; choose one of {PRESETS}")
        base = dict(PRESET_FIELDS[name])
        base.update(overrides)
        return cls(name=name, mode=mode, **base)  # type: ignore[arg-type]

    @property
    def divisor(self) -> int:
        """Grid height and width must be multiples of this (``2 ** n_downsample``)."""
        return 2 ** self.n_downsample

    def to_dict(self) -> dict[str, object]:
        """Plain JSON-able dict (tuples become lists)."""
        d = asdict(self)
        d["widths"] = list(self.widths)
        return d

    def to_json(self) -> str:
        """Compact JSON string of :meth:`to_dict`."""
        return json.dumps(self.to_dict(), sort_keys=True)

    @classmethod
    def from_dict(cls, d: dict[str, object]) -> ModelConfig:
        """Inverse of :meth:`to_dict`; unknown keys raise :class:`TranspathError`."""
        if not isinstance(d, dict):
            raise TranspathError(f"model config: expected a dict, got {type(d).__name__}")
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(d) - known)
        if unknown:
            raise TranspathError(f"model config: unknown keys {unknown}")
        try:
            return cls(**d)  # type: ignore[arg-type]
        except TypeError as e:
            raise TranspathError(f"model config: {e}") from None


# -----------------------------------------------------------------------------
# Building blocks (names of submodules follow the official code so that its
# state dict maps one-to-one onto the 'paper' preset)


def group_norm(channels: int, groups: int) -> nn.GroupNorm:
    """GroupNorm with gcd(groups, channels) groups, eps 1e-6 (as the official code)."""
    return nn.GroupNorm(math.gcd(groups, channels), channels, eps=1e-6, affine=True)


class ResnetBlock(nn.Module):
    """Pre-activation ResNet block: x + conv(drop(silu(gn(conv(silu(gn(x))))))).

    A 1x1 ``nin_shortcut`` conv adapts the residual when channel counts differ.
    """

    def __init__(self, in_ch: int, out_ch: int, dropout: float, groups: int):
        super().__init__()
        self.norm1 = group_norm(in_ch, groups)
        self.conv1 = nn.Conv2d(in_ch, out_ch, 3, padding=1)
        self.norm2 = group_norm(out_ch, groups)
        self.dropout = nn.Dropout(dropout)
        self.conv2 = nn.Conv2d(out_ch, out_ch, 3, padding=1)
        self.nin_shortcut = nn.Conv2d(in_ch, out_ch, 1) if in_ch != out_ch else None

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        h = self.conv1(F.silu(self.norm1(x)))
        h = self.conv2(self.dropout(F.silu(self.norm2(h))))
        if self.nin_shortcut is not None:
            x = self.nin_shortcut(x)
        return x + h


class Downsample(nn.Module):
    """Halve the resolution: zero-pad right/bottom by one, then 3x3 conv with stride 2."""

    def __init__(self, in_ch: int, out_ch: int):
        super().__init__()
        self.conv = nn.Conv2d(in_ch, out_ch, 3, stride=2, padding=0)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.conv(F.pad(x, (0, 1, 0, 1)))


class Upsample(nn.Module):
    """Double the resolution: nearest-neighbour x2, then 3x3 conv."""

    def __init__(self, in_ch: int, out_ch: int):
        super().__init__()
        self.conv = nn.Conv2d(in_ch, out_ch, 3, padding=1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.conv(F.interpolate(x, scale_factor=2.0, mode="nearest"))


def _linspace01(n: int, device: torch.device | None) -> torch.Tensor:
    """``numpy.linspace(0, 1, n)`` bit for bit: i * (1 / (n - 1)) in float64, last = 1."""
    t = torch.arange(n, dtype=torch.float64, device=device)
    if n > 1:
        t = t * (1.0 / (n - 1))
        t[-1] = 1.0
    return t


def coordinate_grid(height: int, width: int, device: torch.device | None = None) -> torch.Tensor:
    """Fixed (1, height, width, 4) float32 grid of (y, x, 1 - y, 1 - x), y, x in [0, 1].

    y runs down the rows, x along the columns (``numpy.linspace(0, 1, n)`` each, cast
    to float32 before taking ``1 - v``: bit for bit the official ``build_grid``).
    """
    y, x = _linspace01(height, device), _linspace01(width, device)
    yy, xx = torch.meshgrid(y, x, indexing="ij")
    yy, xx = yy.to(torch.float32), xx.to(torch.float32)
    return torch.stack([yy, xx, 1.0 - yy, 1.0 - xx], dim=-1).unsqueeze(0)


class PosEmbeds(nn.Module):
    """Add a learned linear map of the fixed coordinate grid to a feature map."""

    def __init__(self, channels: int):
        super().__init__()
        self.linear = nn.Linear(4, channels)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        h, w = x.shape[-2:]
        # Recomputed every call (a few hundred values): a cached tensor made under
        # torch.inference_mode() could not be reused by a later training step.
        grid = coordinate_grid(h, w, x.device)
        return x + self.linear(grid).permute(0, 3, 1, 2)  # (1, C, h, w)


class CrossAttention(nn.Module):
    """Multi-head self-attention over tokens (B, N, C); no bias on q, k, v."""

    def __init__(self, dim: int, n_heads: int, dropout: float):
        super().__init__()
        self.n_heads = n_heads
        self.to_q = nn.Linear(dim, dim, bias=False)
        self.to_k = nn.Linear(dim, dim, bias=False)
        self.to_v = nn.Linear(dim, dim, bias=False)
        self.to_out = nn.Sequential(nn.Linear(dim, dim), nn.Dropout(dropout))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        b, n, c = x.shape
        q, k, v = (
            t(x).view(b, n, self.n_heads, c // self.n_heads).transpose(1, 2)
            for t in (self.to_q, self.to_k, self.to_v)
        )
        # Plain softmax attention (on CPU faster than F.scaled_dot_product_attention
        # for these short sequences, and the official code's exact arithmetic).
        att = (q @ k.transpose(-2, -1)) * (c // self.n_heads) ** -0.5
        y = att.softmax(dim=-1) @ v
        return self.to_out(y.transpose(1, 2).reshape(b, n, c))


class FeedForward(nn.Module):
    """Linear -> GELU -> dropout -> Linear (``net`` layout as the official code)."""

    def __init__(self, dim: int, mult: int, dropout: float):
        super().__init__()
        inner = dim * mult
        self.net = nn.Sequential(
            nn.Sequential(nn.Linear(dim, inner), nn.GELU()), nn.Dropout(dropout),
            nn.Linear(inner, dim),
        )

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.net(x)


class TransformerBlock(nn.Module):
    """Pre-norm block as the official one: two self-attention layers, then an MLP."""

    def __init__(self, dim: int, n_heads: int, ff_mult: int, dropout: float):
        super().__init__()
        self.attn1 = CrossAttention(dim, n_heads, dropout)
        self.ff = FeedForward(dim, ff_mult, dropout)
        self.attn2 = CrossAttention(dim, n_heads, dropout)
        self.norm1 = nn.LayerNorm(dim)
        self.norm2 = nn.LayerNorm(dim)
        self.norm3 = nn.LayerNorm(dim)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        x = x + self.attn1(self.norm1(x))
        x = x + self.attn2(self.norm2(x))
        return x + self.ff(self.norm3(x))


class SpatialTransformer(nn.Module):
    """Transformer over the pixels of a feature map, with a residual around it all."""

    def __init__(self, channels: int, cfg: ModelConfig):
        super().__init__()
        self.norm = group_norm(channels, cfg.norm_groups)
        self.proj_in = nn.Conv2d(channels, channels, 1)
        self.transformer_blocks = nn.ModuleList(
            TransformerBlock(channels, cfg.n_heads, cfg.ff_mult, cfg.attn_dropout)
            for _ in range(cfg.n_transformer_blocks)
        )
        self.proj_out = nn.Conv2d(channels, channels, 1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        b, c, h, w = x.shape
        t = self.proj_in(self.norm(x)).flatten(2).transpose(1, 2)  # (B, h*w, C)
        for block in self.transformer_blocks:
            t = block(t)
        t = t.transpose(1, 2).reshape(b, c, h, w)
        return x + self.proj_out(t)


class Encoder(nn.Module):
    """Stem conv, then per level: ResNet block (its output is the skip) + downsample."""

    def __init__(self, cfg: ModelConfig):
        super().__init__()
        w = cfg.widths
        self.layers = nn.ModuleList(
            [nn.Conv2d(cfg.in_channels, w[0], cfg.stem_kernel, padding=cfg.stem_kernel // 2)]
        )
        for i in range(cfg.n_downsample):
            self.layers.append(nn.Sequential(
                ResnetBlock(w[i], w[i], cfg.cnn_dropout, cfg.norm_groups),
                Downsample(w[i], w[i + 1]),
            ))

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, list[torch.Tensor]]:
        x = self.layers[0](x)
        skips = []
        for layer in self.layers[1:]:
            x = layer[0](x)
            skips.append(x)
            x = layer[1](x)
        return x, skips


class Decoder(nn.Module):
    """Per level: ResNet block + upsample (+ skip fusion); then GroupNorm, SiLU, conv, tanh.

    With skip connections, the upsampled features are concatenated with the
    encoder's features of the same level and fused by a ResNet block (``fuse``).
    Returns the pre-activation output (tanh is applied by :class:`TransPathNet`).
    """

    def __init__(self, cfg: ModelConfig):
        super().__init__()
        w, g, p = cfg.widths, cfg.norm_groups, cfg.cnn_dropout
        levels = range(cfg.n_downsample - 1, -1, -1)  # bottom-up: n-1, ..., 0
        self.layers = nn.ModuleList(
            nn.Sequential(ResnetBlock(w[i + 1], w[i + 1], p, g), Upsample(w[i + 1], w[i]))
            for i in levels
        )
        self.fuse = (
            nn.ModuleList(ResnetBlock(2 * w[i], w[i], p, g) for i in levels)
            if cfg.skip_connections else None
        )
        self.norm = group_norm(w[0], g)
        self.conv_out = nn.Conv2d(w[0], out_channels(cfg.mode), 3, padding=1)

    def forward(self, x: torch.Tensor, skips: list[torch.Tensor]) -> torch.Tensor:
        for j, layer in enumerate(self.layers):
            x = layer(x)
            if self.fuse is not None:
                x = self.fuse[j](torch.cat([x, skips[-1 - j]], dim=1))
        return self.conv_out(F.silu(self.norm(x)))


# -----------------------------------------------------------------------------
# The network


class TransPathNet(nn.Module):
    """Encoder -> coordinate embedding -> transformer -> coordinate embedding -> decoder.

    ``forward(x)`` takes float32 ``(B, in_channels, H, W)`` (see :func:`make_input`;
    channel 0: 1.0 = blocked) and returns ``(B, C, H, W)`` in [0, 1] computed as
    ``(tanh(z) + 1) / 2``. H and W must be multiples of ``2 ** n_downsample``.
    """

    def __init__(self, config: ModelConfig):
        super().__init__()
        config.validate()
        self.config = config
        c = config.widths[-1]
        self.encoder = Encoder(config)
        self.pos = PosEmbeds(c) if config.pos_embedding else None
        self.transformer = (
            SpatialTransformer(c, config) if config.n_transformer_blocks > 0 else None
        )
        self.decoder_pos = PosEmbeds(c) if config.pos_embedding else None
        self.decoder = Decoder(config)

    def check_input(self, x: torch.Tensor) -> None:
        """Raise :class:`TranspathError` unless ``x`` is (B, in_channels, H, W), H, W divisible."""
        cfg = self.config
        if x.ndim != 4 or x.shape[1] != cfg.in_channels:
            raise TranspathError(
                f"model input: expected shape (B, {cfg.in_channels}, H, W), got {tuple(x.shape)}"
            )
        h, w = x.shape[-2:]
        if h % cfg.divisor or w % cfg.divisor or h == 0 or w == 0:
            raise TranspathError(
                f"model input: grid size {h}x{w} is not divisible by {cfg.divisor} "
                f"(2**n_downsample for preset {cfg.name!r}); pad or crop the grid"
            )

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        self.check_input(x)
        x, skips = self.encoder(x)
        if self.pos is not None:
            x = self.pos(x)
        if self.transformer is not None:
            x = self.transformer(x)
        if self.decoder_pos is not None:
            x = self.decoder_pos(x)
        z = self.decoder(x, skips)
        return (torch.tanh(z) + 1.0) / 2.0

    def num_parameters(self) -> int:
        """Number of learnable parameters."""
        return sum(p.numel() for p in self.parameters())


def build_model(preset: str, mode: str, **overrides: object) -> TransPathNet:
    """Shorthand for ``TransPathNet(ModelConfig.preset(preset, mode, **overrides))``."""
    return TransPathNet(ModelConfig.preset(preset, mode, **overrides))


# -----------------------------------------------------------------------------
# Inputs


def make_input(
    grids: np.ndarray,
    starts: np.ndarray | Sequence[int] | None,
    goals: np.ndarray | Sequence[int],
    mode: str,
    device: torch.device | str | None = None,
) -> torch.Tensor:
    """Build the network input: float32 tensor (B, 2, H, W).

    ``grids``: bool (B, H, W) or (H, W), True = blocked. ``goals`` and ``starts``:
    int (B, 2) or (2,) cells as (row, col). Channel 0 is the map (1.0 = blocked);
    channel 1 holds one-hot start + goal for ``mode='ppm'`` or ``'cost'``
    (``starts`` required) or
    the goal only for ``'cf'``, ``'h'`` and ``'field'`` (``starts`` ignored). Start and goal must
    lie inside the grid on free cells (a cell that is both holds 1.0); raises
    :class:`TranspathError` otherwise.
    """
    if mode not in MODES:
        raise TranspathError(f"make_input: mode must be one of {MODES}, got {mode!r}")
    g = np.asarray(grids)
    if g.ndim == 2:
        g = g[None]
    if g.ndim != 3 or 0 in g.shape:
        raise TranspathError(f"make_input: grids must be (B, H, W), got shape {np.shape(grids)}")
    g = as_bool_cells(g, "make_input: grids")
    b, h, w = g.shape

    def cells(a: object, name: str) -> np.ndarray:
        arr = np.asarray(a)
        if arr.ndim == 1:
            arr = arr[None]
        if arr.shape != (b, 2) or not np.issubdtype(arr.dtype, np.integer):
            raise TranspathError(
                f"make_input: {name} must be integer (row, col) of shape ({b}, 2), "
                f"got shape {arr.shape} dtype {arr.dtype}"
            )
        arr = arr.astype(np.int64)
        def cell(i: int) -> tuple[int, int]:
            return int(arr[i, 0]), int(arr[i, 1])

        bad = (arr[:, 0] < 0) | (arr[:, 0] >= h) | (arr[:, 1] < 0) | (arr[:, 1] >= w)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise TranspathError(
                f"make_input: {name}[{i}] = {cell(i)} is outside the {h}x{w} grid"
            )
        blocked = g[np.arange(b), arr[:, 0], arr[:, 1]]
        if blocked.any():
            i = int(np.flatnonzero(blocked)[0])
            raise TranspathError(f"make_input: {name}[{i}] = {cell(i)} is a blocked cell")
        return arr

    gl = cells(goals, "goals")
    x = np.zeros((b, 2, h, w), dtype=np.float32)
    x[:, 0] = g
    x[np.arange(b), 1, gl[:, 0], gl[:, 1]] = 1.0
    if uses_start(mode):
        if starts is None:
            raise TranspathError(f"make_input: mode {mode!r} needs starts")
        st = cells(starts, "starts")
        x[np.arange(b), 1, st[:, 0], st[:, 1]] = 1.0
    return torch.from_numpy(x).to(device) if device is not None else torch.from_numpy(x)
