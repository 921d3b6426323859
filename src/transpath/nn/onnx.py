"""ONNX export of a :class:`~transpath.nn.model.TransPathNet` (``transpath export --format onnx``).

The exported graph takes ``x``: float32 (B, 2, H, W) -- the input of
:func:`transpath.nn.model.make_input` (channel 0: 1.0 = blocked; channel 1: one-hot start
and goal, or the goal only for goal-only modes) -- and returns ``y``: float32
(B, heads, H, W), the network's maps before any planner-side scaling, the same as
``model(x)`` in fp32. Batch, height and width are dynamic (H and W multiples of
``2 ** n_downsample``). The file's metadata holds the model configuration as JSON
(``transpath_config``), so that a consumer knows the heads and the input rule.
"""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import Any

from transpath.errors import TranspathError

#: The ONNX opset of exported models (ONNX Runtime >= 1.12, OpenVINO >= 2022.1).
OPSET = 17


def export_onnx(model: Any, path: str | Path, *, opset: int = OPSET) -> Path:
    """Write ``model`` (a TransPathNet) as an ONNX file at ``path``, atomically.

    Needs the ``onnx`` package (``pip install onnx``). Returns the path.
    """
    import torch

    try:
        import onnx
    except ImportError:
        raise TranspathError("export --format onnx needs the onnx package: "
                             "pip install onnx") from None
    from transpath.io.atomic import atomic_path

    path = Path(path)
    cfg = model.config
    div = int(cfg.divisor)
    m = model.float().eval()
    x = torch.zeros(1, cfg.in_channels, 8 * div, 8 * div)
    x[0, 1, 1, 1] = 1.0
    with atomic_path(path) as tmp, warnings.catch_warnings():
        warnings.simplefilter("ignore")
        torch.onnx.export(
            m, (x,), str(tmp), input_names=["x"], output_names=["y"], opset_version=opset,
            dynamic_axes={"x": {0: "batch", 2: "height", 3: "width"},
                          "y": {0: "batch", 2: "height", 3: "width"}},
            dynamo=False)
        proto = onnx.load(str(tmp))
        entry = proto.metadata_props.add()
        entry.key, entry.value = "transpath_config", cfg.to_json()
        onnx.save(proto, str(tmp))
    return path
