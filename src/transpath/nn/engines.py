"""Inference engines a :class:`~transpath.planning.planners.Planner` can run its network on.

* ``torch`` (default): the module itself (eager; bf16 autocast and channels-last as the
  planner asks).
* ``openvino``: the network exported to ONNX (:func:`transpath.nn.onnx.export_onnx`) and
  compiled by OpenVINO for the CPU with dynamic batch, height and width; the planner's
  precision becomes OpenVINO's inference precision (``bf16`` runs on AMX where the CPU has
  it). ``pip install openvino onnx``.
* ``onnxruntime``: the same ONNX file on ONNX Runtime's CPU provider, fp32.
  ``pip install onnxruntime onnx``.
* ``auto``: the fastest of them that is installed, on the CPU (:func:`resolve_engine`):
  onnxruntime, then openvino, then torch; torch on a GPU.

Why torch stays the default (issue 27, measured in session 13, `benchmarks/
inference_engines.py`, 1 thread): ONNX Runtime fp32 runs the shipped ppm at 1.9x torch
fp32's maps/s at 64x64 batch 64 (2.6x at batch 1, 3.0x on a 512x512 map) with PPMs within
2e-6 of torch's, and OpenVINO fp32 at 1.5x / 1.9x / 3.5x. But a default that follows what
happens to be installed would make a run's expansions depend on the machine's optional
packages (a 1e-6 PPM difference can reorder GBFS's ties), and the ONNX export costs ~2 s per
network and process on first use, more than a one-off CLI query spends in the network. So
``engine='auto'`` (``--engine auto``) is one argument away for long runs, and the reference
numbers stay torch's.

``benchmarks/inference_engines.py`` measures them side by side (maps/s and the largest
PPM difference to torch fp32); docs/results has the numbers. A runner takes the float32
network input (B, C, H, W) as a numpy array and returns the float32 output
(B, heads, H, W).
"""

from __future__ import annotations

import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from transpath.errors import TranspathError

ENGINES: tuple[str, ...] = ("torch", "openvino", "onnxruntime", "auto")
#: ``engine='auto'``'s order of preference on the CPU (measured: see the module docstring)
AUTO_ORDER: tuple[str, ...] = ("onnxruntime", "openvino")
Runner = Callable[[np.ndarray], np.ndarray]


def check_engine(engine: str) -> str:
    """``engine`` if it is one of :data:`ENGINES`, else a one-line error."""
    if engine not in ENGINES:
        raise TranspathError(f"engine: expected one of {', '.join(ENGINES)}, got {engine!r}")
    return engine


def resolve_engine(engine: str, device: str | None = "cpu") -> str:
    """``engine`` itself, or for ``'auto'`` the first of :data:`AUTO_ORDER` whose package (same
    name; and onnx, for the export) is installed when ``device`` is the CPU, else ``'torch'``."""
    import importlib.util

    check_engine(engine)
    if engine != "auto":
        return engine
    if str(device or "cpu") != "cpu" or importlib.util.find_spec("onnx") is None:
        return "torch"
    for name in AUTO_ORDER:
        if importlib.util.find_spec(name) is not None:
            return name
    return "torch"


def _onnx_bytes(model: Any) -> bytes:
    """The model as an ONNX file's bytes (exported through a temporary folder)."""
    from transpath.nn.onnx import export_onnx

    with tempfile.TemporaryDirectory(prefix="transpath-onnx-") as folder:
        return export_onnx(model, Path(folder) / "model.onnx").read_bytes()


def make_runner(model: Any, engine: str, precision: str = "fp32", threads: int | None = None
                ) -> Runner:
    """A callable running ``model`` (a TransPathNet on the CPU) on ``engine``."""
    check_engine(engine)
    if engine in ("torch", "auto"):
        raise TranspathError(f"make_runner: engine {engine!r}: the torch engine runs the "
                             "module directly; resolve 'auto' first (resolve_engine)")
    import torch

    n = int(threads or torch.get_num_threads())
    if engine == "openvino":
        try:
            import openvino as ov
        except ImportError:
            raise TranspathError("engine openvino: pip install openvino onnx") from None
        core = ov.Core()
        compiled = core.compile_model(core.read_model(_onnx_bytes(model)), "CPU", {
            "INFERENCE_NUM_THREADS": n, "PERFORMANCE_HINT": "LATENCY",
            "INFERENCE_PRECISION_HINT": "bf16" if precision == "bf16" else "f32"})
        return lambda x: np.asarray(compiled([np.ascontiguousarray(x, np.float32)])[0])
    try:
        import onnxruntime as ort
    except ImportError:
        raise TranspathError("engine onnxruntime: pip install onnxruntime onnx") from None
    opts = ort.SessionOptions()
    opts.intra_op_num_threads = n
    opts.inter_op_num_threads = 1
    sess = ort.InferenceSession(_onnx_bytes(model), opts, providers=["CPUExecutionProvider"])
    return lambda x: sess.run(None, {"x": np.ascontiguousarray(x, np.float32)})[0]
