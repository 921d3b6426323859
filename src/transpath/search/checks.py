"""Input checks of the searches (one place): weights, the cf floor, per-cell maps (one task
or a batch), batches of grids grouped by shape, batches of cells, and the work memory a
grid's search needs. Every error is a :class:`~transpath.errors.TranspathError` naming
the argument at fault."""

from __future__ import annotations

import math
import os
from collections.abc import Sequence

import numpy as np

from transpath.algorithms import Algorithm
from transpath.errors import TranspathError
from transpath.grid import as_bool_cells, validate_cell_map, validate_grid
from transpath.search.workspace import WORKSPACE


def check_weight(weight: float, row: Algorithm) -> float:
    """``weight`` as a float, finite, >= 0 (>= 1 for Focal Search)."""
    w = float(weight)
    if not math.isfinite(w):
        raise TranspathError(f"weight: must be finite, got {weight!r}")
    if row.queue == "focal" and w < 1.0:
        raise TranspathError(f"weight: Focal Search needs weight >= 1, got {w:g}")
    if w < 0.0:
        raise TranspathError(f"weight: must be >= 0, got {w:g}")
    return w


def check_floor(cf_floor: float) -> float:
    """WA*+CF's cf floor: a finite number > 0."""
    v = float(cf_floor)
    if not (math.isfinite(v) and v > 0.0):
        raise TranspathError(f"cf_floor: must be a finite number > 0, got {cf_floor!r}")
    return v


def check_map(arr: np.ndarray | None, shape: tuple[int, int], kind: str | None) -> np.ndarray:
    """Validate a per-cell map for ``kind`` ('h', 'cf', 'cost', 'score'); returns flat float64."""
    if kind is None:
        return np.zeros(1, np.float64)
    if arr is None:
        raise TranspathError(f"{kind}: a per-cell map of shape {shape} is required")
    low = None if kind == "score" else 0.0
    return validate_cell_map(WORKSPACE.as_float64("map", arr), shape, kind, low=low).ravel()


#: Extra bytes a cell of JPS+'s jump table takes (8 int32 jumps).
TABLE_BYTES_PER_CELL = 32

#: Bytes of work memory a search needs per grid cell (g, h, parent, state stamps, path,
#: legal moves, heap entries, move counts: measured ~68; rounded up).
BYTES_PER_CELL = 96


def physical_memory() -> int:
    """Bytes of physical memory (0 if unknown)."""
    try:
        return int(os.sysconf("SC_PAGE_SIZE")) * int(os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        return 0


def check_search_memory(height: int, width: int, extra_per_cell: int = 0) -> None:
    """Refuse, in one line, a grid whose search buffers (and ``extra_per_cell`` bytes a
    cell more, e.g. JPS+'s table) would not fit in half the memory."""
    per_cell = BYTES_PER_CELL + extra_per_cell
    need = per_cell * height * width
    limit = physical_memory() / 2 or 8 * 2**30
    if need > limit:
        side = int((limit / per_cell) ** 0.5)
        raise TranspathError(
            f"grid {height}x{width}: a search needs about {need / 2**30:.1f} GiB of work memory "
            f"(limit {limit / 2**30:.1f} GiB, half this machine's); maps up to about "
            f"{side}x{side} cells fit")


def group_grids(grids: np.ndarray | Sequence[np.ndarray], n: int
                ) -> dict[tuple[int, int], tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Group N tasks' grids by shape without copying shared grids.

    Accepts one (H, W) grid for all tasks, an (N, H, W) array (a broadcast one with
    stride 0 counts as one grid) or a list of N grids. Returns
    ``{(H, W): (task indices, unique grids (G, H, W) bool, gidx (len(tasks),))}``.
    """
    if isinstance(grids, np.ndarray) and grids.ndim in (2, 3):
        if grids.ndim == 2 or (grids.shape[0] == n and n > 0 and grids.strides[0] == 0):
            one = validate_grid(grids if grids.ndim == 2 else grids[0], "grids")
            return {one.shape: (np.arange(n), one[None], np.zeros(n, np.int64))}
        if grids.shape[0] != n:
            raise TranspathError(f"grids: expected {n} grids (one per task), got {grids.shape[0]}")
        if grids.shape[1] == 0 or grids.shape[2] == 0:
            raise TranspathError(f"grids: empty grids of shape {grids.shape[1:]}")
        return {grids.shape[1:]: (np.arange(n), as_bool_cells(grids, "grids"), np.arange(n))}
    if isinstance(grids, np.ndarray):
        raise TranspathError(f"grids: expected (H, W) or (N, H, W), got shape {grids.shape}")
    glist = list(grids)
    if len(glist) != n:
        raise TranspathError(f"grids: expected {n} grids (one per task), got {len(glist)}")
    seen: dict[int, tuple[tuple[int, int], int]] = {}
    parts: dict[tuple[int, int], tuple[list[int], list[np.ndarray], list[int]]] = {}
    for i, g in enumerate(glist):
        key = id(g)
        if key in seen:
            shape, j = seen[key]
            parts[shape][0].append(i)
            parts[shape][2].append(j)
            continue
        v = validate_grid(g, f"grids[{i}]")
        tasks, uniq, gi = parts.setdefault(v.shape, ([], [], []))
        seen[key] = (v.shape, len(uniq))
        tasks.append(i)
        gi.append(len(uniq))
        uniq.append(v)
    return {shape: (np.asarray(t, np.int64), np.stack(u), np.asarray(gi, np.int64))
            for shape, (t, u, gi) in parts.items()}


def validate_cells(ugrids: np.ndarray, gidx: np.ndarray, cells: np.ndarray, tasks: np.ndarray,
                   name: str) -> np.ndarray:
    """Check tasks' (row, col) cells (``cells[tasks]``) against their grids
    ``ugrids[gidx]``; returns flat int64 indices. Errors name ``name[task]``."""
    _, h, w = ugrids.shape
    c = np.asarray(cells)
    if not np.issubdtype(c.dtype, np.integer):
        raise TranspathError(f"{name}: expected integer (row, col) cells, got dtype {c.dtype}")
    c = c[tasks].astype(np.int64)
    r, col = c[:, 0], c[:, 1]
    bad = np.flatnonzero((r < 0) | (r >= h) | (col < 0) | (col >= w))
    if len(bad):
        i = int(bad[0])
        raise TranspathError(f"{name}[{int(tasks[i])}] {tuple(int(x) for x in c[i])} is out of "
                             f"bounds for a grid of shape {(h, w)}")
    flat = r * w + col
    blocked = np.flatnonzero(ugrids.reshape(len(ugrids), h * w)[gidx, flat])
    if len(blocked):
        i = int(blocked[0])
        raise TranspathError(f"{name}[{int(tasks[i])}] {tuple(int(x) for x in c[i])} is a "
                             "blocked cell")
    return flat


def check_maps(maps: np.ndarray | None, shape: tuple[int, int, int],
               kind: str | None) -> np.ndarray:
    """Validate a batch's per-task maps for ``kind`` (shape (N, H, W)); returns (N, H*W)
    float64 ((1, 1) zeros when the algorithm takes none)."""
    if kind is None:
        return np.zeros((1, 1), np.float64)
    if maps is None:
        raise TranspathError(f"maps: this algorithm needs per-task {kind} maps of shape {shape}")
    m = np.asarray(maps)
    if m.shape != shape:
        raise TranspathError(f"maps: expected shape {shape} ({kind}), got {m.shape}")
    m = WORKSPACE.as_float64("maps", m)
    if not np.all(np.isfinite(m)):
        raise TranspathError(f"maps: {kind} contains NaN or infinite values")
    if kind != "score" and m.min() < 0:
        raise TranspathError(f"maps: {kind} contains negative values (min {m.min():g})")
    return m.reshape(shape[0], shape[1] * shape[2])

