"""Compiled grid search: A*, weighted A*, A*+HL, WA*+CF, Focal Search, GBFS, Theta*,
Jump Point Search (JPS, JPS+).

Conventions
-----------
* A grid is a 2-D ``bool`` array (0/1 numbers accepted), ``True`` = blocked, indexed
  ``(row, col)``. Cells (start, goal, path rows) are ``(row, col)`` pairs.
* Moves are 8-connected: cardinal cost 1, diagonal cost sqrt(2). With
  ``corner_cutting=True`` (the paper's rule, default) a diagonal move only needs
  its target free; with ``False`` (MovingAI rule) both orthogonal neighbours too.
  Both rules are symmetric, so :func:`dijkstra` from a goal gives the cost-to-go
  ``h*`` of every cell.
* Per-cell maps (``h``, ``cf``, ``score``) are ``(H, W)`` float arrays aligned
  with the grid; values on blocked cells are ignored.

Definitions used by every function here
---------------------------------------
* **expansions**: the number of nodes taken off OPEN (or FOCAL) and expanded,
  the goal included (a search stops when the goal is popped, and that pop
  counts). A node whose ``g`` improves is queued again under its new key; the
  superseded (stale) entries are skipped when they surface, never expanded nor
  counted. A node re-opened after being expanded counts again when it is
  expanded again.
* **re-opening**: an expanded (closed) node found again with a strictly smaller
  ``g`` (by more than 1e-9) is put back on OPEN when ``reopen=True``. Defaults:
  on for :func:`astar`, :func:`astar_heuristic`, :func:`wastar_cf` and
  :func:`focal_search` (this keeps Focal's bound ``cost <= weight * optimal``);
  off for :func:`gbfs` (greedy search has no bound to keep). With the consistent
  octile heuristic (plain A*, ``weight=1``) no node is ever re-opened.
* **tie-breaking** (deterministic): A*, weighted A*, A*+HL and WA*+CF pop the
  smallest ``f``, then the largest ``g``, then the earliest inserted (a re-keyed
  node counts as inserted anew). Ties are **exact**: ``g`` is computed from the
  path's counts of cardinal (a) and diagonal (b) moves as ``a + b * sqrt(2)``, not
  summed step by step, so two paths of the same exact length get the same float
  (sqrt(2) is irrational: equal lengths have equal counts); with the octile
  heuristic ``f`` is computed the same way, ``(a + w * hc) + (b + w * hd) * sqrt(2)``
  for ``octile = hc + hd * sqrt(2)``, exact for integer weights ``w`` (plain A*,
  weighted A*'s 2) and deterministic for others. Learned heuristics (A*+HL, WA*+CF)
  add their float ``h`` to the exact ``g``; Neural A*'s cost map
  (:func:`astar_costmap`) sums its float cell costs. On open ground A* therefore
  expands exactly the cells of one optimal path (float sums of ``g`` used to lose
  such ties to rounding: 6,822 expansions instead of 256 on an empty 64x256 grid). Theta* pops the smallest ``f``, then the
  *smallest* ``g``, then the earliest inserted (shorter any-angle paths: on 600
  random 64x64 tasks the largest-g rule lengthened 39 of 40 paths it changed); its
  Euclidean costs are sums of square roots of different integers, compared as
  floats (no exact form as cheap as the counts). Focal's FOCAL and GBFS pop the
  highest ``score``, then the smallest ``f = g + octile``, then the largest
  ``g``, then the earliest inserted (``f`` and ``g`` exact as above; Focal's bound
  ``f <= weight * f_min`` compares those ``f``). Dijkstra settles every cell; the
  order among equal distances changes none of the returned distances.
* **Focal Search**: OPEN is ordered by ``f = g + octile`` (admissible and
  consistent); FOCAL holds the OPEN nodes with ``f <= weight * f_min`` and is
  ordered by the secondary ``score`` (any finite values; higher is better).
  After each expansion ``f_min`` is recomputed and every open node now inside
  the bound (new children included) moves into FOCAL.
* **not found**: ``found=False``, ``cost=inf``, ``path`` of shape ``(0, 2)``.
* **Theta***: any-angle search between cell centres (Nash et al. 2007, Euclidean
  heuristic, no re-opening); its ``path`` holds only the turning points and its
  ``cost`` is the Euclidean length. Line of sight walks every cell whose
  interior the segment crosses; where the segment passes exactly through a cell
  corner the two side cells may be blocked only with ``corner_cutting=True``.
  Its cost is never above the 8-connected optimum.
* **JPS** (:func:`jps`): Jump Point Search (Harabor & Grastien 2011/2014), online (no
  preprocessing) and optimal, under either move rule (no corner cutting: canonical JPS;
  corner cutting: the 2011 rules; see ``_jps``). Its cost equals A*'s (both sum a
  path's cardinal and diagonal moves, ``a + b * sqrt(2)``); its ``path`` holds every
  cell. Its **expansions** are the *jump points* taken off OPEN (the goal included);
  ``SearchResult.scanned`` counts apart the cells its jumps step onto (a cell once per
  jump reaching it), the work that replaces A*'s expansions. ``scanned`` is ``None``
  for every other algorithm.
* **JPS+** (:func:`jps_plus`): the same search with every jump read from a table
  precomputed per grid and rule (8 int32 per cell, kept by content while the same grid
  is searched again); the goal is found by its position, so its jump points differ a
  little from JPS's; ``scanned`` is 0. It pays where many queries run on one map.

Every search validates its inputs (grid, ``start``/``goal`` inside and free,
per-cell maps finite with the right shape) and raises ``ValueError``
(``TranspathError`` for argument errors) naming the argument at fault.
"""

from __future__ import annotations

import math
import os
import threading
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from transpath.algorithms import ALIASES, DEFAULT_WEIGHT
from transpath.errors import TranspathError
from transpath.grid import as_bool_cells, validate_cell, validate_cell_map, validate_grid
from transpath.search import _jps as J
from transpath.search import _kernels as K

__all__ = [
    "ALGORITHMS",
    "CF_FLOOR",
    "SOLVE_ALGORITHMS",
    "SearchResult",
    "astar",
    "astar_costmap",
    "astar_heuristic",
    "chunk_ranges",
    "dijkstra",
    "dijkstra_batch",
    "focal_search",
    "gbfs",
    "goal_closeness",
    "jps",
    "jps_plus",
    "line_of_sight",
    "path_from_distances",
    "release_buffers",
    "search_batch",
    "solve",
    "theta_path_cells",
    "theta_star",
    "wastar_cf",
    "warmup",
]

#: WA*+CF clamps cf to this floor, so f = g + octile / max(cf, CF_FLOOR) never divides by 0.
CF_FLOOR = 1e-3

Cell = Sequence[int]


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


# name -> (queue mode, heuristic mode, kind of per-task map, default weight, default reopen)
_SPECS: dict[str, tuple[int, int, str | None, float, bool]] = {
    "astar": (K.Q_ASTAR, K.H_OCTILE, None, 1.0, True),
    "astar_heuristic": (K.Q_ASTAR, K.H_MAP, "h", 1.0, True),
    "wastar_cf": (K.Q_ASTAR, K.H_CF, "cf", 1.0, True),
    "astar_costmap": (K.Q_ASTAR, K.H_COST, "cost", 1.0, False),
    "focal_search": (K.Q_FOCAL, K.H_OCTILE, "score", 2.0, True),
    "gbfs": (K.Q_GBFS, K.H_OCTILE, "score", 1.0, False),
    "theta_star": (-1, -1, None, 1.0, False),
    "jps": (-1, -1, None, 1.0, False),
    "jps_plus": (-1, -1, None, 1.0, False),
}
_ALIASES = ALIASES
#: Names accepted by :func:`search_batch` (aliases: wastar, hl, cf, focal, theta).
ALGORITHMS = tuple(_SPECS)
#: The algorithms that take a ``weight`` (A*'s heuristic weight, Focal's bound).
WEIGHTED = ("astar", "focal_search")
#: The weight of weighted A* (``search_batch("wastar")``, the ``wastar`` planner, ``solve``).
WASTAR_WEIGHT = DEFAULT_WEIGHT


def _check_weight(weight: float, algorithm: str) -> float:
    w = float(weight)
    if not math.isfinite(w):
        raise TranspathError(f"weight: must be finite, got {weight!r}")
    if algorithm == "focal_search" and w < 1.0:
        raise TranspathError(f"weight: Focal Search needs weight >= 1, got {w:g}")
    if w < 0.0:
        raise TranspathError(f"weight: must be >= 0, got {w:g}")
    return w


def _check_map(arr: np.ndarray | None, shape: tuple[int, int], kind: str | None) -> np.ndarray:
    """Validate a per-cell map for ``kind`` ('h', 'cf', 'cost', 'score'); returns flat float64."""
    if kind is None:
        return np.zeros(1, np.float64)
    if arr is None:
        raise TranspathError(f"{kind}: a per-cell map of shape {shape} is required")
    low = None if kind == "score" else 0.0
    return validate_cell_map(_WORKSPACE.as_float64("map", arr), shape, kind, low=low).ravel()


def _result(found: bool, cost: float, exps: int, flat_path: np.ndarray, width: int,
            expanded: np.ndarray | None, scanned: int | None = None) -> SearchResult:
    path = np.empty((len(flat_path), 2), np.int64)
    np.divmod(flat_path, width, out=(path[:, 0], path[:, 1]))
    return SearchResult(bool(found), path, float(cost) if found else math.inf, int(exps), expanded,
                        None if scanned is None else int(scanned))


def _kernel_args(algorithm: str, weight: float) -> tuple[int, int, str | None, float, float]:
    """(queue mode, heuristic mode, map kind, heuristic weight, focal weight) of
    :func:`_kernels.best_first` for ``algorithm``: the one place that maps names to kernels."""
    qmode, hmode, kind, _, _ = _SPECS[algorithm]
    return (qmode, hmode, kind, weight if algorithm == "astar" else 1.0,
            weight if algorithm == "focal_search" else 1.0)


_NO_BUDGET = np.zeros(0, np.int64)


def _run_batch(algorithm: str, ugrids: np.ndarray, gidx: np.ndarray, flat_s: np.ndarray,
               flat_t: np.ndarray, maps: np.ndarray, weight: float, cf_floor: float,
               corner_cutting: bool, return_expanded: bool, reopen: bool,
               budgets: np.ndarray = _NO_BUDGET) -> list[SearchResult]:
    """Run one same-shape batch: task i on ``ugrids[gidx[i]]`` ((G, H, W) bool);
    ``maps`` (N, H*W) or (1, 1); ``flat_s``/``flat_t`` flat cell indices; ``budgets``
    (N,) int64 expansion limits of the best-first algorithms, or size 0."""
    g_, h, w = ugrids.shape
    hw = h * w
    flat = ugrids.reshape(g_, hw)
    cc = bool(corner_cutting)
    # the workspace's buffers (reused by the next batch: fresh memory can cost more than
    # the search on large maps, docs/results sessions 7-8)
    g, hval, cnt, parent, state, path = _WORKSPACE.get(hw)
    moves = _WORKSPACE.scratch("moves", g_ * hw, np.uint8).reshape(g_, hw)
    scans = None
    if algorithm == "jps":
        hp, wp = h + 2, w + 2
        nw = J.line_words(h, w)
        pg = _WORKSPACE.scratch("jps_pg", g_ * hp * wp, np.uint8).reshape(g_, hp * wp)
        rows = _WORKSPACE.scratch("jps_rows", g_ * hp * nw, np.uint64).reshape(g_, hp, nw)
        cols = _WORKSPACE.scratch("jps_cols", g_ * wp * nw, np.uint64).reshape(g_, wp, nw)
        jg, cnt, jparent, jstate, jpath, keys = _jps_buffers(hp * wp)
        found, cost, exps, scans, offs, paths, expd = J.jps_batch(
            flat, gidx, h, w, flat_s, flat_t, cc, bool(return_expanded), jg, cnt, jparent,
            jstate, jpath, keys, pg, rows, cols)
        scans = scans.tolist()
    elif algorithm == "jps_plus":
        found, cost, exps, scans, offs, paths, expd = _jps_plus_batch(
            flat, gidx, h, w, flat_s, flat_t, cc, bool(return_expanded))
        scans = scans.tolist()
    elif algorithm == "theta_star":
        found, cost, exps, offs, paths, expd = K.theta_star_batch(
            flat, gidx, h, w, flat_s, flat_t, cc, bool(return_expanded), g, parent, state,
            path, _WORKSPACE.heap(hw, 3), moves)
    else:
        qmode, hmode, kind, hweight, fw = _kernel_args(algorithm, weight)
        dummy = np.zeros((1, 1), np.float64)
        hmaps = maps if kind in ("h", "cf", "cost") else dummy
        scores = maps if kind == "score" else dummy
        focal = qmode == K.Q_FOCAL
        # the batch kernel of this mode pair only: a first call compiles nothing else
        found, cost, exps, offs, paths, expd = K.best_first_batch_for(qmode, hmode)(
            flat, gidx, h, w, flat_s, flat_t, qmode, hmode, hweight, fw, hmaps, scores,
            float(cf_floor), cc, bool(reopen), bool(return_expanded), g, hval, cnt, parent,
            state, path, _WORKSPACE.heap(hw, 4 if qmode == K.Q_GBFS else 3),
            _WORKSPACE.heap(hw, 3, 1) if focal else _NO_HEAP,
            _WORKSPACE.heap(hw, 4, 2) if focal else _NO_HEAP4, moves, budgets)
    cells = np.empty((len(paths), 2), np.int64)  # every path's (row, col) in one pass
    np.divmod(paths, w, out=(cells[:, 0], cells[:, 1]))
    expanded = ([e.reshape(h, w) for e in expd] if return_expanded
                else [None] * len(found))
    # SearchResult's own __init__ (frozen: one object.__setattr__ per field) cost a
    # third of search_batch's Python time on small grids; filling __dict__ is the same
    # object, built once
    new, inf = object.__new__, math.inf
    out = []
    for fd, c, x, lo, hi, e, sc in zip(found.tolist(), cost.tolist(), exps.tolist(),
                                       offs[:-1].tolist(), offs[1:].tolist(), expanded,
                                       scans or [None] * len(found), strict=True):
        r = new(SearchResult)
        r.__dict__.update(found=fd, path=cells[lo:hi], cost=c if fd else inf,
                          expansions=x, expanded=e, scanned=sc)
        out.append(r)
    return out


class _Workspace(threading.local):
    """Per-thread work buffers reused by searches and batches (kept for grids up to
    ``MAX_CELLS`` cells; larger grids get fresh buffers each call). Only the pages a
    search touches become resident; :func:`release_buffers` drops them all."""

    MAX_CELLS = 1 << 26

    def __init__(self) -> None:
        self.cells = 0
        self.bufs: tuple[np.ndarray, ...] = ()
        self.heaps: dict[int, tuple[int, np.ndarray]] = {}
        self.scratches: dict[str, np.ndarray] = {}
        self.moves_key: tuple[int, int, bool] | None = None
        self.moves_grid = b""
        self.moves = np.zeros(0, np.uint8)
        self.jps_key: tuple[int, int] | None = None
        self.jps_content = b""
        self.jps_enc: tuple[np.ndarray, ...] = ()
        self.table_key: tuple[int, int, bool] | None = None
        self.table_content = b""
        self.table: tuple[np.ndarray, ...] = ()

    def legal_moves(self, flat: np.ndarray, h: int, w: int, cc: bool) -> np.ndarray:
        """:func:`_kernels.legal_moves` of a flat grid, reused while the same grid (by
        content: a byte comparison) is searched again with the same rule."""
        key = (h, w, cc)
        content = flat.tobytes()  # one byte per cell: a copy and a compare beat array_equal
        if key == self.moves_key and content == self.moves_grid:
            return self.moves
        moves = np.empty(h * w, np.uint8)
        K.legal_moves(flat, h, w, cc, moves)
        if h * w <= self.MAX_CELLS:
            self.moves_key, self.moves_grid, self.moves = key, content, moves
        return moves

    def jps_grid(self, flat: np.ndarray, h: int, w: int) -> tuple[np.ndarray, ...]:
        """:func:`_jps.encode` of a flat grid (padded grid, bit rows, bit columns), reused
        while the same grid (by content) is searched again."""
        content = flat.tobytes()
        if (h, w) == self.jps_key and content == self.jps_content:
            return self.jps_enc
        nw = J.line_words(h, w)
        enc = (np.empty((h + 2) * (w + 2), np.uint8), np.empty((h + 2, nw), np.uint64),
               np.empty((w + 2, nw), np.uint64))
        J.encode(flat, h, w, *enc)
        if h * w <= self.MAX_CELLS:
            self.jps_key, self.jps_content, self.jps_enc = (h, w), content, enc
        return enc

    #: grids up to this many cells keep their JPS+ jump table (32 bytes a cell)
    TABLE_CELLS = 1 << 24

    def jump_table(self, flat: np.ndarray, h: int, w: int, cc: bool) -> tuple[np.ndarray, ...]:
        """JPS+'s padded grid and jump table (:func:`_jps.jump_table`) of a flat grid
        under rule ``cc``, kept while the same grid (by content) is searched again with
        the same rule; a new grid of the same shape reuses the arrays."""
        key = (h, w, bool(cc))
        content = flat.tobytes()
        if key == self.table_key and content == self.table_content:
            return self.table
        cells = (h + 2) * (w + 2)
        if self.table and self.table[0].shape[0] == cells:
            pg, dist = self.table
        else:
            pg, dist = np.empty(cells, np.uint8), np.empty((cells, 8), np.int32)
        self.table_key, self.table_content, self.table = None, b"", ()
        J.pad_grid(flat, h, w, pg)
        J.jump_table(pg, h, w, bool(cc), dist)
        if h * w <= self.TABLE_CELLS:
            self.table_key, self.table_content, self.table = key, content, (pg, dist)
        return pg, dist

    def get(self, cells: int) -> tuple[np.ndarray, ...]:
        """(g, hval, cnt, parent, state, path) for ``cells`` cells; ``cnt`` the move counts
        of g (int64, see ``_kernels``), ``state`` the kernels' stamp array (``cells + 1``
        uint32), valid across searches."""
        if cells <= self.cells:
            return self.bufs
        bufs = (np.empty(cells), np.empty(cells), np.empty(cells, np.int64),
                np.empty(cells, np.int64), np.zeros(cells + 1, np.uint32),
                np.empty(cells, np.int64))
        if cells <= self.MAX_CELLS:
            self.cells, self.bufs = cells, bufs
        return bufs

    def scratch(self, name: str, size: int, dtype: type) -> np.ndarray:
        """A 1-D array of ``size`` elements (contents undefined), kept under ``name`` while
        ``size`` stays within ``MAX_CELLS`` cells' worth of float64."""
        have = self.scratches.get(name)
        if have is not None and have.dtype == dtype and have.size >= size:
            return have[:size]
        arr = np.empty(size, dtype)
        if arr.nbytes <= 8 * self.MAX_CELLS:
            self.scratches[name] = arr
        return arr

    def as_float64(self, name: str, arr: np.ndarray) -> np.ndarray:
        """``arr`` as a C-contiguous float64 array: itself when it is one, else converted
        into the reused scratch ``name`` (not fresh memory, which large maps pay for)."""
        a = np.asarray(arr)
        if a.dtype == np.float64 and a.flags.c_contiguous:
            return a
        buf = self.scratch(name, a.size, np.float64).reshape(a.shape)
        np.copyto(buf, a)
        return buf

    def heap(self, cells: int, words: int, slot: int = 0) -> np.ndarray:
        """A heap of ``words``-word entries (uint64 rows) for ``cells`` cells; ``slot``
        tells apart the heaps one search uses at once."""
        key = 8 * slot + words
        have = self.heaps.get(key)
        if have is not None and have[0] >= cells:
            return have[1]
        arr = np.empty((K.heap_capacity(cells), words), np.uint64)
        if cells <= self.MAX_CELLS:
            self.heaps[key] = (cells, arr)
        return arr


_NO_HEAP = np.empty((1, 3), np.uint64)
_NO_DIST = np.empty(0, np.float64)
_NO_HEAP4 = np.empty((1, 4), np.uint64)
_WORKSPACE = _Workspace()


def _jps_plus_batch(flat: np.ndarray, gidx: np.ndarray, h: int, w: int, flat_s: np.ndarray,
                    flat_t: np.ndarray, cc: bool, want_expanded: bool) -> tuple:
    """JPS+ on one same-shape batch, one grid at a time (each grid's jump table through
    the workspace's cache); returns what :func:`_jps.jps_plus_batch` returns, in task order."""
    g, cnt, parent, state, path, keys = _jps_buffers((h + 2) * (w + 2))
    if flat.shape[0] == 1:
        pg, dist = _WORKSPACE.jump_table(flat[0], h, w, cc)
        return J.jps_plus_batch(pg[None], dist[None], gidx, h, w, flat_s, flat_t, cc,
                                want_expanded, g, cnt, parent, state, path, keys)
    n = len(gidx)
    found, exps, scans = np.zeros(n, bool), np.zeros(n, np.int64), np.zeros(n, np.int64)
    cost = np.empty(n)
    expd = np.zeros((n, h * w if want_expanded else 0), bool)
    parts: list[np.ndarray] = [np.zeros(0, np.int64)] * n
    for j in range(flat.shape[0]):
        sel = np.flatnonzero(gidx == j)
        if not len(sel):
            continue
        pg, dist = _WORKSPACE.jump_table(flat[j], h, w, cc)
        fd, cs, ex, sc, offs, paths, e = J.jps_plus_batch(
            pg[None], dist[None], np.zeros(len(sel), np.int64), h, w, flat_s[sel], flat_t[sel],
            cc, want_expanded, g, cnt, parent, state, path, keys)
        found[sel], cost[sel], exps[sel], scans[sel], expd[sel] = fd, cs, ex, sc, e
        for k, i in enumerate(sel.tolist()):
            parts[i] = paths[offs[k]:offs[k + 1]]
    offsets = np.zeros(n + 1, np.int64)
    np.cumsum([len(p) for p in parts], out=offsets[1:])
    return found, cost, exps, scans, offsets, np.concatenate(parts), expd


def _jps_buffers(cells: int) -> tuple[np.ndarray, ...]:
    """(g, move counts, parent, state, path, 3-word heap) for a JPS search on ``cells``
    padded cells: the thread's reused buffers."""
    g, _, cnt, parent, state, path = _WORKSPACE.get(cells)
    return g, cnt, parent, state, path, _WORKSPACE.heap(cells, 3)


def release_buffers() -> None:
    """Drop the work buffers this thread's searches keep for reuse (they grow to the
    largest grid searched, up to 2**26 cells)."""
    _WORKSPACE.__init__()


def _single(algorithm: str, grid: np.ndarray, start: Cell, goal: Cell, cmap: np.ndarray | None,
            weight: float, cf_floor: float, corner_cutting: bool, return_expanded: bool,
            reopen: bool) -> SearchResult:
    grid = validate_grid(grid)
    s = validate_cell(grid, start, "start")
    t = validate_cell(grid, goal, "goal")
    weight = _check_weight(weight, algorithm)
    h, w = grid.shape
    if h * w > 1 << 20:  # small grids always fit
        check_search_memory(h, w)
    g, hval, cnt, parent, state, path = _WORKSPACE.get(h * w)
    expanded = np.zeros(h * w if return_expanded else 0, np.bool_)
    flat = grid.ravel()
    fs, ft = s[0] * w + s[1], t[0] * w + t[1]
    cc = bool(corner_cutting)
    if algorithm == "theta_star":
        found, cost, exps, plen = K.theta_star(flat, _WORKSPACE.legal_moves(flat, h, w, cc),
                                               h, w, fs, ft, cc, math.inf, g, parent, state,
                                               expanded, path,
                                               _WORKSPACE.heap(h * w, 3), _NO_DIST)
    else:
        qmode, hmode, kind, hweight, fw = _kernel_args(algorithm, weight)
        cell_map = _check_map(cmap, grid.shape, kind)
        dummy = np.zeros(1, np.float64)
        ka = _WORKSPACE.heap(h * w, 4 if qmode == K.Q_GBFS else 3)
        focal = qmode == K.Q_FOCAL
        kb = _WORKSPACE.heap(h * w, 3, 1) if focal else _NO_HEAP
        kc = _WORKSPACE.heap(h * w, 4, 2) if focal else _NO_HEAP4
        found, cost, exps, plen = K.best_first_for(qmode, hmode)(
            _WORKSPACE.legal_moves(flat, h, w, cc), h, w, fs, ft, qmode, hmode, hweight, fw,
            cell_map if kind in ("h", "cf", "cost") else dummy,
            cell_map if kind == "score" else dummy,
            float(cf_floor), bool(reopen), g, hval, cnt, parent, state, expanded,
            path, ka, kb, kc)
    return _result(found, cost, exps, path[:plen], w,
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
    return _single("astar", grid, start, goal, None, weight, CF_FLOOR, corner_cutting,
                   return_expanded, reopen)


def astar_heuristic(grid: np.ndarray, start: Cell, goal: Cell, h: np.ndarray, *,
                    corner_cutting: bool = True, return_expanded: bool = False,
                    reopen: bool = True) -> SearchResult:
    """A*+HL: A* with a per-cell heuristic ``h`` ((H, W), finite, >= 0): ``f = g + h``."""
    return _single("astar_heuristic", grid, start, goal, h, 1.0, CF_FLOOR, corner_cutting,
                   return_expanded, reopen)


def wastar_cf(grid: np.ndarray, start: Cell, goal: Cell, cf: np.ndarray, *,
              cf_floor: float = CF_FLOOR, corner_cutting: bool = True,
              return_expanded: bool = False, reopen: bool = True) -> SearchResult:
    """WA*+CF: ``f = g + octile / max(cf, cf_floor)`` with ``cf`` (H, W), finite, >= 0."""
    floor = _check_floor(cf_floor)
    return _single("wastar_cf", grid, start, goal, cf, 1.0, floor, corner_cutting,
                   return_expanded, reopen)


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
    return _single("astar_costmap", grid, start, goal, cost, 1.0, CF_FLOOR, corner_cutting,
                   return_expanded, reopen)


def focal_search(grid: np.ndarray, start: Cell, goal: Cell, score: np.ndarray, *,
                 weight: float = 2.0, corner_cutting: bool = True,
                 return_expanded: bool = False, reopen: bool = True) -> SearchResult:
    """Focal Search: FOCAL = open nodes with ``f <= weight * f_min``, highest ``score`` first.

    ``score``: (H, W) finite floats (e.g. a PPM in [0, 1]). Returned cost is at most
    ``weight`` times optimal (``weight >= 1``). ``reopen=False`` (never re-expand, as
    in the official TransPath code) expands fewer nodes but loses that guarantee.
    """
    return _single("focal_search", grid, start, goal, score, weight, CF_FLOOR, corner_cutting,
                   return_expanded, reopen)


def gbfs(grid: np.ndarray, start: Cell, goal: Cell, score: np.ndarray, *,
         corner_cutting: bool = True, return_expanded: bool = False,
         reopen: bool = False) -> SearchResult:
    """Greedy best-first search: highest ``score`` first, ties by smaller ``g + octile``.

    ``score``: (H, W) finite floats (e.g. a PPM). Complete: finds a path whenever one
    exists; no cost bound.
    """
    return _single("gbfs", grid, start, goal, score, 1.0, CF_FLOOR, corner_cutting,
                   return_expanded, reopen)


def theta_star(grid: np.ndarray, start: Cell, goal: Cell, *, corner_cutting: bool = True,
               return_expanded: bool = False) -> SearchResult:
    """Theta* any-angle path between cell centres; ``path`` = turning points (row, col),
    ``cost`` = Euclidean length (never above the 8-connected optimum)."""
    return _single("theta_star", grid, start, goal, None, 1.0, CF_FLOOR, corner_cutting,
                   return_expanded, False)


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
    pg, rows, cols = _WORKSPACE.jps_grid(flat, h, w)
    g, cnt, parent, state, path, keys = _jps_buffers((h + 2) * (w + 2))
    expanded = np.zeros(h * w if return_expanded else 0, np.bool_)
    found, cost, exps, scanned, plen = J.jps(
        pg, rows, cols, h, w, s[0] * w + s[1], t[0] * w + t[1], bool(corner_cutting), g, cnt,
        parent, state, expanded, path, keys)
    return _result(found, cost, exps, path[:plen], w,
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
    pg, dist = _WORKSPACE.jump_table(grid.ravel(), h, w, bool(corner_cutting))
    g, cnt, parent, state, path, keys = _jps_buffers((h + 2) * (w + 2))
    expanded = np.zeros(h * w if return_expanded else 0, np.bool_)
    found, cost, exps, scanned, plen = J.jps_plus(
        pg, dist, h, w, s[0] * w + s[1], t[0] * w + t[1], bool(corner_cutting), g, cnt,
        parent, state, expanded, path, keys)
    return _result(found, cost, exps, path[:plen], w,
                   expanded.reshape(h, w) if return_expanded else None, scanned)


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


def _check_floor(cf_floor: float) -> float:
    v = float(cf_floor)
    if not (math.isfinite(v) and v > 0.0):
        raise TranspathError(f"cf_floor: must be a finite number > 0, got {cf_floor!r}")
    return v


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
    K.dijkstra_into(_WORKSPACE.legal_moves(flat, h, w, bool(corner_cutting)), h, w,
                    s[0] * w + s[1], out, np.zeros(cells, np.uint8),
                    np.empty((2, cap), np.float64), np.empty((2, cap), np.int32))
    return out.reshape(h, w)


def dijkstra_batch(grids: np.ndarray | Sequence[np.ndarray], sources: np.ndarray, *,
                   corner_cutting: bool = True) -> np.ndarray:
    """:func:`dijkstra` for N tasks in one compiled call.

    ``grids``: one (H, W) grid shared by all tasks, an (N, H, W) array or a list of
    N same-shape grids (bool, True = blocked); ``sources``: (N, 2) (row, col).
    Returns (N, H, W) float64 distances (inf where unreachable or blocked).
    """
    src = np.asarray(sources)
    if src.ndim != 2 or src.shape[1] != 2:
        raise TranspathError(f"sources: expected an (N, 2) array, got shape {src.shape}")
    n = src.shape[0]
    groups = _group_grids(grids, n)
    if len(groups) != 1:
        raise TranspathError("grids: dijkstra_batch needs grids of one shape")
    (h, w), (idx, ug, gidx) = next(iter(groups.items()))
    s = _validate_cells(ug, gidx, src, idx, "sources")
    out = K.dijkstra_batch(ug.reshape(len(ug), h * w), gidx, h, w, s, bool(corner_cutting))
    return out.reshape(n, h, w)


def line_of_sight(grid: np.ndarray, a: Cell, b: Cell, *, corner_cutting: bool = True) -> bool:
    """Whether the segment between the centres of cells ``a`` and ``b`` ((row, col))
    crosses only free cells (see the package docstring for the corner rule)."""
    grid = validate_grid(grid)
    ra, ca = _in_bounds(grid, a, "a")
    rb, cb = _in_bounds(grid, b, "b")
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


def _in_bounds(grid: np.ndarray, cell: Cell, name: str) -> tuple[int, int]:
    try:
        r, c = (int(x) for x in cell)
    except (TypeError, ValueError):
        raise TranspathError(f"{name}: expected (row, col), got {cell!r}") from None
    if not (0 <= r < grid.shape[0] and 0 <= c < grid.shape[1]):
        raise TranspathError(f"{name} {(r, c)} is out of bounds for a grid of shape {grid.shape}")
    return r, c





def _group_grids(grids: np.ndarray | Sequence[np.ndarray], n: int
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


def _validate_cells(ugrids: np.ndarray, gidx: np.ndarray, cells: np.ndarray, tasks: np.ndarray,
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


def _check_maps_3d(maps: np.ndarray | None, shape: tuple[int, int, int],
                   kind: str | None) -> np.ndarray:
    if kind is None:
        return np.zeros((1, 1), np.float64)
    if maps is None:
        raise TranspathError(f"maps: this algorithm needs per-task {kind} maps of shape {shape}")
    m = np.asarray(maps)
    if m.shape != shape:
        raise TranspathError(f"maps: expected shape {shape} ({kind}), got {m.shape}")
    m = _WORKSPACE.as_float64("maps", m)
    if not np.all(np.isfinite(m)):
        raise TranspathError(f"maps: {kind} contains NaN or infinite values")
    if kind != "score" and m.min() < 0:
        raise TranspathError(f"maps: {kind} contains negative values (min {m.min():g})")
    return m.reshape(shape[0], shape[1] * shape[2])


def search_batch(algorithm: str, grids: np.ndarray | Sequence[np.ndarray], starts: np.ndarray,
                 goals: np.ndarray, maps: np.ndarray | Sequence[np.ndarray] | None = None, *,
                 weight: float | None = None, cf_floor: float = CF_FLOOR,
                 corner_cutting: bool = True, return_expanded: bool = False,
                 reopen: bool | None = None,
                 budgets: Sequence[int] | np.ndarray | None = None) -> list[SearchResult]:
    """Run one algorithm on N tasks with one compiled call per grid shape.

    ``algorithm``: one of :data:`ALGORITHMS` (or an alias). ``grids``: (N, H, W) bool
    (True = blocked) or a list of 2-D grids (shapes may differ); ``starts``/``goals``:
    (N, 2) (row, col); ``maps``: per-task ``h`` / ``cf`` / ``cost`` / ``score`` maps aligned
    with the grids (required by astar_heuristic, wastar_cf, astar_costmap, focal_search,
    gbfs; ignored
    otherwise). ``weight``/``reopen``: None = the algorithm's default (weight 1 for
    astar, 2 for the alias wastar and for focal_search); a weight given to an algorithm
    that has none (gbfs, astar_heuristic, wastar_cf, astar_costmap, theta_star) is refused.
    ``budgets``: per-task expansion limits (N ints >= 1; best-first algorithms only, not
    jps, jps_plus or theta_star): a search that expands that many nodes without reaching
    its goal stops and reports no path (``found`` False, its expansions so far). Returns
    one :class:`SearchResult` per task, in order.
    """
    name = _ALIASES.get(algorithm, algorithm)
    if name not in _SPECS:
        raise TranspathError(f"algorithm: unknown {algorithm!r}; choose from "
                             f"{', '.join(ALGORITHMS)}")
    _, _, kind, w_default, reopen_default = _SPECS[name]
    if algorithm == "wastar":  # the alias means weighted A*: w = 2 as in planners and solve
        w_default = WASTAR_WEIGHT
    if weight is not None and name not in WEIGHTED:
        raise TranspathError(f"weight: {algorithm!r} takes no weight (only "
                             f"{', '.join(WEIGHTED)} and the alias wastar do)")
    wt = _check_weight(w_default if weight is None else weight, name)
    ro = reopen_default if reopen is None else bool(reopen)
    floor = _check_floor(cf_floor)
    starts = np.asarray(starts)
    goals = np.asarray(goals)
    if starts.ndim != 2 or starts.shape[1] != 2:
        raise TranspathError(f"starts: expected an (N, 2) array, got shape {starts.shape}")
    n = starts.shape[0]
    if goals.shape != (n, 2):
        raise TranspathError(f"goals: expected shape ({n}, 2), got {goals.shape}")
    if n == 0:
        return []
    if kind is not None and maps is not None and len(maps) != n:
        raise TranspathError(f"maps: expected {n} maps (one per task), got {len(maps)}")
    budget_arr = None
    if budgets is not None:
        if name in ("jps", "jps_plus", "theta_star"):
            raise TranspathError(f"budgets: {algorithm!r} takes no expansion budget")
        budget_arr = np.asarray(budgets)
        if (budget_arr.shape != (n,) or not np.issubdtype(budget_arr.dtype, np.integer)
                or (budget_arr < 1).any()):
            raise TranspathError(f"budgets: expected {n} integers >= 1, got shape "
                                 f"{budget_arr.shape}, dtype {budget_arr.dtype}")
        budget_arr = budget_arr.astype(np.int64)
    results: list[SearchResult | None] = [None] * n
    for shape, (tasks, ug, gidx) in _group_grids(grids, n).items():
        check_search_memory(*shape, TABLE_BYTES_PER_CELL if name == "jps_plus" else 0)
        s = _validate_cells(ug, gidx, starts, tasks, "starts")
        t = _validate_cells(ug, gidx, goals, tasks, "goals")
        if kind is None or maps is None:
            sub_maps = None
        elif isinstance(maps, np.ndarray) and len(tasks) == n:
            sub_maps = maps
        else:  # stacked straight into the reused float64 buffer
            parts = [np.asarray(maps[int(i)]) for i in tasks]
            for i, part in zip(tasks, parts, strict=True):
                if part.shape != shape:
                    raise TranspathError(f"maps[{int(i)}]: expected shape {shape} ({kind}), "
                                         f"got {part.shape}")
            sub_maps = _WORKSPACE.scratch("maps", len(parts) * shape[0] * shape[1],
                                          np.float64).reshape(len(parts), *shape)
            for j, part in enumerate(parts):
                sub_maps[j] = part
        m = _check_maps_3d(sub_maps, (len(tasks), *shape), kind)
        res = _run_batch(name, ug, gidx, s, t, m, wt, floor, corner_cutting, return_expanded, ro,
                         _NO_BUDGET if budget_arr is None else budget_arr[tasks])
        for j, i in enumerate(tasks):
            results[int(i)] = res[j]
    return results  # type: ignore[return-value]


def chunk_ranges(sizes: Sequence[int], limit: int) -> list[tuple[int, int]]:
    """Consecutive ``(lo, hi)`` index ranges whose ``sizes`` sum to at most ``limit``
    (at least one item each): how large batches of maps are cut into calls."""
    out: list[tuple[int, int]] = []
    lo, total = 0, 0
    for i, n in enumerate(sizes):
        if i > lo and total + n > limit:
            out.append((lo, i))
            lo, total = i, 0
        total += n
    if lo < len(sizes):
        out.append((lo, len(sizes)))
    return out


def warmup(algorithms: Sequence[str] | None = None) -> None:
    """Compile (or load from numba's cache) the kernels of ``algorithms`` (names or
    aliases of :data:`ALGORITHMS`; None: all of them, plus Dijkstra and line of sight)
    on a tiny grid, single calls and batches alike, so that a timed run after it
    includes no compilation. Each algorithm compiles only its own kernels (its first
    use without a warm cache takes seconds to a minute, see ``search._jit``)."""
    names = ALGORITHMS if algorithms is None else tuple(
        dict.fromkeys(_ALIASES.get(a, a) for a in algorithms))
    for name in names:
        if name not in _SPECS:
            raise TranspathError(f"algorithm: unknown {name!r}; choose from "
                                 f"{', '.join(ALGORITHMS)}")
    grid = np.zeros((3, 3), bool)
    grid[1, 1] = True
    ones = np.ones((3, 3))
    for name in names:
        m = None if _SPECS[name][2] is None else ones
        # single calls and the batch kernel (separate compiled functions); the corner
        # rule and return_expanded are run-time arguments: one compilation serves all
        if name in ("jps", "jps_plus"):
            (jps if name == "jps" else jps_plus)(grid, (0, 0), (2, 2), return_expanded=True)
        else:
            _single(name, grid, (0, 0), (2, 2), m, _SPECS[name][3], CF_FLOOR, True, True,
                    _SPECS[name][4])
        search_batch(name, grid[None], np.array([[0, 0]]), np.array([[2, 2]]),
                     None if m is None else m[None], return_expanded=True)
    if algorithms is None:
        dijkstra(grid, (0, 0))
        line_of_sight(grid, (0, 0), (2, 2))
        theta_path_cells(grid, np.array([[0, 0], [2, 1]]))


from transpath.search.solve import (  # noqa: E402 - after SearchResult, which it returns
    SOLVE_ALGORITHMS,
    goal_closeness,
    path_from_distances,
    solve,
)
