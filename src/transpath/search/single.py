"""Searches of one task: A*, weighted A*, A*+HL, WA*+CF, Neural A*'s cost-map A*, Focal
Search, GBFS, Theta*, JPS, JPS+ (see the package docstring), Dijkstra's distance field,
line of sight and the cells of an any-angle path; :func:`run_one` runs any row of
:data:`transpath.algorithms.ALGORITHMS` by name."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from transpath.algorithms import Algorithm, algorithm
from transpath.errors import TranspathError
from transpath.grid import validate_cell, validate_grid
from transpath.search import _jps as J
from transpath.search import _kernels as K
from transpath.search.best_first import kernel_args
from transpath.search.checks import (
    TABLE_BYTES_PER_CELL,
    check_floor,
    check_map,
    check_search_memory,
    check_weight,
)
from transpath.search.paths import path_from_distances
from transpath.search.result import SearchResult, make_result
from transpath.search.workspace import NO_DIST, WORKSPACE, jps_buffers

#: WA*+CF clamps cf to this floor, so f = g + octile / max(cf, CF_FLOOR) never divides by 0.
CF_FLOOR = 1e-3

Cell = Sequence[int]


def run_one(name: str, grid: np.ndarray, start: Cell, goal: Cell,
            cell_map: np.ndarray | None = None, *, weight: float | None = None, cf_floor: float = CF_FLOOR,
            corner_cutting: bool = True, return_expanded: bool = False,
            reopen: bool | None = None) -> SearchResult:
    """Any algorithm of :data:`~transpath.algorithms.ALGORITHMS` (or an alias) on one task;
    ``weight`` / ``reopen`` None: the algorithm's defaults. ``dijkstra`` runs a full
    single-source search from ``start``: cost is the distance to ``goal``, expansions the
    cells settled, the path read off the distance field."""
    row = algorithm(name)
    w = row.weight if weight is None else weight
    ro = row.reopen if reopen is None else bool(reopen)
    kw = dict(corner_cutting=corner_cutting, return_expanded=return_expanded)
    if row.kernel in ("best_first", "theta_star"):
        return _best_first(row, grid, start, goal, cell_map, w, check_floor(cf_floor),
                           corner_cutting, return_expanded, ro)
    if row.kernel == "jps":
        return jps(grid, start, goal, **kw)
    if row.kernel == "jps_plus":
        return jps_plus(grid, start, goal, **kw)
    grid = validate_grid(grid)
    g = validate_cell(grid, goal, "goal")
    dist = dijkstra(grid, start, corner_cutting=corner_cutting)
    settled = np.isfinite(dist)
    path = path_from_distances(grid, dist, start, g, corner_cutting)
    return SearchResult(found=bool(len(path)), path=path, cost=float(dist[g]),
                        expansions=int(settled.sum()),
                        expanded=settled if return_expanded else None)


def _best_first(row: Algorithm, grid: np.ndarray, start: Cell, goal: Cell,
                cmap: np.ndarray | None, weight: float, cf_floor: float, corner_cutting: bool,
                return_expanded: bool, reopen: bool) -> SearchResult:
    """One task through the best-first kernel (or Theta*'s)."""
    grid = validate_grid(grid)
    s = validate_cell(grid, start, "start")
    t = validate_cell(grid, goal, "goal")
    weight = check_weight(weight, row)
    h, w = grid.shape
    if h * w > 1 << 20:  # small grids always fit
        check_search_memory(h, w)
    g, hval, cnt, parent, state, path = WORKSPACE.get(h * w)
    expanded = np.zeros(h * w if return_expanded else 0, np.bool_)
    flat = grid.ravel()
    fs, ft = s[0] * w + s[1], t[0] * w + t[1]
    cc = bool(corner_cutting)
    if row.kernel == "theta_star":
        found, cost, exps, plen = K.theta_star(flat, WORKSPACE.legal_moves(flat, h, w, cc),
                                               h, w, fs, ft, cc, math.inf, g, parent, state,
                                               expanded, path, WORKSPACE.heap(h * w, 3), NO_DIST)
    else:
        cell_map = check_map(cmap, grid.shape, row.map)
        a = kernel_args(row, weight, h * w, cell_map, np.zeros(1, np.float64))
        found, cost, exps, plen = K.best_first_for(a.qmode, a.hmode)(
            WORKSPACE.legal_moves(flat, h, w, cc), h, w, fs, ft, a.qmode, a.hmode, a.hweight,
            a.fweight, a.hmap, a.score, float(cf_floor), bool(reopen), g, hval, cnt, parent,
            state, expanded, path, *a.heaps)
    return make_result(found, cost, exps, path[:plen], w,
                       expanded.reshape(h, w) if return_expanded else None)


def astar(grid: np.ndarray, start: Cell, goal: Cell, *, weight: float = 1.0,
          corner_cutting: bool = True, return_expanded: bool = False,
          reopen: bool = True) -> SearchResult:
    """A* from ``start`` to ``goal`` ((row, col)) on ``grid`` (bool, True = blocked).

    ``f = g + weight * octile``; ``weight=1`` is optimal A*, ``weight > 1`` weighted
    A* (cost <= weight * optimal). ``reopen`` (every search has it): re-expand closed
    nodes reached with a smaller ``g`` (package docstring); ``return_expanded``: fill
    ``SearchResult.expanded``.
    """
    return run_one("astar", grid, start, goal, weight=weight, corner_cutting=corner_cutting,
                   return_expanded=return_expanded, reopen=reopen)


def astar_heuristic(grid: np.ndarray, start: Cell, goal: Cell, h: np.ndarray, *,
                    corner_cutting: bool = True, return_expanded: bool = False,
                    reopen: bool = True) -> SearchResult:
    """A*+HL: A* with a per-cell heuristic ``h`` ((H, W), finite, >= 0): ``f = g + h``."""
    return run_one("astar_heuristic", grid, start, goal, h, corner_cutting=corner_cutting,
                   return_expanded=return_expanded, reopen=reopen)


def wastar_cf(grid: np.ndarray, start: Cell, goal: Cell, cf: np.ndarray, *,
              cf_floor: float = CF_FLOOR, corner_cutting: bool = True,
              return_expanded: bool = False, reopen: bool = True) -> SearchResult:
    """WA*+CF: ``f = g + octile / max(cf, cf_floor)`` with ``cf`` (H, W), finite, >= 0."""
    return run_one("wastar_cf", grid, start, goal, cf, cf_floor=cf_floor,
                   corner_cutting=corner_cutting, return_expanded=return_expanded,
                   reopen=reopen)


def astar_costmap(grid: np.ndarray, start: Cell, goal: Cell, cost: np.ndarray, *,
                  corner_cutting: bool = True, return_expanded: bool = False,
                  reopen: bool = False) -> SearchResult:
    """Neural A*'s search on a guidance cost map: entering cell n adds ``cost[n]`` ((H, W),
    finite, >= 0) to g instead of the move's length, and ``f = g + octile`` (Neural A*'s
    priority-queue planner, with the octile distance for its Chebyshev one). Small costs
    make it greedy (fewer expansions, longer paths), large ones careful. Octile h is not
    consistent under such costs; as in Neural A*, closed cells are not re-opened
    (``reopen=False``; open ones are still improved).

    ``SearchResult.cost`` is the found path's cost on the grid (1 / sqrt(2) per move).
    """
    return run_one("astar_costmap", grid, start, goal, cost, corner_cutting=corner_cutting,
                   return_expanded=return_expanded, reopen=reopen)


def focal_search(grid: np.ndarray, start: Cell, goal: Cell, score: np.ndarray, *,
                 weight: float = 2.0, corner_cutting: bool = True,
                 return_expanded: bool = False, reopen: bool = True) -> SearchResult:
    """Focal Search: FOCAL = open nodes with ``f <= weight * f_min``, highest ``score`` first.

    ``score``: (H, W) finite floats (e.g. a PPM in [0, 1]). Returned cost is at most
    ``weight`` times optimal (``weight >= 1``). ``reopen=False`` (never re-expand, as
    in the official TransPath code) expands fewer nodes but loses that guarantee.
    """
    return run_one("focal_search", grid, start, goal, score, weight=weight,
                   corner_cutting=corner_cutting, return_expanded=return_expanded,
                   reopen=reopen)


def gbfs(grid: np.ndarray, start: Cell, goal: Cell, score: np.ndarray, *,
         corner_cutting: bool = True, return_expanded: bool = False,
         reopen: bool = False) -> SearchResult:
    """Greedy best-first search: highest ``score`` first, ties by smaller ``g + octile``.

    ``score``: (H, W) finite floats (e.g. a PPM). Complete: finds a path whenever one
    exists; no cost bound.
    """
    return run_one("gbfs", grid, start, goal, score, corner_cutting=corner_cutting,
                   return_expanded=return_expanded, reopen=reopen)


def theta_star(grid: np.ndarray, start: Cell, goal: Cell, *, corner_cutting: bool = True,
               return_expanded: bool = False) -> SearchResult:
    """Theta* any-angle path between cell centres; ``path`` = turning points (row, col),
    ``cost`` = Euclidean length (never above the 8-connected optimum)."""
    return run_one("theta_star", grid, start, goal, corner_cutting=corner_cutting,
                   return_expanded=return_expanded, reopen=False)


def jps(grid: np.ndarray, start: Cell, goal: Cell, *, corner_cutting: bool = True,
        return_expanded: bool = False) -> SearchResult:
    """Jump Point Search from ``start`` to ``goal`` ((row, col)) on ``grid`` (bool, True =
    blocked): optimal (the cost of :func:`astar`), online, under either move rule.

    ``path``: every cell from start to goal. ``expansions``: the jump points expanded;
    ``scanned``: the cells the jumps stepped onto (package docstring).
    ``return_expanded``: fill ``SearchResult.expanded`` with the expanded jump points.
    """
    grid = validate_grid(grid)
    s = validate_cell(grid, start, "start")
    t = validate_cell(grid, goal, "goal")
    h, w = grid.shape
    if h * w > 1 << 20:
        check_search_memory(h, w)
    flat = grid.ravel()
    pg, rows, cols = WORKSPACE.jps_grid(flat, h, w)
    g, cnt, parent, state, path, keys = jps_buffers((h + 2) * (w + 2))
    expanded = np.zeros(h * w if return_expanded else 0, np.bool_)
    found, cost, exps, scanned, plen = J.jps(
        pg, rows, cols, np.zeros((0, 8), np.int32), h, w, s[0] * w + s[1], t[0] * w + t[1],
        bool(corner_cutting), g, cnt, parent, state, expanded, path, keys)
    return make_result(found, cost, exps, path[:plen], w,
                   expanded.reshape(h, w) if return_expanded else None, scanned)


def jps_plus(grid: np.ndarray, start: Cell, goal: Cell, *, corner_cutting: bool = True,
             return_expanded: bool = False) -> SearchResult:
    """JPS+: :func:`jps` on a jump table precomputed for the grid and rule (built on the
    first query, then kept by content while the same grid is searched again: many
    queries on one map). Optimal (A*'s cost); ``path`` every cell; ``expansions`` the
    jump points expanded (a few more or fewer than :func:`jps`'s: the goal is found by
    position, package docstring); ``scanned`` 0 (jumps are table reads).
    """
    grid = validate_grid(grid)
    s = validate_cell(grid, start, "start")
    t = validate_cell(grid, goal, "goal")
    h, w = grid.shape
    if h * w > 1 << 20:
        check_search_memory(h, w, TABLE_BYTES_PER_CELL)
    pg, dist = WORKSPACE.jump_table(grid.ravel(), h, w, bool(corner_cutting))
    g, cnt, parent, state, path, keys = jps_buffers((h + 2) * (w + 2))
    expanded = np.zeros(h * w if return_expanded else 0, np.bool_)
    no_lines = np.zeros((0, 0), np.uint64)
    found, cost, exps, scanned, plen = J.jps_plus(
        pg, no_lines, no_lines, dist, h, w, s[0] * w + s[1], t[0] * w + t[1],
        bool(corner_cutting), g, cnt, parent, state, expanded, path, keys)
    return make_result(found, cost, exps, path[:plen], w,
                   expanded.reshape(h, w) if return_expanded else None, scanned)



def dijkstra(grid: np.ndarray, source: Cell, *, corner_cutting: bool = True) -> np.ndarray:
    """Distance from ``source`` (row, col) to every cell: (H, W) float64, inf where
    unreachable or blocked. Symmetric move rules make it the cost-to-go to ``source``."""
    grid = validate_grid(grid)
    s = validate_cell(grid, source, "source")
    h, w = grid.shape
    cells = h * w
    out = np.empty(cells, np.float64)
    flat = grid.ravel()
    cap = K.fifo_capacity(cells)
    K.dijkstra_into(WORKSPACE.legal_moves(flat, h, w, bool(corner_cutting)), h, w,
                    s[0] * w + s[1], out, np.zeros(cells, np.uint8),
                    np.empty((2, cap), np.float64), np.empty((2, cap), np.int32))
    return out.reshape(h, w)



def line_of_sight(grid: np.ndarray, a: Cell, b: Cell, *, corner_cutting: bool = True) -> bool:
    """Whether the segment between the centres of cells ``a`` and ``b`` ((row, col))
    crosses only free cells (see the package docstring for the corner rule)."""
    grid = validate_grid(grid)
    ra, ca = validate_cell(grid, a, "a", free=False)
    rb, cb = validate_cell(grid, b, "b", free=False)
    w = grid.shape[1]
    return bool(K.line_of_sight(grid.ravel(), w, ra * w + ca, rb * w + cb, bool(corner_cutting)))


def theta_path_cells(grid: np.ndarray, vertices: np.ndarray) -> np.ndarray:
    """Cells crossed by the any-angle path through ``vertices`` ((K, 2) (row, col)).

    Returns (M, 2) int64 (row, col), start first, each cell once per segment
    (consecutive cells are 8-adjacent, so it is a valid grid walk whenever the
    vertices are pairwise in line of sight). Only ``grid``'s shape is used.
    """
    grid = np.asarray(grid)
    if grid.ndim != 2:
        raise TranspathError(f"grid: expected a 2-D array, got shape {grid.shape}")
    v = np.asarray(vertices)
    if v.ndim != 2 or v.shape[1] != 2:
        raise TranspathError(f"vertices: expected a (K, 2) array, got shape {v.shape}")
    if len(v) == 0:
        return np.zeros((0, 2), np.int64)
    h, w = grid.shape
    v = v.astype(np.int64)
    if v[:, 0].min() < 0 or v[:, 0].max() >= h or v[:, 1].min() < 0 or v[:, 1].max() >= w:
        raise TranspathError(f"vertices: some lie outside the grid of shape {grid.shape}")
    flat = v[:, 0] * w + v[:, 1]
    span = np.abs(np.diff(v, axis=0)).sum() + 1
    out = np.empty(int(span), np.int64)
    out[0] = flat[0]
    k = 1
    for i in range(1, len(flat)):
        k = K.segment_cells(w, flat[i - 1], flat[i], out, k)
    return np.stack(np.divmod(out[:k], w), axis=1)

