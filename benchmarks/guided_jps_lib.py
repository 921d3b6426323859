"""Learned guidance over jump points: GBFS, Focal Search and WA*+CF on JPS's successors.

:func:`guided_jps_batch` runs one of

* ``"jps"``: plain JPS through the same kernel (A*'s order; the reference: same jump
  points, expansions and cost as :func:`transpath.search.jps`);
* ``"gbfs"``: greedy best-first over jump points, highest ``score`` (e.g. a PPM) at the
  jump point first, then the smaller canonical ``g + octile``, the larger g;
* ``"focal_search"``: Focal Search over jump points (``weight`` w >= 1: FOCAL holds the
  open jump points with ``f <= w * f_min``, highest score first); cost <= w * optimal;
* ``"wastar_cf"``: WA*+CF over jump points, ``f = g + octile / max(cf, cf_floor)``

on N tasks with per-task maps (scores or cf, (H, W) each, as the learned planners get
them). Out of A*'s order a jump point can be reached from several directions; each
arrival's successors are expanded (``benchmarks/guided_jps_kernels.py``), so the searches are
complete. Expansions are jump points, ``SearchResult.scanned`` the cells the jumps
stepped onto, as for :func:`transpath.search.jps`. ``spin``: a busy-wait per expansion
for the benchmark of a per-expansion cost (``benchmarks/break_even_cost.py``).

Not a planner: measured (``benchmarks/break_even_cost.py``, ``benchmarks/guided_jps.py``,
docs/results/archive/session10_break_even), it does not pay against plain JPS -- the network costs
what it costs the cell planners, and GBFS / Focal over jump points expand more jump points
than JPS, the PPM being near zero (noise) at most jump points.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

import guided_jps_kernels as G
from transpath.errors import TranspathError
from transpath.search import _jps as J
from transpath.search import _kernels as K
from transpath.search.checks import (
    check_floor,
    check_maps,
    check_search_memory,
    group_grids,
    validate_cells,
)
from transpath.search.result import SearchResult
from transpath.search.single import CF_FLOOR
from transpath.search.workspace import WORKSPACE

#: name -> (queue mode, heuristic mode, map kind, re-open closed nodes on a better g)
GUIDED: dict[str, tuple[int, int, str | None, bool]] = {
    "jps": (K.Q_ASTAR, K.H_OCTILE, None, False),
    "gbfs": (K.Q_GBFS, K.H_OCTILE, "score", False),
    "focal_search": (K.Q_FOCAL, K.H_OCTILE, "score", True),
    "wastar_cf": (K.Q_ASTAR, K.H_CF, "cf", True),
}
_NO_HEAP3 = np.empty((1, 3), np.uint64)
_NO_HEAP4 = np.empty((1, 4), np.uint64)


def guided_jps_batch(algorithm: str, grids: np.ndarray | Sequence[np.ndarray],
                     starts: np.ndarray, goals: np.ndarray,
                     maps: np.ndarray | Sequence[np.ndarray] | None = None, *,
                     weight: float = 2.0, cf_floor: float = CF_FLOOR,
                     corner_cutting: bool = True, spin: int = 0,
                     return_expanded: bool = False) -> list[SearchResult]:
    """Run ``algorithm`` (a key of :data:`GUIDED`) over jump points on N tasks.

    ``grids``, ``starts``, ``goals``: as :func:`transpath.search.search_batch`; ``maps``:
    per-task (H, W) scores (gbfs, focal_search) or cf maps (wastar_cf; >= 0), ignored by
    ``jps``. ``weight``: Focal's bound (>= 1). ``spin``: busy-wait rounds per expansion
    (``guided_jps_kernels.spin_rounds``; 0 = none). Returns one :class:`SearchResult` per task.
    """
    if algorithm not in GUIDED:
        raise TranspathError(f"algorithm: unknown {algorithm!r}; choose from "
                             f"{', '.join(GUIDED)}")
    qmode, hmode, kind, reopen = GUIDED[algorithm]
    fw = float(weight)
    if not (math.isfinite(fw) and fw >= 1.0):
        raise TranspathError(f"weight: must be a number >= 1, got {weight!r}")
    floor = check_floor(cf_floor)
    if int(spin) < 0:
        raise TranspathError(f"spin: must be >= 0, got {spin}")
    starts = np.asarray(starts)
    goals = np.asarray(goals)
    if starts.ndim != 2 or starts.shape[1] != 2:
        raise TranspathError(f"starts: expected an (N, 2) array, got shape {starts.shape}")
    n = starts.shape[0]
    if goals.shape != (n, 2):
        raise TranspathError(f"goals: expected shape ({n}, 2), got {goals.shape}")
    if n == 0:
        return []
    if kind is not None and (maps is None or len(maps) != n):
        raise TranspathError(f"maps: {algorithm} needs {n} per-task {kind} maps")
    results: list[SearchResult | None] = [None] * n
    for shape, (tasks, ug, gidx) in group_grids(grids, n).items():
        check_search_memory(*shape)
        s = validate_cells(ug, gidx, starts, tasks, "starts")
        t = validate_cells(ug, gidx, goals, tasks, "goals")
        sub = None if kind is None else np.stack([np.asarray(maps[int(i)]) for i in tasks])
        m = check_maps(sub, (len(tasks), *shape), kind)
        res = _run(qmode, hmode, kind, reopen, ug, gidx, s, t, m, fw, floor,
                   bool(corner_cutting), int(spin), bool(return_expanded))
        for j, i in enumerate(tasks):
            results[int(i)] = res[j]
    return results  # type: ignore[return-value]


def _run(qmode: int, hmode: int, kind: str | None, reopen: bool, ugrids: np.ndarray,
         gidx: np.ndarray, flat_s: np.ndarray, flat_t: np.ndarray, maps: np.ndarray,
         fw: float, floor: float, cc: bool, spin: int, want_expanded: bool
         ) -> list[SearchResult]:
    ng, h, w = ugrids.shape
    hp, wp = h + 2, w + 2
    cells = hp * wp
    nw = J.line_words(h, w)
    flat = ugrids.reshape(ng, h * w)
    pg = np.empty((ng, cells), np.uint8)
    rows = np.empty((ng, hp, nw), np.uint64)
    cols = np.empty((ng, wp, nw), np.uint64)
    g, _, cnt, parent, state, path = WORKSPACE.get(cells)
    todo = WORKSPACE.scratch("guided_todo", cells, np.uint8)
    done = WORKSPACE.scratch("guided_done", cells, np.uint8)
    focal = qmode == K.Q_FOCAL
    ka = WORKSPACE.heap(cells, 4 if qmode == K.Q_GBFS else 3)
    kb = WORKSPACE.heap(cells, 3, 1) if focal else _NO_HEAP3
    kc = WORKSPACE.heap(cells, 4, 2) if focal else _NO_HEAP4
    dummy = np.zeros((1, 1), np.float64)
    hmaps = maps if kind == "cf" else dummy
    scores = maps if kind == "score" else dummy
    sink = np.zeros(1, np.uint64)
    found, cost, exps, scans, offs, paths, expd = G.batch_for(qmode, hmode)(
        flat, gidx, h, w, flat_s, flat_t, cc, fw, hmaps, scores, floor, reopen, spin,
        want_expanded, g, cnt, parent, state, todo, done, path, ka, kb, kc, pg, rows, cols,
        sink)
    out = []
    for i in range(len(found)):
        p = paths[offs[i]:offs[i + 1]]
        cellsrc = np.stack(np.divmod(p, w), axis=1).astype(np.int64).reshape(-1, 2)
        out.append(SearchResult(bool(found[i]), cellsrc,
                                float(cost[i]) if found[i] else math.inf, int(exps[i]),
                                expd[i].reshape(h, w) if want_expanded else None,
                                int(scans[i])))
    return out
