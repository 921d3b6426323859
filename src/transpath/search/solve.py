"""One entry for the classic algorithms by name: what ``transpath solve --algorithm`` and
:func:`solve` run.

``solve(grid, start, goal, algorithm)`` with ``algorithm`` one of :data:`SOLVE_ALGORITHMS`:
``astar``, ``wastar`` (f = g + w * octile), ``focal`` (Focal Search), ``gbfs``,
``dijkstra`` (a full single-source search), ``theta`` (Theta*, any-angle), ``jps``
(Jump Point Search: optimal, the cost of ``astar``) and ``jps_plus`` (JPS+: JPS on a
jump table built once per map). Each is also a planner name of
:data:`transpath.algorithms.PLANNERS`, whose row says which algorithm it runs and
whether it takes the weight.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from transpath.algorithms import ALGORITHMS, PLANNERS, SOLVE_ALGORITHMS
from transpath.errors import TranspathError
from transpath.search.paths import goal_closeness
from transpath.search.result import SearchResult
from transpath.search.single import run_one


def solve(grid: np.ndarray, start: Sequence[int], goal: Sequence[int], algorithm: str = "astar",
          *, weight: float | None = None, corner_cutting: bool = True,
          return_expanded: bool = False, score: np.ndarray | None = None) -> SearchResult:
    """Run one of :data:`SOLVE_ALGORITHMS` on ``grid`` ((H, W) bool, True = blocked).

    ``start``/``goal`` are (row, col). ``weight``: WA* / Focal weight (default 2).
    ``score``: the focal/gbfs secondary score (higher = better); defaults to
    :func:`goal_closeness` (a learned PPM map plugs in here). Returns a
    :class:`~transpath.search.SearchResult`.

    ``dijkstra`` runs a full single-source Dijkstra from ``start``: cost is the
    distance to ``goal``, expansions the number of settled cells (every cell
    reachable from ``start``), the path is read off the distance field. ``theta``
    (Theta*, any-angle) returns the path's turning points and its Euclidean length.
    ``jps`` (Jump Point Search) returns A*'s cost; its expansions are the jump points
    expanded, ``scanned`` the cells its jumps stepped onto; ``jps_plus`` the same on
    the map's precomputed jump table (kept while the same map is solved again).
    """
    alg = getattr(algorithm, "value", algorithm)
    if alg not in SOLVE_ALGORITHMS:
        raise TranspathError(f"algorithm: expected one of {', '.join(SOLVE_ALGORITHMS)}, "
                             f"got {algorithm!r}")
    kind = PLANNERS[alg]
    row = ALGORITHMS[kind.algorithm]
    cell_map = None
    if row.map == "score":
        cell_map = goal_closeness(np.shape(grid), goal) if score is None else score
    return run_one(row.name, grid, start, goal, cell_map,
                   weight=weight if kind.takes_weight else None, corner_cutting=corner_cutting,
                   return_expanded=return_expanded)
