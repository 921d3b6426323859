"""Compiling the kernels before a timed run: :func:`warmup`."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from transpath.algorithms import algorithm
from transpath.search.batch import ALGORITHMS, search_batch
from transpath.search.single import dijkstra, line_of_sight, run_one, theta_path_cells


def warmup(algorithms: Sequence[str] | None = None) -> None:
    """Compile (or load from numba's cache) the kernels of ``algorithms`` (names or
    aliases of :data:`ALGORITHMS`; None: all of them, plus Dijkstra and line of sight)
    on a tiny grid, single calls and batches alike, so that a timed run after it
    includes no compilation. Each algorithm compiles only its own kernels (its first
    use without a warm cache takes seconds to a minute, see ``search._jit``)."""
    names = ALGORITHMS if algorithms is None else tuple(
        dict.fromkeys(algorithm(a).name for a in algorithms))
    grid = np.zeros((3, 3), bool)
    grid[1, 1] = True
    ones = np.ones((3, 3))
    for name in names:
        m = None if algorithm(name).map is None else ones
        # single calls and the batch kernel (separate compiled functions); the corner
        # rule and return_expanded are run-time arguments: one compilation serves all
        run_one(name, grid, (0, 0), (2, 2), m, return_expanded=True)
        search_batch(name, grid[None], np.array([[0, 0]]), np.array([[2, 2]]),
                     None if m is None else m[None], return_expanded=True)
    if algorithms is None:
        dijkstra(grid, (0, 0))
        line_of_sight(grid, (0, 0), (2, 2))
        theta_path_cells(grid, np.array([[0, 0], [2, 1]]))
