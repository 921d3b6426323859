"""Batches: one algorithm on N tasks with one compiled call per grid shape
(:func:`search_batch`), Dijkstra from N sources (:func:`dijkstra_batch`), and how large
batches are cut into calls (:func:`chunk_ranges`)."""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence

import numpy as np

from transpath.algorithms import ALGORITHMS as TABLE
from transpath.algorithms import Algorithm
from transpath.algorithms import algorithm as algorithm_row
from transpath.errors import TranspathError
from transpath.search import _jps as J
from transpath.search import _kernels as K
from transpath.search.best_first import kernel_args
from transpath.search.checks import (
    TABLE_BYTES_PER_CELL,
    check_floor,
    check_maps,
    check_search_memory,
    check_weight,
    group_grids,
    validate_cells,
)
from transpath.search.result import SearchResult
from transpath.search.single import CF_FLOOR, run_one
from transpath.search.workspace import WORKSPACE, jps_buffers

#: Names accepted by :func:`search_batch` (aliases too: hl, cf, focal, theta).
ALGORITHMS: tuple[str, ...] = tuple(TABLE)
#: The algorithms that take a ``weight`` (weighted A*'s heuristic weight, Focal's bound).
WEIGHTED: tuple[str, ...] = tuple(k for k, v in TABLE.items() if v.weighted)


def _each_grid(grids: np.ndarray | Sequence[np.ndarray], n: int) -> Iterator[np.ndarray]:
    """Each task's grid: one (H, W) grid shared by all, or one of N."""
    if isinstance(grids, np.ndarray) and grids.ndim == 2:
        return iter([grids] * n)
    if len(grids) != n:
        raise TranspathError(f"grids: expected {n} grids (one per task), got {len(grids)}")
    return iter(grids)


_NO_BUDGET = np.zeros(0, np.int64)


def _run_batch(row: Algorithm, ugrids: np.ndarray, gidx: np.ndarray, flat_s: np.ndarray,
               flat_t: np.ndarray, maps: np.ndarray, weight: float, cf_floor: float,
               corner_cutting: bool, return_expanded: bool, reopen: bool,
               budgets: np.ndarray = _NO_BUDGET, resume: bool = False) -> list[SearchResult]:
    """Run one same-shape batch: task i on ``ugrids[gidx[i]]`` ((G, H, W) bool);
    ``maps`` (N, H*W) or (1, 1); ``flat_s``/``flat_t`` flat cell indices; ``budgets``
    (N,) int64 expansion limits of the best-first algorithms, or size 0; ``resume``: A*
    from there on instead of stopping."""
    g_, h, w = ugrids.shape
    hw = h * w
    flat = ugrids.reshape(g_, hw)
    cc = bool(corner_cutting)
    # the workspace's buffers (reused by the next batch: fresh memory can cost more than
    # the search on large maps, docs/results sessions 7-8)
    g, hval, cnt, parent, state, path = WORKSPACE.get(hw)
    moves = WORKSPACE.scratch("moves", g_ * hw, np.uint8).reshape(g_, hw)
    scans = None
    if row.kernel == "jps":
        hp, wp = h + 2, w + 2
        nw = J.line_words(h, w)
        pg = WORKSPACE.scratch("jps_pg", g_ * hp * wp, np.uint8).reshape(g_, hp * wp)
        rows = WORKSPACE.scratch("jps_rows", g_ * hp * nw, np.uint64).reshape(g_, hp, nw)
        cols = WORKSPACE.scratch("jps_cols", g_ * wp * nw, np.uint64).reshape(g_, wp, nw)
        jg, cnt, jparent, jstate, jpath, keys = jps_buffers(hp * wp)
        found, cost, exps, scans, offs, paths, expd = J.jps_batch(
            flat, gidx, h, w, flat_s, flat_t, cc, bool(return_expanded), jg, cnt, jparent,
            jstate, jpath, keys, pg, rows, cols)
        scans = scans.tolist()
    elif row.kernel == "jps_plus":
        found, cost, exps, scans, offs, paths, expd = jps_plus_batch(
            flat, gidx, h, w, flat_s, flat_t, cc, bool(return_expanded))
        scans = scans.tolist()
    elif row.kernel == "theta_star":
        found, cost, exps, offs, paths, expd = K.theta_star_batch(
            flat, gidx, h, w, flat_s, flat_t, cc, bool(return_expanded), g, parent, state,
            path, WORKSPACE.heap(hw, 3), moves)
    else:
        a = kernel_args(row, weight, hw, maps, np.zeros((1, 1), np.float64))
        # the batch kernel of this mode pair only: a first call compiles nothing else
        found, cost, exps, offs, paths, expd = K.best_first_batch_for(a.qmode, a.hmode)(
            flat, gidx, h, w, flat_s, flat_t, a.qmode, a.hmode, a.hweight, a.fweight, a.hmap,
            a.score, float(cf_floor), cc, bool(reopen), bool(return_expanded), g, hval, cnt,
            parent, state, path, *a.heaps, moves, budgets, bool(resume))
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


def jps_plus_batch(flat: np.ndarray, gidx: np.ndarray, h: int, w: int, flat_s: np.ndarray,
                    flat_t: np.ndarray, cc: bool, want_expanded: bool) -> tuple:
    """JPS+ on one same-shape batch, one grid at a time (each grid's jump table through
    the workspace's cache); returns what :func:`_jps.jps_plus_batch` returns, in task order."""
    g, cnt, parent, state, path, keys = jps_buffers((h + 2) * (w + 2))
    if flat.shape[0] == 1:
        pg, dist = WORKSPACE.jump_table(flat[0], h, w, cc)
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
        pg, dist = WORKSPACE.jump_table(flat[j], h, w, cc)
        fd, cs, ex, sc, offs, paths, e = J.jps_plus_batch(
            pg[None], dist[None], np.zeros(len(sel), np.int64), h, w, flat_s[sel], flat_t[sel],
            cc, want_expanded, g, cnt, parent, state, path, keys)
        found[sel], cost[sel], exps[sel], scans[sel], expd[sel] = fd, cs, ex, sc, e
        for k, i in enumerate(sel.tolist()):
            parts[i] = paths[offs[k]:offs[k + 1]]
    offsets = np.zeros(n + 1, np.int64)
    np.cumsum([len(p) for p in parts], out=offsets[1:])
    return found, cost, exps, scans, offsets, np.concatenate(parts), expd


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
    groups = group_grids(grids, n)
    if len(groups) != 1:
        raise TranspathError("grids: dijkstra_batch needs grids of one shape")
    (h, w), (idx, ug, gidx) = next(iter(groups.items()))
    s = validate_cells(ug, gidx, src, idx, "sources")
    out = K.dijkstra_batch(ug.reshape(len(ug), h * w), gidx, h, w, s, bool(corner_cutting))
    return out.reshape(n, h, w)


def search_batch(algorithm: str, grids: np.ndarray | Sequence[np.ndarray], starts: np.ndarray,
                 goals: np.ndarray, maps: np.ndarray | Sequence[np.ndarray] | None = None, *,
                 weight: float | None = None, cf_floor: float = CF_FLOOR,
                 corner_cutting: bool = True, return_expanded: bool = False,
                 reopen: bool | None = None,
                 budgets: Sequence[int] | np.ndarray | None = None,
                 on_budget: str = "stop") -> list[SearchResult]:
    """Run one algorithm on N tasks with one compiled call per grid shape.

    ``algorithm``: one of :data:`ALGORITHMS` (or an alias; ``dijkstra``: one full search
    per task, as :func:`transpath.search.solve` runs it). ``grids``: (N, H, W) bool
    (True = blocked) or a list of 2-D grids (shapes may differ); ``starts``/``goals``:
    (N, 2) (row, col); ``maps``: per-task ``h`` / ``cf`` / ``cost`` / ``score`` maps aligned
    with the grids (required by astar_heuristic, wastar_cf, astar_costmap, focal_search,
    gbfs; ignored otherwise). ``weight``/``reopen``: None = the algorithm's default (weight 1 for
    astar and the unweighted ones, 2 for wastar and focal_search); a weight given to an
    algorithm that has none (gbfs, astar_heuristic, wastar_cf, astar_costmap, theta_star,
    jps, jps_plus, dijkstra) is refused. ``budgets``: per-task expansion limits (N ints
    >= 1; best-first algorithms only, not jps, jps_plus, theta_star or dijkstra): a search
    that expands that many nodes without reaching its goal stops and reports no path
    (``found`` False, its expansions so far) with ``on_budget="stop"``; with
    ``on_budget="astar"`` (the A*-queue algorithms that re-open: astar, wastar,
    astar_heuristic, wastar_cf) it goes on from there as plain A* (open nodes re-keyed to
    g + octile, closed ones kept and re-opened when reached cheaper): an optimal path,
    and ``expansions`` counts both phases. Returns one :class:`SearchResult` per task,
    in order.
    """
    row = algorithm_row(algorithm)
    kind = row.map
    if weight is not None and not row.weighted:
        raise TranspathError(f"weight: {algorithm!r} takes no weight (only "
                             f"{', '.join(WEIGHTED)} do)")
    wt = check_weight(row.weight if weight is None else weight, row)
    ro = row.reopen if reopen is None else bool(reopen)
    floor = check_floor(cf_floor)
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
        if row.kernel != "best_first":
            raise TranspathError(f"budgets: {algorithm!r} takes no expansion budget")
        budget_arr = np.asarray(budgets)
        if (budget_arr.shape != (n,) or not np.issubdtype(budget_arr.dtype, np.integer)
                or (budget_arr < 1).any()):
            raise TranspathError(f"budgets: expected {n} integers >= 1, got shape "
                                 f"{budget_arr.shape}, dtype {budget_arr.dtype}")
        budget_arr = budget_arr.astype(np.int64)
    if on_budget not in ("stop", "astar"):
        raise TranspathError(f"on_budget: expected 'stop' or 'astar', got {on_budget!r}")
    resume = on_budget == "astar"
    if resume and not (row.kernel == "best_first" and row.queue == "astar" and ro
                       and row.heuristic != "cost"):
        raise TranspathError(f"on_budget='astar': {algorithm!r} cannot go on as A* (only "
                             "the A*-queue algorithms that re-open closed nodes can)")
    if row.kernel == "dijkstra":  # one full search per task (its field is H x W floats)
        return [run_one("dijkstra", g, s, t, corner_cutting=corner_cutting,
                        return_expanded=return_expanded)
                for g, s, t in zip(_each_grid(grids, n), starts, goals, strict=True)]
    results: list[SearchResult | None] = [None] * n
    for shape, (tasks, ug, gidx) in group_grids(grids, n).items():
        check_search_memory(*shape, TABLE_BYTES_PER_CELL if row.kernel == "jps_plus" else 0)
        s = validate_cells(ug, gidx, starts, tasks, "starts")
        t = validate_cells(ug, gidx, goals, tasks, "goals")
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
            sub_maps = WORKSPACE.scratch("maps", len(parts) * shape[0] * shape[1],
                                         np.float64).reshape(len(parts), *shape)
            for j, part in enumerate(parts):
                sub_maps[j] = part
        m = check_maps(sub_maps, (len(tasks), *shape), kind)
        res = _run_batch(row, ug, gidx, s, t, m, wt, floor, corner_cutting, return_expanded, ro,
                         _NO_BUDGET if budget_arr is None else budget_arr[tasks], resume)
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
