"""The grid and move model.

A grid is a 2-D numpy array of ``bool`` indexed ``(row, col)``; ``True`` marks a
blocked cell. Moves are 8-connected: the four cardinal moves cost 1, the four
diagonal moves cost sqrt(2).

Two corner-cutting rules are supported everywhere through the
``corner_cutting`` flag:

* ``corner_cutting=True`` (the TransPath paper's rule, the library default):
  a diagonal move only needs its target cell free; it may pass between two
  blocked cells.
* ``corner_cutting=False`` (the MovingAI / GPPC rule): a diagonal move also
  needs both orthogonally adjacent cells free.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from transpath.errors import TranspathError

SQRT2 = math.sqrt(2.0)

#: The 8 moves as (d_row, d_col), cardinal first; index order is used by kernels.
MOVES = np.array(
    [(-1, 0), (1, 0), (0, -1), (0, 1), (-1, -1), (-1, 1), (1, -1), (1, 1)], dtype=np.int64
)
#: Cost of each move in :data:`MOVES`.
MOVE_COSTS = np.array([1.0, 1.0, 1.0, 1.0, SQRT2, SQRT2, SQRT2, SQRT2], dtype=np.float64)

Cell = tuple[int, int]


def validate_grid(grid: np.ndarray, name: str = "grid") -> np.ndarray:
    """Check and normalize a grid: returns a C-contiguous 2-D ``bool`` array.

    Accepts any 2-D array whose values are 0/1 (or bool); raises
    :class:`~transpath.errors.TranspathError` (a ``ValueError``) naming ``name`` otherwise.
    """
    if (type(grid) is np.ndarray and grid.dtype == np.bool_ and grid.ndim == 2
            and grid.size and grid.flags.c_contiguous):
        return grid  # the common case, checked without copies (per-call overhead)
    arr = np.asarray(grid)
    if arr.ndim != 2:
        raise TranspathError(f"{name}: expected a 2-D array, got shape {arr.shape}")
    if arr.shape[0] == 0 or arr.shape[1] == 0:
        raise TranspathError(f"{name}: empty grid of shape {arr.shape}")
    return as_bool_cells(arr, name)


def as_bool_cells(arr: np.ndarray, name: str = "grid") -> np.ndarray:
    """Any-shape array of grid cells as C-contiguous ``bool`` (True = blocked).

    Accepts bool, or numbers that are all 0 (free) / 1 (blocked); raises
    :class:`~transpath.errors.TranspathError` (a ``ValueError``) naming ``name``
    otherwise. The one 0/1 check behind :func:`validate_grid`, the batched searches
    and the network's input encoding.
    """
    a = np.asarray(arr)
    if a.dtype != np.bool_:
        if not np.issubdtype(a.dtype, np.number):
            raise TranspathError(f"{name}: expected a bool or numeric array, got dtype {a.dtype}")
        if not np.all((a == 0) | (a == 1)):
            raise TranspathError(f"{name}: numeric grids must hold only 0 (free) and 1 (blocked)")
        a = a.astype(np.bool_)
    return np.ascontiguousarray(a)


def _is_integral(v: object) -> bool:
    """An int (numpy ints included) or an integral float such as 3.0; not a bool."""
    if isinstance(v, (bool, np.bool_)):
        return False
    if isinstance(v, (int, np.integer)):
        return True
    return isinstance(v, (float, np.floating)) and bool(np.isfinite(v)) and float(v).is_integer()


def validate_cell(grid: np.ndarray, cell: Sequence[int], name: str, *,
                  free: bool = True) -> Cell:
    """Check that ``cell`` = (row, col) is two integers, lies inside ``grid`` and (with
    ``free``, the default) is free: the one check of a single cell.

    Fractional values (``(0.5, 0.0)``) are refused, not truncated.

    Returns it as a tuple of Python ints; raises :class:`~transpath.errors.TranspathError`
    (a ``ValueError``) naming ``name``.
    """
    if type(cell) is tuple and len(cell) == 2 and type(cell[0]) is int and type(cell[1]) is int:
        r, c = cell  # the common case without the generic checks (per-call overhead)
    else:
        try:
            vals = list(cell)
        except TypeError:
            raise TranspathError(f"{name}: expected (row, col), got {cell!r}") from None
        if len(vals) != 2 or not all(_is_integral(v) for v in vals):
            raise TranspathError(f"{name}: expected (row, col) as two integers, got {cell!r}")
        r, c = int(vals[0]), int(vals[1])
    h, w = grid.shape
    if not (0 <= r < h and 0 <= c < w):
        raise TranspathError(f"{name} {(r, c)} is out of bounds for a grid of shape "
                             f"{grid.shape}")
    if free and grid[r, c]:
        raise TranspathError(f"{name} {(r, c)} is a blocked cell")
    return r, c


def validate_cell_map(arr: np.ndarray, shape: tuple[int, int], name: str,
                      *, low: float | None = 0.0, high: float | None = None) -> np.ndarray:
    """Check a per-cell array (heuristic, cf, PPM): shape, finite, within [low, high].

    Returns a C-contiguous float64 copy-or-view. Raises
    :class:`~transpath.errors.TranspathError` (a ``ValueError``) naming ``name``.
    """
    a = np.asarray(arr)
    if a.shape != tuple(shape):
        raise TranspathError(f"{name}: expected shape {tuple(shape)}, got {a.shape}")
    a = np.ascontiguousarray(a, dtype=np.float64)
    if not np.all(np.isfinite(a)):
        raise TranspathError(f"{name}: contains NaN or infinite values")
    if low is not None and a.min() < low:
        raise TranspathError(f"{name}: contains values below {low} (min {a.min():g})")
    if high is not None and a.max() > high:
        raise TranspathError(f"{name}: contains values above {high} (max {a.max():g})")
    return a


def octile(a: Sequence[int], b: Sequence[int]) -> float:
    """Octile distance between cells ``a`` and ``b`` given as (row, col)."""
    dr = abs(int(a[0]) - int(b[0]))
    dc = abs(int(a[1]) - int(b[1]))
    return (SQRT2 - 1.0) * min(dr, dc) + max(dr, dc)


def octile_map(shape: tuple[int, int], goal: Sequence[int]) -> np.ndarray:
    """Octile distance from every cell of a ``shape`` grid to ``goal``; float64 (H, W)."""
    rows = np.abs(np.arange(shape[0])[:, None] - int(goal[0]))
    cols = np.abs(np.arange(shape[1])[None, :] - int(goal[1]))
    lo = np.minimum(rows, cols)
    hi = np.maximum(rows, cols)
    return (SQRT2 - 1.0) * lo + hi


def can_move(grid: np.ndarray, a: Cell, b: Cell, corner_cutting: bool) -> bool:
    """Whether the single 8-connected step a → b is legal on ``grid``."""
    dr, dc = b[0] - a[0], b[1] - a[1]
    if max(abs(dr), abs(dc)) != 1:
        return False
    h, w = grid.shape
    if not (0 <= b[0] < h and 0 <= b[1] < w) or grid[b]:
        return False
    if dr != 0 and dc != 0 and not corner_cutting:
        if grid[a[0] + dr, a[1]] or grid[a[0], a[1] + dc]:
            return False
    return True


def path_cost(grid: np.ndarray, path: np.ndarray, corner_cutting: bool) -> float:
    """Cost of an 8-connected path given as (K, 2) (row, col) cells.

    Raises :class:`~transpath.errors.TranspathError` if a step is not a legal move or a
    cell is blocked.
    """
    p = np.asarray(path, dtype=np.int64)
    if p.ndim != 2 or p.shape[1] != 2 or len(p) == 0:
        raise TranspathError(f"path: expected a non-empty (K, 2) array, got shape {p.shape}")
    if grid[p[0, 0], p[0, 1]]:
        raise TranspathError(f"path: first cell {tuple(p[0])} is blocked")
    total = 0.0
    for i in range(1, len(p)):
        a = (int(p[i - 1, 0]), int(p[i - 1, 1]))
        b = (int(p[i, 0]), int(p[i, 1]))
        if not can_move(grid, a, b, corner_cutting):
            raise TranspathError(f"path: illegal step {i}: {a} -> {b}")
        total += SQRT2 if (a[0] != b[0] and a[1] != b[1]) else 1.0
    return total


# --------------------------------------------------------------------------- target scales
def h_scale(height: int, width: int) -> float:
    """Scale of the ``'h'`` mode target: the network predicts ``h*(n) / h_scale(H, W)``.

    Defined as ``4 * max(height, width)`` (256 for a 64x64 grid). The longest
    cost-to-go measured on 64x64 TMP maps built from MP mazes is about 152, so
    targets stay well inside [0, 1]; larger true values saturate at 1 (the output
    is bounded). Multiply a prediction by this value to get a cost.
    """
    return 4.0 * float(max(int(height), int(width)))


def residual_scale(height: int, width: int) -> float:
    """Scale of the residual h head (modes ``multi`` and ``field``): it predicts ``(h*(n) - octile(n)) / residual_scale``.

    ``max(height, width) / 2`` (32 for 64x64): the residual h* - octile is far smaller
    than h* itself, so this scale gives its errors the weight of the cf head's in an
    L2 loss; larger residuals (long detours in mazes) saturate at 1.
    """
    return float(max(int(height), int(width))) / 2.0


# --------------------------------------------------------------------------- resampling
#: :func:`rescale_grid` methods
RESAMPLE_METHODS: tuple[str, ...] = ("max", "fraction")


def _overlap(n_src: int, n_dst: int) -> np.ndarray:
    """(n_dst, n_src) matrix: share of source cell j inside output cell i (rows sum to n_src/n_dst)."""
    edges = np.arange(n_dst + 1) * (n_src / n_dst)
    lo = np.maximum(edges[:-1, None], np.arange(n_src)[None, :])
    hi = np.minimum(edges[1:, None], np.arange(1, n_src + 1)[None, :])
    return np.clip(hi - lo, 0.0, None)


def blocked_fraction(grid: np.ndarray, size: int | tuple[int, int]) -> np.ndarray:
    """Area share of blocked cells under each cell of a ``size`` grid laid over ``grid``.

    ``grid``: (H, W) bool, True = blocked. Returns float64 (h, w) in [0, 1].
    """
    g = validate_grid(grid).astype(np.float64)
    h, w = (size, size) if isinstance(size, int) else size
    if h < 1 or w < 1:
        raise TranspathError(f"size: must be positive, got {size}")
    mr, mc = _overlap(g.shape[0], h), _overlap(g.shape[1], w)
    area = (g.shape[0] / h) * (g.shape[1] / w)
    return np.clip((mr @ g @ mc.T) / area, 0.0, 1.0)


def rescale_grid(grid: np.ndarray, size: int | tuple[int, int], *, method: str = "max",
                 threshold: float = 0.5) -> np.ndarray:
    """Resample ``grid`` ((H, W) bool, True = blocked) to ``size`` (see the module docstring).

    ``method='max'``: blocked where any of the cell's block is blocked;
    ``'fraction'``: blocked where the blocked area share is >= ``threshold``.
    Returns (h, w) bool.
    """
    if method not in RESAMPLE_METHODS:
        raise TranspathError(f"--resample: expected one of {', '.join(RESAMPLE_METHODS)}, "
                             f"got {method!r}")
    if not 0.0 < threshold <= 1.0:
        raise TranspathError(f"--threshold: must be in (0, 1], got {threshold}")
    frac = blocked_fraction(grid, size)
    if method == "max":
        return frac > 1e-9
    return frac >= threshold - 1e-9
