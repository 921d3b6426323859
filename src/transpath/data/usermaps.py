"""A TMP-style dataset from the user's own ``.map`` files (``--source maps``).

Each base map of the dataset is a ``size x size`` map (the build's ``map_size``: 64 by
default, or 128) cut from one of the user's maps:

* ``tiles``: a window at a random offset, at the map's own scale (maps smaller
  than ``size`` a side are first resampled up to ``size``);
* ``rescale``: a random square window of side ``size`` ... min(H, W) resampled to ``size`` with
  conservative ``max`` resampling (:func:`transpath.grid.rescale_grid`: every wall
  survives), so a large map is also seen whole and at intermediate scales;
* ``both`` (default): half of each.

A window is kept when its largest free 8-connected region holds at least 64 cells
(else another is drawn; a map with none is refused up front). Base maps cycle over the
files in sorted order, so every file contributes about equally; the draws are seeded by
(seed, split, base map), so the bytes depend only on the files and the arguments. The
val and test windows come from the same files as the training windows: to measure
held-out maps, keep some files out of the build and evaluate on them
(``transpath evaluate-ood --maps ...``).

Arrays are ``bool`` indexed ``(map, row, col)``, ``True`` = blocked.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy import ndimage

from transpath.errors import TranspathError
from transpath.grid import rescale_grid

MAP_MODES: tuple[str, ...] = ("both", "tiles", "rescale")
SIZE = 64
MIN_FREE = 64
_SPLIT = {"train": 1, "val": 2, "test": 3}
_TRIES = 64


def expand_map_args(items: list[str]) -> list[Path]:
    """The ``.map`` files named by ``--maps``: files, and folders (their ``*.map`` files,
    sorted); raises ``TranspathError`` naming a missing path or an empty folder."""
    out: list[Path] = []
    for item in items:
        p = Path(item)
        if p.is_dir():
            found = sorted(p.glob("*.map"))
            if not found:
                raise TranspathError(f"--maps: folder {item} holds no .map files")
            out.extend(found)
        elif p.is_file():
            out.append(p)
        else:
            raise TranspathError(f"--maps: no such file or folder: {item}")
    return sorted(dict.fromkeys(p.resolve() for p in out))


def _largest_free(grid: np.ndarray) -> int:
    labels, n = ndimage.label(~grid, structure=np.ones((3, 3), dtype=bool))
    if n == 0:
        return 0
    return int(np.bincount(labels.ravel())[1:].max())


def _window(grid: np.ndarray, rng: np.random.Generator, mode: str, size: int = SIZE
            ) -> np.ndarray:
    h, w = grid.shape
    if min(h, w) < size:
        grid = rescale_grid(grid, (max(h, size), max(w, size)))
        h, w = grid.shape
    side = size if mode == "tiles" else int(rng.integers(size, min(h, w) + 1))
    r = int(rng.integers(0, h - side + 1))
    c = int(rng.integers(0, w - side + 1))
    win = grid[r:r + side, c:c + side]
    return win if side == size else rescale_grid(win, size)


def user_map_split(files: list[Path], split: str, n_base: int, seed: int, mode: str,
                   size: int = SIZE) -> tuple[np.ndarray, np.ndarray]:
    """``n_base`` ``size x size`` maps of ``split`` drawn from ``files`` (see the module
    docstring).

    Returns (maps (n_base, size, size) bool, file index of each map (n_base,) int64)."""
    from transpath.io import read_map

    if mode not in MAP_MODES:
        raise TranspathError(f"--map-mode: expected one of {', '.join(MAP_MODES)}, got {mode!r}")
    grids = []
    for f in files:
        g = read_map(f)
        if _largest_free(g) < MIN_FREE:
            raise TranspathError(f"--maps: {f}: no free region of {MIN_FREE} cells")
        grids.append(g)
    out = np.empty((n_base, size, size), dtype=bool)
    src = np.arange(n_base) % max(1, len(grids))
    for i in range(n_base):
        rng = np.random.default_rng([seed, _SPLIT[split], 7, i])
        m = mode if mode != "both" else ("tiles" if i % 2 == 0 else "rescale")
        for _ in range(_TRIES):
            win = _window(grids[src[i]], rng, m, size)
            if _largest_free(win) >= MIN_FREE:
                break
        else:  # fall back to the whole map, which has a large free region
            win = rescale_grid(grids[src[i]], size)
        out[i] = win
    return out, src
