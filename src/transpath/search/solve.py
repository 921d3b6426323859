"""One entry for the classic algorithms by name (what ``transpath solve`` runs), and
reading a shortest path off a distance field.

``solve(grid, start, goal, algorithm)`` with ``algorithm`` one of :data:`SOLVE_ALGORITHMS`:
``astar``, ``wastar`` (f = g + w * octile), ``focal`` (Focal Search), ``gbfs``,
``dijkstra`` (a full single-source search), ``theta`` (Theta*, any-angle), ``jps``
(Jump Point Search: optimal, the cost of ``astar``) and ``jps_plus`` (JPS+: JPS on a
jump table built once per map).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from transpath.algorithms import DEFAULT_WEIGHT, SOLVE_ALGORITHMS
from transpath.errors import TranspathError
from transpath.grid import MOVE_COSTS, MOVES, can_move, octile_map

__all__ = ["DEFAULT_WEIGHT", "SOLVE_ALGORITHMS", "goal_closeness", "path_from_distances", "solve"]


def goal_closeness(shape: tuple[int, int], goal: Sequence[int]) -> np.ndarray:
    """Stand-in secondary score for focal/gbfs without a learned model.

    The negated octile distance to ``goal``: float64 (H, W), highest (0) at the
    goal. With it GBFS is plain greedy best-first search, and Focal Search prefers,
    among the open nodes with ``f <= w * f_min``, the one closest to the goal.
    """
    return -octile_map(shape, goal)


def path_from_distances(grid: np.ndarray, dist: np.ndarray, source: Sequence[int],
                        target: Sequence[int], corner_cutting: bool) -> np.ndarray:
    """Shortest path ``source`` -> ``target`` read off a distance field from ``source``.

    ``grid``: (H, W) bool, True = blocked; ``dist``: (H, W) float, the cost from
    ``source`` (inf where unreachable), e.g. :func:`transpath.search.dijkstra`'s, or
    h* when ``source`` is the goal (the path then runs goal -> ``target``). Walks back
    from ``target`` to the neighbour minimising ``dist[n] + step cost``; returns
    (K, 2) int64 (row, col), empty if ``target`` is unreachable.
    """
    source = (int(source[0]), int(source[1]))
    target = (int(target[0]), int(target[1]))
    if not math.isfinite(dist[target]):
        return np.zeros((0, 2), dtype=np.int64)
    h, w = grid.shape
    cells = [target]
    cur = target
    for _ in range(h * w):
        if cur == source:
            break
        best, best_d = None, math.inf
        for k in range(8):
            n = (cur[0] - int(MOVES[k, 0]), cur[1] - int(MOVES[k, 1]))
            if 0 <= n[0] < h and 0 <= n[1] < w and can_move(grid, n, cur, corner_cutting):
                d = dist[n] + MOVE_COSTS[k]
                if d < best_d:
                    best, best_d = n, d
        if best is None or not dist[best] < dist[cur]:
            raise TranspathError(f"dist: not a distance field from {source} (at {cur})")
        cur = best
        cells.append(cur)
    return np.array(cells[::-1], dtype=np.int64)


def solve(grid: np.ndarray, start: Sequence[int], goal: Sequence[int], algorithm: str = "astar",
          *, weight: float | None = None, corner_cutting: bool = True,
          return_expanded: bool = False, score: np.ndarray | None = None):  # noqa: ANN201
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
    from transpath import search

    alg = getattr(algorithm, "value", algorithm)
    if alg not in SOLVE_ALGORITHMS:
        raise TranspathError(f"algorithm: expected one of {', '.join(SOLVE_ALGORITHMS)}, "
                             f"got {algorithm!r}")
    w = DEFAULT_WEIGHT if weight is None else float(weight)
    kw = dict(corner_cutting=corner_cutting, return_expanded=return_expanded)
    if alg in ("astar", "wastar"):
        return search.astar(grid, start, goal, weight=1.0 if alg == "astar" else w, **kw)
    if alg in ("focal", "gbfs"):
        s = goal_closeness(grid.shape, goal) if score is None else score
        if alg == "focal":
            return search.focal_search(grid, start, goal, s, weight=w, **kw)
        return search.gbfs(grid, start, goal, s, **kw)
    if alg == "theta":
        return search.theta_star(grid, start, goal, **kw)
    if alg == "jps":
        return search.jps(grid, start, goal, **kw)
    if alg == "jps_plus":
        return search.jps_plus(grid, start, goal, **kw)
    dist = search.dijkstra(grid, start, corner_cutting=corner_cutting)
    settled = np.isfinite(dist)
    g = (int(goal[0]), int(goal[1]))
    path = path_from_distances(grid, dist, start, g, corner_cutting)
    return search.SearchResult(found=bool(len(path)), path=path, cost=float(dist[g]),
                               expansions=int(settled.sum()),
                               expanded=settled if return_expanded else None)
