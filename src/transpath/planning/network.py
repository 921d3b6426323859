"""The network side of the learned planners: weights files (shipped, official or the
user's), devices, precision, and :class:`NetworkRunner`, which runs a network on batches of
grids of one shape and returns the per-cell maps the searches read.

Grids are (N, H, W) ``bool``, True = blocked; cells are (row, col). A grid whose side is not a
multiple of the network's divisor is padded with blocked cells and the prediction is
cropped back.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Sequence
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from transpath.errors import TranspathError

#: Shipped weights file name (in ``transpath/pretrained/``) per network mode: ``cf`` and
#: ``h`` come from one goal-only network with both heads (``--mode field``).
WEIGHTS_FILES: dict[str, str] = {"ppm": "ppm.safetensors", "cf": "field.safetensors",
                                 "h": "field.safetensors", "cost": "neural_astar.safetensors"}


def weights_in_dir(folder: str | Path, mode: str) -> Path | None:
    """The weights file a folder holds for ``mode``: ``{mode}.safetensors``, else the
    shipped layout's file (``field.safetensors`` for cf and h); None when there is none."""
    if mode not in WEIGHTS_FILES:
        raise TranspathError(f"mode: expected one of {', '.join(WEIGHTS_FILES)}, got {mode!r}")
    for name in dict.fromkeys((f"{mode}.safetensors", WEIGHTS_FILES[mode])):
        p = Path(folder) / name
        if p.is_file():
            return p
    return None


def shipped_weights_path(mode: str, corner_cutting: bool = True) -> Path:
    """Where the weights shipped with the package for ``mode`` live (may not exist).

    Without corner cutting, a file trained under that rule (``<name>_nocc.safetensors``,
    e.g. ``ppm_nocc.safetensors``) is preferred when the package has one.
    """
    if mode not in WEIGHTS_FILES:
        raise TranspathError(f"mode: expected one of {', '.join(WEIGHTS_FILES)}, got {mode!r}")
    folder = Path(str(resources.files("transpath"))) / "pretrained"
    path = folder / WEIGHTS_FILES[mode]
    if not corner_cutting:
        nocc = path.with_name(path.stem + "_nocc" + path.suffix)
        if nocc.is_file():
            return nocc
    return path


def load_planner_model(mode: str, weights: str | Path | None = None, *,
                       corner_cutting: bool = True) -> tuple[Any, dict[str, Any], str]:
    """Load the network for ``mode`` ('ppm', 'cf' or 'h').

    ``weights``: None = the weights shipped with the package for the move rule
    ``corner_cutting`` (:func:`shipped_weights_path`), ``"official"`` = the
    official TransPath weights (after ``transpath weights fetch-official``; 'ppm' and
    'cf' only), or a path to a transpath ``.safetensors`` file. Returns ``(model,
    metadata, source)`` with ``source`` a short description. Raises
    :class:`TranspathError` with a hint when the file is missing or of another mode.
    """
    from transpath.nn.weights import load_weights

    if weights is None:
        path = shipped_weights_path(mode, corner_cutting)
        if not path.is_file():
            raise TranspathError(
                f"no shipped weights for mode {mode!r}: {path} is missing. Train and export "
                f"your own (`transpath train --mode {mode} ...` then `transpath export`) and "
                "pass --weights FILE" + (", or use --weights official after `transpath "
                                         "weights fetch-official`" if mode != "h" else ""))
        model, meta = load_weights(path)
        source = f"shipped {path.name}"
    elif str(weights) == "official":
        if mode == "h":
            raise TranspathError("weights 'official': the official TransPath release has no "
                                 "h* model (only ppm and cf); pass a weights file")
        from transpath.nn.official import load_official

        model, meta = load_official(mode)
        source = f"official {mode}"
    else:
        path = Path(weights)
        if path.is_dir():
            raise TranspathError(f"weights: {str(path)!r} is a folder, not a weights file "
                                 "(pass a .safetensors file)")
        if not path.is_file():
            raise TranspathError(f"weights: no such file {str(path)!r}")
        model, meta = load_weights(path)
        source = str(path)
    got = getattr(getattr(model, "config", None), "mode", None)
    if not serves_mode(got, mode):
        raise TranspathError(f"weights {source}: the network predicts {got!r} maps, but this "
                             f"planner needs a {mode!r} network")
    return model, dict(meta), source


def check_network_memory(config: Any, height: int, width: int, batch: int = 1) -> None:
    """Refuse, before allocating, a grid whose attention maps would not fit in memory.

    The transformer attends over all (H / 2**n_downsample) x (W / 2**n_downsample)
    bottleneck cells: its score matrices take tokens**2 x heads x 4 bytes per map.
    Raises :class:`TranspathError` when that exceeds half the physical memory.
    """
    if not getattr(config, "n_transformer_blocks", 0):
        return
    tokens = (height // config.divisor) * (width // config.divisor)
    need = float(tokens) ** 2 * config.n_heads * 4 * max(1, batch)
    from transpath.search import physical_memory

    limit = physical_memory() / 2 or 8 * 2**30
    if need > limit:
        side = int((limit / (config.n_heads * 4)) ** 0.25) * config.divisor
        raise TranspathError(
            f"grid {height}x{width}: the network's attention over {tokens:,} cells would need "
            f"about {need / 2**30:.0f} GiB (limit {limit / 2**30:.0f} GiB, half this machine's "
            f"memory); maps up to about {side}x{side} cells fit. Plan this map with a "
            "non-learned algorithm (astar, wastar) or on a downscaled copy")


def serves_mode(model_mode: str | None, mode: str | None) -> bool:
    """Whether a network of ``model_mode`` gives the ``mode`` map (one of its heads)."""
    from transpath.nn.model import MODE_HEADS

    return mode is not None and mode in MODE_HEADS.get(str(model_mode), ())


def default_device() -> str:
    import torch

    return "cuda" if torch.cuda.is_available() else "cpu"


def check_device(device: str) -> None:
    import torch

    try:
        dev = torch.device(device)
    except (RuntimeError, TypeError):
        raise TranspathError(f"--device: unknown torch device {device!r}") from None
    if dev.type == "cuda" and not torch.cuda.is_available():
        raise TranspathError(f"--device {device}: CUDA is not available on this machine")


#: Accepted ``precision`` values of the networks' inference; ``'auto'`` picks bf16 where
#: the hardware computes it natively (:func:`transpath.nn.model.native_bf16`).
INFERENCE_PRECISIONS: tuple[str, ...] = ("fp32", "bf16", "auto")
#: the default of every entry point (Planner, plan, evaluate*, demo, serve): fp32, the
#: exact reference; bf16 and auto are opt-in
DEFAULT_PRECISION = "fp32"


def resolve_precision(precision: str, device: str | None = None) -> str:
    """``'fp32'`` or ``'bf16'`` for ``precision`` on ``device`` (None: the default device).

    ``'auto'`` = bf16 autocast where the hardware has native bf16 (CUDA with bf16
    support; a CPU with AVX512-BF16 or AMX), else fp32. On this project's CPU
    (1 thread, batch 64, 64x64) bf16 runs the paper network ~1.8x faster than fp32
    (~3x with channels_last) with outputs within 0.02 and the same planning quality
    on 128 test tasks with the official weights (benchmarks/planner_inference.py);
    fp32 is the exact reference.
    """
    from transpath.nn.model import native_bf16

    if precision not in INFERENCE_PRECISIONS:
        raise TranspathError(f"precision: expected one of {', '.join(INFERENCE_PRECISIONS)}, "
                             f"got {precision!r}")
    if precision != "auto":
        return precision
    return "bf16" if native_bf16(str(device or default_device())) else "fp32"


class NetworkRunner:
    """A network ready for inference: ``model`` (a :class:`transpath.nn.model.TransPathNet`)
    on ``device`` in ``precision`` ('fp32' or 'bf16'), run through ``engine`` ('torch',
    'openvino' or 'onnxruntime', :mod:`transpath.nn.engines`), ``batch_size`` grids of 64x64
    cells' worth per call; ``channels_last`` memory format (torch engine only).
    :meth:`predict` gives one head's map (``mode``: 'ppm', 'cf', 'h' or 'cost')."""

    def __init__(self, model: Any, *, device: str, precision: str, batch_size: int,
                 channels_last: bool, engine: str = "torch"):
        self.device = device
        self.precision = precision
        self.batch_size = int(batch_size)
        self.channels_last = bool(channels_last)
        self.engine = engine
        self.model = model.to(device).eval()
        if self.channels_last:
            import torch

            self.model = self.model.to(memory_format=torch.channels_last)
        self._runner: Any = None

    def autocast(self) -> contextlib.AbstractContextManager:
        """bf16 autocast for precision 'bf16', else nothing."""
        import torch

        if self.precision == "bf16":
            dev = "cuda" if str(self.device).startswith("cuda") else "cpu"
            return torch.autocast(device_type=dev, dtype=torch.bfloat16)
        return contextlib.nullcontext()

    def engine_runner(self) -> Any:
        """The non-torch engine's runner, built (ONNX export + compile) on first use."""
        if self._runner is None:
            import copy

            import torch

            from transpath.nn.engines import make_runner

            m = copy.deepcopy(self.model).to(memory_format=torch.contiguous_format)
            self._runner = make_runner(m, self.engine, self.precision)
        return self._runner

    def predict(self, mode: str, grids: np.ndarray, starts: np.ndarray, goals: np.ndarray
                ) -> tuple[np.ndarray, float]:
        """The ``mode`` head for (N, H, W) grids of one shape and (N, 2) starts / goals:
        ((N, H, W) float32 maps, network seconds). h is returned in cells (the residual
        head plus the octile distance)."""
        maps, seconds = self.predict_heads((mode,), grids, starts, goals)
        return maps[mode], seconds

    def predict_heads(self, modes: Sequence[str], grids: np.ndarray, starts: np.ndarray,
                      goals: np.ndarray) -> tuple[dict[str, np.ndarray], float]:
        """Several heads of one network from one forward pass (e.g. a ``field`` network's
        ``('cf', 'h')``): ({mode: (N, H, W) float32 maps}, network seconds); as
        :meth:`predict` otherwise."""
        import torch

        from transpath.grid import octile_map
        from transpath.nn.model import h_is_residual, h_scale, heads, make_input, residual_scale

        n, h, w = grids.shape
        div = int(self.model.config.divisor)
        net_mode = self.model.config.mode
        residual = h_is_residual(net_mode)  # the h head is a residual over octile
        channels = [heads(net_mode).index(m) for m in modes]
        ph, pw = -(-h // div) * div, -(-w // div) * div
        if (ph, pw) != (h, w):
            padded = np.ones((n, ph, pw), dtype=bool)
            padded[:, :h, :w] = grids
        else:
            padded = grids
        out = {m: np.empty((n, h, w), dtype=np.float32) for m in modes}
        seconds = 0.0
        scale = (residual_scale if residual else h_scale)(ph, pw)
        # keep a call's activations bounded: at most batch_size 64x64 grids' worth of cells
        step = max(1, min(self.batch_size, (self.batch_size * 64 * 64) // (ph * pw)))
        check_network_memory(self.model.config, ph, pw, step)
        for lo in range(0, n, step):
            hi = min(n, lo + step)
            x = make_input(padded[lo:hi], starts[lo:hi], goals[lo:hi], net_mode)
            t0 = time.perf_counter()
            x = x.to(self.device)
            if self.channels_last and self.engine == "torch":
                x = x.contiguous(memory_format=torch.channels_last)
            if self.engine != "torch":
                y = self.engine_runner()(x.numpy())[:, :, :h, :w]
            else:
                # no_grad, not inference_mode: the model caches tensors (coordinate grids)
                # that must stay usable by later autograd (training) calls
                with torch.no_grad(), self.autocast():
                    y = self.model(x)
                y = y.float().cpu().numpy()[:, :, :h, :w]
            seconds += time.perf_counter() - t0
            for m, c in zip(modes, channels, strict=True):
                ym = y[:, c]
                if m == "h":
                    ym = ym * scale
                    if residual:  # a residual over the octile distance
                        ym += np.stack([octile_map((h, w), g) for g in goals[lo:hi]])
                out[m][lo:hi] = ym
        return out, seconds
