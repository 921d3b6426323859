"""Inference engines a :class:`~transpath.planning.planners.Planner` can run its network on.

* ``torch`` (default): the module itself (eager; bf16 autocast and channels-last as the
  planner asks).
* ``openvino``: the network exported to ONNX (:func:`transpath.nn.onnx.export_onnx`) and
  compiled by OpenVINO for the CPU with dynamic batch, height and width; the planner's
  precision becomes OpenVINO's inference precision (``bf16`` runs on AMX where the CPU has
  it). ``pip install openvino onnx``.
* ``onnxruntime``: the same ONNX file on ONNX Runtime's CPU provider, fp32.
  ``pip install onnxruntime onnx``.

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

ENGINES: tuple[str, ...] = ("torch", "openvino", "onnxruntime")
Runner = Callable[[np.ndarray], np.ndarray]


def check_engine(engine: str) -> str:
    """``engine`` if it is one of :data:`ENGINES`, else a one-line error."""
    if engine not in ENGINES:
        raise TranspathError(f"engine: expected one of {', '.join(ENGINES)}, got {engine!r}")
    return engine


def _onnx_bytes(model: Any) -> bytes:
    """The model as an ONNX file's bytes (exported through a temporary folder)."""
    from transpath.nn.onnx import export_onnx

    with tempfile.TemporaryDirectory(prefix="transpath-onnx-") as folder:
        return export_onnx(model, Path(folder) / "model.onnx").read_bytes()


def make_runner(model: Any, engine: str, precision: str = "fp32", threads: int | None = None
                ) -> Runner:
    """A callable running ``model`` (a TransPathNet on the CPU) on ``engine``."""
    check_engine(engine)
    if engine == "torch":
        raise TranspathError("make_runner: the torch engine runs the module directly")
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
