"""What a search returns: :class:`SearchResult` (and building one from a kernel's output)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SearchResult:
    """Outcome of one search.

    ``path``: (K, 2) int64 (row, col) cells from start to goal (Theta*: the turning
    points only); shape (0, 2) if not found. ``cost``: path cost (``math.inf`` if
    not found). ``expansions``: see the package docstring. ``expanded``: (H, W) bool
    mask of expanded cells when requested, else ``None``. ``scanned``: JPS only, the
    cells its jumps stepped onto (package docstring); ``None`` for the other algorithms.
    """

    found: bool
    path: np.ndarray
    cost: float
    expansions: int
    expanded: np.ndarray | None = None
    scanned: int | None = None


def make_result(found: bool, cost: float, exps: int, flat_path: np.ndarray, width: int,
                expanded: np.ndarray | None, scanned: int | None = None) -> SearchResult:
    """A :class:`SearchResult` from a kernel's flat path (cell indices of a grid ``width``
    cells wide)."""
    path = np.empty((len(flat_path), 2), np.int64)
    np.divmod(flat_path, width, out=(path[:, 0], path[:, 1]))
    return SearchResult(bool(found), path, float(cost) if found else math.inf, int(exps), expanded,
                        None if scanned is None else int(scanned))
