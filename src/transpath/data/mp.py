"""The MP dataset of 32x32 maps (Bhardwaj et al. 2017, as packed by Neural A*).

Eight files ``<class>_032_moore_c8.npz``, one per map class, each with 1000 maps
split 800 / 100 / 100 (train / val / test) in ``arr_0`` / ``arr_4`` / ``arr_8``,
stored as ``(N, 32, 32)`` float32 with 1 = free, 0 = obstacle. :func:`load_mp`
converts them at this boundary to the library's convention: ``bool`` arrays
indexed ``(map, row, col)`` with ``True`` = blocked.

Origin: omron-sinicx/planning-datasets (MIT licence), maps from
mohakbhardwaj/motion_planning_datasets (BSD-3-Clause).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from transpath.errors import TranspathError
from transpath.io.atomic import made_folder
from transpath.io.cache import user_cache_dir
from transpath.io.download import (
    copy_verified,
    download_verified,
    fetch_folders,
    has_sha256,
    sha256_file,
)

#: The eight map classes, in a fixed order.
MP_CLASSES: tuple[str, ...] = (
    "alternating_gaps",
    "bugtrap_forest",
    "forest",
    "gaps_and_forest",
    "mazes",
    "multiple_bugtraps",
    "shifting_gaps",
    "single_bugtrap",
)

#: Public origin: a pinned commit of omron-sinicx/planning-datasets; ``{file}`` is the file name.
MP_URL = (
    "https://github.com/omron-sinicx/planning-datasets/raw/"
    "a982a041181ea8dec7746b351810587d304c7949/data/mpd/{file}"
)

#: sha256 of each file, keyed by file name.
MP_SHA256: dict[str, str] = {
    "alternating_gaps_032_moore_c8.npz":
        "3f105d69d68a35738084e658911c877ae09d6ce55c2ea63fa070517cd47ae35e",
    "bugtrap_forest_032_moore_c8.npz":
        "0791b86d787c4f23167b7590b58cecffc51605af08210fafaa5067d2e88318f1",
    "forest_032_moore_c8.npz":
        "6ec48417fe4d4845e4b73df4c1be0fb2c9cfaedbb456e2c54ae6f49c404361fc",
    "gaps_and_forest_032_moore_c8.npz":
        "5e70877db317fd8c1d697015d8886cf11793664e43c61fb20477d5b41bfa2775",
    "mazes_032_moore_c8.npz":
        "8153402e23dc20098d4f4135de34b5c88316b36e56f5d0c8d59410307499b426",
    "multiple_bugtraps_032_moore_c8.npz":
        "a68a2e2dc65a639b12bb1458ca256972d89859990c65b60d6fd733278e01f32c",
    "shifting_gaps_032_moore_c8.npz":
        "957512936811284f63d2bd9f2d5d533e517b87af9a4f30d8cf307b98af7302e1",
    "single_bugtrap_032_moore_c8.npz":
        "addc67d04432b60f360c275fea43f1b80b77bdb6f5590dbacaf4af532ea020a3",
}

#: Array holding each split's maps inside a file.
MP_SPLIT_KEYS: dict[str, str] = {"train": "arr_0", "val": "arr_4", "test": "arr_8"}
#: Number of maps per split in each file.
MP_SPLIT_SIZES: dict[str, int] = {"train": 800, "val": 100, "test": 100}
#: Side of an MP map.
MP_SIZE = 32

_FETCH_HINT = "run `transpath data fetch-mp` to download it"


def mp_filename(cls: str) -> str:
    """File name of map class ``cls`` (one of :data:`MP_CLASSES`)."""
    if cls not in MP_CLASSES:
        raise TranspathError(f"unknown MP class {cls!r}; expected one of {', '.join(MP_CLASSES)}")
    return f"{cls}_032_moore_c8.npz"


def default_mp_dir() -> Path:
    """Where the MP files live by default: ``$TRANSPATH_DATA``, else the user cache's ``mp``
    folder (:func:`transpath.io.cache.user_cache_dir`: ``~/.cache/transpath/mp`` by default)."""
    env = os.environ.get("TRANSPATH_DATA")
    return Path(env).expanduser() if env else user_cache_dir("mp")


def fetch_mp(dest: Path | str | None = None, from_dir: Path | str | None = None,
             progress: bool = True, base_url: str | None = None) -> Path:
    """Get the eight MP files into ``dest`` and verify each sha256; returns ``dest``.

    ``dest`` defaults to :func:`default_mp_dir`. With ``from_dir`` the files are
    copied from that local folder, otherwise downloaded from ``base_url`` (a URL
    pattern with ``{file}``, or a folder URL the file name is appended to;
    default ``$TRANSPATH_MP_URL`` or :data:`MP_URL`). Files already present with
    the right hash are skipped. Each file is written to a temporary name and
    renamed only once verified, so an interrupted run never leaves a file that
    looks complete; rerunning resumes with the missing files. Raises
    :class:`TranspathError` on a checksum mismatch (naming the file and both
    hashes) or a failed transfer.
    """
    out, src_dir = fetch_folders(dest, default_mp_dir(), from_dir, "--from-dir")
    pattern = base_url or os.environ.get("TRANSPATH_MP_URL") or MP_URL
    if "{file}" not in pattern:
        pattern = pattern.rstrip("/") + "/{file}"
    with made_folder(out, f"--dest {out}"):  # a failed first fetch leaves no empty folder
        for name, sha in MP_SHA256.items():
            target = out / name
            if has_sha256(target, sha):
                continue
            if src_dir is not None:
                copy_verified(src_dir / name, target, sha)
            else:
                download_verified(pattern.format(file=name), target, sha, progress=progress)
    return out


def mp_source_checksums(dir: Path | str | None = None) -> dict[str, str]:
    """sha256 of each MP file present in ``dir`` (file name -> hex digest), for manifests.

    Raises :class:`TranspathError` if a file is missing.
    """
    d = _mp_dir(dir)
    result = {}
    for name in MP_SHA256:
        p = d / name
        if not p.is_file():
            raise TranspathError(f"{p}: MP file missing; {_FETCH_HINT}")
        result[name] = sha256_file(p)
    return result


def load_mp(dir: Path | str | None, split: str,
            classes: Sequence[str] | None = None) -> dict[str, np.ndarray]:
    """Load one split of the MP maps: class -> ``(N, 32, 32)`` bool, ``True`` = blocked.

    ``dir`` holds the ``.npz`` files (``None``: :func:`default_mp_dir`); ``split`` is
    ``train`` (800 maps per class), ``val`` or ``test`` (100 each). Arrays are
    indexed ``(map, row, col)``. ``classes`` restricts to a subset of
    :data:`MP_CLASSES` (default: all, in that order). Raises
    :class:`TranspathError` if a file is missing, unreadable or has the wrong shape.
    """
    if split not in MP_SPLIT_KEYS:
        raise TranspathError(f"split: expected one of train, val, test, got {split!r}")
    d = _mp_dir(dir)
    key = MP_SPLIT_KEYS[split]
    want = (MP_SPLIT_SIZES[split], MP_SIZE, MP_SIZE)
    result: dict[str, np.ndarray] = {}
    for cls in (MP_CLASSES if classes is None else classes):
        p = d / mp_filename(cls)
        if not p.is_file():
            raise TranspathError(f"{p}: MP file missing; {_FETCH_HINT}")
        try:
            with np.load(p, allow_pickle=False) as z:
                if key not in z.files:
                    raise TranspathError(f"{p}: no array {key!r} ({split} maps) in the file")
                raw = z[key]
        except TranspathError:
            raise
        except Exception as e:  # zipfile/np errors on a corrupted file
            raise TranspathError(f"{p}: cannot read the file ({e}); {_FETCH_HINT}") from None
        if raw.shape != want:
            raise TranspathError(f"{p}: {key} ({split} maps) has shape {raw.shape}, expected {want}")
        free = raw == 1
        if not np.all(free | (raw == 0)):
            raise TranspathError(f"{p}: {key} ({split} maps) holds values other than 0 and 1")
        result[cls] = np.ascontiguousarray(~free)
    return result


def _mp_dir(dir: Path | str | None) -> Path:
    d = Path(dir).expanduser() if dir is not None else default_mp_dir()
    if not d.is_dir():
        raise TranspathError(f"{d}: MP folder not found; {_FETCH_HINT}")
    return d


__all__ = [
    "MP_CLASSES",
    "MP_SHA256",
    "MP_SIZE",
    "MP_SPLIT_KEYS",
    "MP_SPLIT_SIZES",
    "MP_URL",
    "default_mp_dir",
    "fetch_mp",
    "load_mp",
    "mp_filename",
    "mp_source_checksums",
]
