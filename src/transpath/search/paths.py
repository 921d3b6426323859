"""Reading a shortest path off a distance field, and the goal-closeness score that stands
in for a learned map (numpy only, no kernels)."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from transpath.errors import TranspathError
from transpath.grid import MOVE_COSTS, MOVES, can_move, octile_map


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
