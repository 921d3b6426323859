"""Weights files: safetensors tensors + string metadata describing the model.

A transpath weights file is a plain ``.safetensors`` file (no pickle anywhere)
whose metadata (str -> str) holds at least:

* ``transpath_format``: format version (currently ``"1"``);
* ``config``: the :class:`~transpath.nn.model.ModelConfig` as JSON (preset name, mode...);
* ``dtype``: ``"fp32"`` or ``"fp16"`` (how the tensors are stored).

Callers add their own keys through ``extra_metadata``, e.g. ``corner_cutting``,
``data_manifest_sha256``, ``val_metrics`` (JSON), ``source`` (where the weights
came from). :func:`load_weights` always returns an fp32 model in eval mode.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Iterable
from pathlib import Path

import torch
from safetensors import SafetensorError, safe_open
from safetensors.torch import save_file

from transpath.errors import TranspathError
from transpath.io.atomic import atomic_path
from transpath.nn.model import ModelConfig, TransPathNet

FORMAT_VERSION = "1"
RESERVED_KEYS = ("transpath_format", "config", "dtype")
_DTYPES = {"fp32": torch.float32, "fp16": torch.float16}


def save_weights(
    path: str | os.PathLike[str],
    model: TransPathNet,
    config: ModelConfig | None = None,
    *,
    dtype: str = "fp32",
    extra_metadata: dict[str, object] | None = None,
) -> Path:
    """Write ``model``'s weights and config to ``path`` (.safetensors), atomically.

    ``config`` defaults to ``model.config`` and must equal it. ``dtype`` is
    ``'fp32'`` or ``'fp16'`` (half the size; outputs change by ~1e-3).
    ``extra_metadata`` values that are not strings are stored as JSON. The file
    appears complete or not at all. Returns the path.
    """
    p = Path(path)
    config = model.config if config is None else config
    if config.to_dict() != model.config.to_dict():
        raise TranspathError(f"{p}: config passed to save_weights does not match the model's")
    if dtype not in _DTYPES:
        raise TranspathError(f"{p}: dtype must be one of {sorted(_DTYPES)}, got {dtype!r}")
    metadata = {"transpath_format": FORMAT_VERSION, "config": config.to_json(), "dtype": dtype}
    for key, value in (extra_metadata or {}).items():
        if not isinstance(key, str):
            raise TranspathError(f"{p}: metadata keys must be strings, got {key!r}")
        if key in RESERVED_KEYS:
            raise TranspathError(f"{p}: metadata key {key!r} is reserved")
        metadata[key] = value if isinstance(value, str) else json.dumps(value, sort_keys=True)
    tensors = {
        k: v.detach().to("cpu", _DTYPES[dtype] if v.is_floating_point() else v.dtype)
        .contiguous().clone()
        for k, v in model.state_dict().items()
    }
    with atomic_path(p) as tmp:
        save_file(tensors, str(tmp), metadata=metadata)
    return p


def read_metadata(path: str | os.PathLike[str]) -> dict[str, str]:
    """The metadata of a transpath weights file, checked (format, config, dtype).

    Raises :class:`TranspathError` naming the file if it is missing, not a valid
    safetensors file, or not a transpath weights file.
    """
    p = Path(path)
    if not p.exists():
        raise TranspathError(f"{p}: weights file not found")
    if p.is_dir():
        raise TranspathError(f"{p}: is a folder, not a weights file (pass a .safetensors file)")
    if not p.is_file():
        raise TranspathError(f"{p}: not a regular file")
    try:
        with safe_open(str(p), framework="pt") as f:
            metadata = f.metadata()
    except (SafetensorError, OSError, ValueError) as e:
        if _looks_like_torch_checkpoint(p):
            raise TranspathError(
                f"{p}: looks like a PyTorch checkpoint (pickle), not a safetensors file; "
                "transpath never unpickles files. Official TransPath .pth files: convert them "
                "with `transpath weights fetch-official --from DIR`; a transpath run: "
                "`transpath export RUN_DIR --out FILE.safetensors`") from None
        raise TranspathError(f"{p}: not a valid safetensors file (corrupted or truncated?): {e}") \
            from None
    if not metadata or "transpath_format" not in metadata:
        raise TranspathError(f"{p}: not a transpath weights file (no transpath metadata)")
    if metadata["transpath_format"] != FORMAT_VERSION:
        raise TranspathError(
            f"{p}: unsupported transpath_format {metadata['transpath_format']!r} "
            f"(this version reads {FORMAT_VERSION!r}; upgrade transpath?)"
        )
    for key in ("config", "dtype"):
        if key not in metadata:
            raise TranspathError(f"{p}: metadata lacks {key!r}")
    if metadata["dtype"] not in _DTYPES:
        raise TranspathError(f"{p}: unknown dtype {metadata['dtype']!r} in metadata")
    return dict(metadata)


def _looks_like_torch_checkpoint(p: Path) -> bool:
    """A zip archive (torch.save's format) or a raw pickle stream (protocol 2+)."""
    with open(p, "rb") as f:
        head = f.read(4)
    return head.startswith(b"PK\x03\x04") or (len(head) >= 2 and head[0] == 0x80
                                               and 2 <= head[1] <= 5)


def config_from_metadata(metadata: dict[str, str], path: str | os.PathLike[str]) -> ModelConfig:
    """Parse the ``config`` entry of a file's metadata; errors name ``path``."""
    try:
        return ModelConfig.from_dict(json.loads(metadata["config"]))
    except (json.JSONDecodeError, TranspathError, KeyError, RecursionError) as e:
        raise TranspathError(f"{path}: bad model config in metadata: {e}") from None


#: The most learnable parameters a weights file's config may ask for (400 MB in fp32;
#: the paper's network has 0.94 million): checked before any tensor is allocated.
MAX_PARAMETERS = 100_000_000


def expected_tensors(config: ModelConfig) -> dict[str, tuple[int, ...]]:
    """Name -> shape of every tensor a :class:`TransPathNet` of ``config`` holds, found
    without allocating any (the network is built on torch's ``meta`` device)."""
    return {k: tuple(v.shape) for k, v in _meta_model(config).state_dict().items()}


def _meta_model(config: ModelConfig) -> TransPathNet:
    """The network of ``config`` on torch's ``meta`` device: shapes, no storage."""
    with torch.device("meta"):
        return TransPathNet(config)


def key_mismatch(expected: Iterable[str], got: Iterable[str]) -> str | None:
    """``'missing [...], unexpected [...]'`` (five names of each at most) when the key sets
    ``expected`` and ``got`` differ, else None."""
    missing = sorted(set(expected) - set(got))
    extra = sorted(set(got) - set(expected))
    if not (missing or extra):
        return None

    def few(names: list[str]) -> str:
        return f"{names[:5]}{'...' if len(names) > 5 else ''}"

    return f"missing {few(missing)}, unexpected {few(extra)}"


def check_weights(path: str | os.PathLike[str]) -> tuple[ModelConfig, dict[str, str]]:
    """Check a weights file without building its network: ``(config, metadata)``.

    The metadata and config are checked (:func:`read_metadata`, the config's bounds in
    :data:`~transpath.nn.model.CONFIG_LIMITS`), the network's size against
    :data:`MAX_PARAMETERS`, and the file's tensor names and shapes against the config --
    all from the file's header and a network on torch's ``meta`` device, so a crafted
    file costs neither time nor memory. Raises :class:`TranspathError` naming the file.
    """
    config, metadata, _ = _checked(Path(path))
    return config, metadata


def _checked(p: Path) -> tuple[ModelConfig, dict[str, str], TransPathNet]:
    """:func:`check_weights`, also returning the checked network on the meta device."""
    metadata = read_metadata(p)
    config = config_from_metadata(metadata, p)
    meta = _meta_model(config)
    expected = {k: tuple(v.shape) for k, v in meta.state_dict().items()}
    n = sum(math.prod(shape) for shape in expected.values())
    if n > MAX_PARAMETERS:
        raise TranspathError(f"{p}: the model config asks for {n:,} parameters (at most "
                             f"{MAX_PARAMETERS:,} are accepted)")
    try:
        with safe_open(str(p), framework="pt") as f:
            mismatch = key_mismatch(expected, f.keys())
            if mismatch:
                raise TranspathError(f"{p}: tensors do not match the {config.name!r} config: "
                                     f"{mismatch}")
            for k, shape in expected.items():
                got = tuple(f.get_slice(k).get_shape())
                if got != shape:
                    raise TranspathError(
                        f"{p}: tensor {k!r} has shape {got}, the config needs {shape}")
    except (SafetensorError, OSError, RuntimeError) as e:
        raise TranspathError(f"{p}: cannot read tensors (corrupted or truncated?): {e}") from None
    return config, metadata, meta


def load_weights(path: str | os.PathLike[str]) -> tuple[TransPathNet, dict[str, str]]:
    """Load a weights file written by :func:`save_weights`.

    Returns ``(model, metadata)``: the model in eval mode with float32 weights on
    the CPU, and the file's metadata (str -> str). Everything :func:`check_weights`
    checks is checked before any tensor is allocated (every tensor the config needs is
    present with the right shape and no other tensor is), then that the values are
    finite; raises :class:`TranspathError` naming the file otherwise. The network is
    built once, on the meta device, and takes the file's tensors as they are read (no
    random initialisation to overwrite). Never unpickles anything.
    """
    p = Path(path)
    _, metadata, model = _checked(p)
    try:
        with safe_open(str(p), framework="pt") as f:
            state = {k: f.get_tensor(k).to(torch.float32 if ref.is_floating_point()
                                            else ref.dtype).contiguous()
                     for k, ref in model.state_dict().items()}
    except (SafetensorError, OSError, RuntimeError) as e:
        raise TranspathError(f"{p}: cannot read tensors (corrupted or truncated?): {e}") from None
    if not all(torch.isfinite(t).all() for t in state.values() if t.is_floating_point()):
        raise TranspathError(f"{p}: weights contain NaN or infinite values")
    model.load_state_dict(state, strict=True, assign=True)
    return model.eval(), metadata
