"""The official TransPath weights (AIRI-Institute/TransPath, MIT licence), ported.

:func:`fetch_official` downloads (or copies from a local folder) the two official
PyTorch state dicts, verifies their sha256, loads them with
``torch.load(weights_only=True)`` only, checks that they hold exactly the expected
158 tensors, and converts them into transpath ``'paper'`` preset weights files:

* ``focal.pth`` (the official "f" mode) -> mode ``'ppm'``: ``official-ppm.safetensors``
* ``cf.pth``    (the official "k" mode) -> mode ``'cf'``:  ``official-cf.safetensors``

The conversion is one-to-one: 156 learned tensors keep their names; the two fixed
coordinate grids (``pos.grid``, ``decoder_pos.grid``, 8x8x4) are checked against
the grid transpath recomputes and dropped. The ported models reproduce the official
code's predictions to float32 precision.

The official weights were trained on 64x64 maps; on larger grids they run through
the same resolution-independent positional embedding (coordinates normalised to
[0, 1] over the actual feature-map size), which is an extrapolation.

Files go to a user cache folder: ``$TRANSPATH_CACHE/weights`` if that variable is
set, else ``$XDG_CACHE_HOME/transpath/weights`` or ``~/.cache/transpath/weights``.
"""

from __future__ import annotations

import os
import pickle
import tempfile
from pathlib import Path

import torch

from transpath.errors import TranspathError
from transpath.io.atomic import made_folder
from transpath.io.cache import user_cache_dir
from transpath.io.download import copy_verified, download_verified, fetch_folders
from transpath.nn.model import ModelConfig, TransPathNet, coordinate_grid
from transpath.nn.weights import key_mismatch, load_weights, save_weights

OFFICIAL_REPO = "AIRI-Institute/TransPath"
OFFICIAL_COMMIT = "7e471c8981ac96996eb5806083b9539477c631a0"
OFFICIAL_BASE_URL = f"https://github.com/{OFFICIAL_REPO}/raw/{OFFICIAL_COMMIT}/weights/"
#: official file name -> (transpath mode, sha256)
OFFICIAL_FILES: dict[str, tuple[str, str]] = {
    "focal.pth": ("ppm", "11a8d21bb030cc469b18753a03fa83599d9bade56b41c5f7219a514c55cf8e39"),
    "cf.pth": ("cf", "41a1e05a55d3102fc14385ab7e052114f799ff3eb285eac69dc0f77dafb15e0a"),
}
#: the fixed coordinate grids stored in the official files (not learned)
_GRID_KEYS = ("pos.grid", "decoder_pos.grid")
_LICENSE = "MIT License, Copyright (c) 2024 AI Research (AIRI-Institute/TransPath)"


def cache_dir() -> Path:
    """Folder holding the converted official weights (see the module docstring)."""
    return user_cache_dir("weights")


def official_weights_path(mode: str, dest: str | os.PathLike[str] | None = None) -> Path:
    """Path of the converted official weights for ``mode`` ('ppm' or 'cf')."""
    if mode not in ("ppm", "cf"):
        raise TranspathError(f"official weights exist for modes 'ppm' and 'cf', not {mode!r}")
    return (Path(dest) if dest is not None else cache_dir()) / f"official-{mode}.safetensors"


def load_official(
    mode: str, dest: str | os.PathLike[str] | None = None
) -> tuple[TransPathNet, dict[str, str]]:
    """Load the ported official model for ``mode`` ('ppm' or 'cf'): (model, metadata).

    Raises :class:`TranspathError` telling the user to run
    ``transpath weights fetch-official`` if the file is absent.
    """
    path = official_weights_path(mode, dest)
    if not path.is_file():
        raise TranspathError(
            f"{path}: official {mode!r} weights not found; run `transpath weights fetch-official`"
        )
    return load_weights(path)


def _load_state_dict(path: Path, name: str) -> dict[str, torch.Tensor]:
    """``torch.load(weights_only=True)`` and check it is a flat dict of tensors."""
    try:
        obj = torch.load(path, map_location="cpu", weights_only=True)
    except (pickle.UnpicklingError, RuntimeError, EOFError, ValueError, AttributeError,
            ImportError, TypeError) as e:
        first = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        raise TranspathError(
            f"{name}: refused to load: not a plain PyTorch state_dict of tensors ({first})"
        ) from None
    if not isinstance(obj, dict) or not all(
        isinstance(k, str) and isinstance(v, torch.Tensor) for k, v in obj.items()
    ):
        raise TranspathError(f"{name}: not a state_dict mapping names to tensors")
    return dict(obj)


def convert_official_state_dict(
    state: dict[str, torch.Tensor], mode: str, name: str = "state_dict"
) -> TransPathNet:
    """Map an official state dict onto a transpath ``'paper'`` model for ``mode``.

    Checks that the keys and shapes are exactly the official architecture's and
    that the two fixed coordinate grids are the expected ones; raises
    :class:`TranspathError` naming ``name`` otherwise. Returns the model (eval mode).
    """
    model = TransPathNet(ModelConfig.preset("paper", mode))
    expected = {k: tuple(v.shape) for k, v in model.state_dict().items()}
    for k in _GRID_KEYS:
        expected[k] = (1, 8, 8, 4)
    mismatch = key_mismatch(expected, state)
    if mismatch:
        raise TranspathError(f"{name}: not the official TransPath architecture: {mismatch}")
    for k, shape in expected.items():
        t = state[k]
        if tuple(t.shape) != shape:
            raise TranspathError(
                f"{name}: tensor {k!r} has shape {tuple(t.shape)}, expected {shape}"
            )
        if not t.is_floating_point() or not torch.isfinite(t).all():
            raise TranspathError(f"{name}: tensor {k!r} is not finite floating point")
    grid = coordinate_grid(8, 8)
    for k in _GRID_KEYS:
        if not torch.allclose(state[k].float(), grid, atol=1e-6):
            raise TranspathError(f"{name}: {k!r} is not the fixed coordinate grid")
    learned = {k: v.float() for k, v in state.items() if k not in _GRID_KEYS}
    model.load_state_dict(learned, strict=True)
    return model.eval()


def fetch_official(
    dest: str | os.PathLike[str] | None = None,
    from_dir: str | os.PathLike[str] | None = None,
    progress: bool = True,
    *,
    base_url: str = OFFICIAL_BASE_URL,
    timeout: float = 60.0,
) -> dict[str, Path]:
    """Fetch, verify and convert the official weights; returns {mode: path}.

    Downloads ``focal.pth`` and ``cf.pth`` from ``base_url`` (the official
    repository at commit ``7e471c8``), or copies them from ``from_dir``; checks
    their sha256, loads them with ``torch.load(weights_only=True)``, converts them
    (:func:`convert_official_state_dict`) and writes ``official-ppm.safetensors``
    and ``official-cf.safetensors`` into ``dest`` (default :func:`cache_dir`).
    Both files are checked before either is written: on any failure nothing is
    written to ``dest``. Raises :class:`TranspathError` naming the file at fault.
    """
    out_dir, src_dir = fetch_folders(dest, cache_dir(), from_dir)  # before the work
    models: dict[str, tuple[TransPathNet, str, str]] = {}
    with tempfile.TemporaryDirectory(prefix="transpath-official-") as tmp:
        for fname, (mode, sha) in OFFICIAL_FILES.items():
            local = Path(tmp) / fname
            if src_dir is not None:
                origin = str(src_dir / fname)
                copy_verified(src_dir / fname, local, sha)
            else:
                origin = base_url.rstrip("/") + "/" + fname
                download_verified(origin, local, sha, progress=progress, timeout=timeout)
            state = _load_state_dict(local, origin)
            models[mode] = (convert_official_state_dict(state, mode, origin), fname, sha)
    paths = {}
    with made_folder(out_dir, f"--dest {out_dir}"):
        for mode, (model, fname, sha) in models.items():
            paths[mode] = save_weights(
                official_weights_path(mode, out_dir), model, dtype="fp32",
                extra_metadata={
                    "source": f"official {OFFICIAL_REPO}@{OFFICIAL_COMMIT} weights/{fname}",
                    "source_sha256": sha,
                    "license": _LICENSE,
                    "corner_cutting": "true",
                    "trained_on": "TransPath TMP dataset, 64x64 maps",
                },
            )
    return paths
