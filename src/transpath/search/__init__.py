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
  octile heuristic (plain A*, ``weight=1``) no node is ever re-opened. Without
  re-opening, GBFS still takes the shorter parent of a closed node found again
  with a smaller ``g`` (it is not expanded again, so the expansions are those of
  plain GBFS, and the path through it only gets shorter).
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
per-cell maps finite with the right shape) and raises
:class:`~transpath.errors.TranspathError` (a ``ValueError``) naming the argument at fault.

Modules, one job each (this file only re-exports): ``result`` (:class:`SearchResult`),
``checks`` (input checks, work-memory limits), ``workspace`` (reused per-thread buffers),
``best_first`` (an algorithm row of :data:`transpath.algorithms.ALGORITHMS` -> the
best-first kernel's arguments), ``single`` (one task), ``batch`` (N tasks), ``paths``
(path from a distance field, goal closeness), ``solve`` (the classic algorithms by
name), ``warmup``; ``_kernels`` / ``_jps`` the numba kernels, ``_jit`` their cache.
"""

from __future__ import annotations

from transpath.algorithms import SOLVE_ALGORITHMS
from transpath.search.batch import (
    ALGORITHMS,
    WEIGHTED,
    chunk_ranges,
    dijkstra_batch,
    search_batch,
)
from transpath.search.checks import (
    BYTES_PER_CELL,
    TABLE_BYTES_PER_CELL,
    check_search_memory,
    physical_memory,
)
from transpath.search.paths import goal_closeness, path_from_distances
from transpath.search.result import SearchResult
from transpath.search.single import (
    CF_FLOOR,
    astar,
    astar_costmap,
    astar_heuristic,
    dijkstra,
    focal_search,
    gbfs,
    jps,
    jps_plus,
    line_of_sight,
    theta_path_cells,
    theta_star,
    wastar_cf,
)
from transpath.search.solve import solve
from transpath.search.warmup import warmup
from transpath.search.workspace import release_buffers

__all__ = [
    "ALGORITHMS",
    "BYTES_PER_CELL",
    "CF_FLOOR",
    "SOLVE_ALGORITHMS",
    "TABLE_BYTES_PER_CELL",
    "WEIGHTED",
    "SearchResult",
    "astar",
    "astar_costmap",
    "astar_heuristic",
    "check_search_memory",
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
    "physical_memory",
    "release_buffers",
    "search_batch",
    "solve",
    "theta_path_cells",
    "theta_star",
    "wastar_cf",
    "warmup",
]
