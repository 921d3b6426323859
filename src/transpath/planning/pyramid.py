"""Path-probability guidance on maps larger than the network's tile: a coarse-to-fine pyramid.

TransPath's networks see 64x64 maps. Run on a 256x256 or 1024x1024 map directly they are
out of distribution (and their attention grows with the square of the cell count); the
shipped PPM network then guides worse than plain A*. :func:`pyramid_ppm` keeps every
network input a ``tile x tile`` (64x64) map instead:

1. **Levels.** ``k = 2**L`` is the smallest power of two with ``ceil(max(H, W) / k) <=
   tile``; the levels are ``k, k/2, ..., 1``. Level ``k``'s grid pools ``k x k`` blocks:
   a coarse cell is blocked when more than ``pool_threshold`` (0.25) of its block is
   blocked -- conservative, so that few passages appear that the map does not have. If
   that closes every coarse route between start and goal, the threshold is relaxed
   (0.5, 0.75, then "blocked only if all blocked") until one opens. The start and goal
   cells are always free.
2. **Top level: a route with the map's real passages.** A pooled grid has passages the map
   lacks (a one-cell wall is 25% of its 4x4 blocks) and loses some it has. The top-level
   route is therefore A* on the map's :class:`BlockGraph` (HPA*-style): one node per
   connected component of each ``k x k`` block, an edge where a legal move joins two
   components, so a route through it exists in the map. Its expansions count as the
   method's; no network runs at the top level. (Measured and removed, docs/results
   sessions 6-7: adding the network's own top route, checked on the graph and merged by
   maximum, expanded more nodes at a higher cost; both routes on the pooled grid did
   worst on city maps, Paris 62% of A*.)
3. **Each finer level.** Windows of ``tile x tile`` cells are placed every ``step`` (32)
   cells along the coarser route, mapped to this level (each coarse cell -> its free
   cell nearest the block centre). A window's local start and goal are the route points
   ``reach`` (28) cells behind and ahead of its centre (snapped to the nearest free cell
   of the window). All windows of all tasks go through the network in one batch; in each
   window their PPMs are stitched by maximum over ``background`` (0.3) x the coarser
   level's PPM upsampled (outside the windows the level's PPM is 0: the work grows with
   the number of windows, not with the map's area). GBFS on the stitched PPM gives this
   level's route.
4. **Native level.** The stitched full-resolution PPM is turned into the search's
   score by :func:`corridor_score`: cells within ``corridor_dilation`` (1) cells of a
   cell with PPM >= ``corridor_threshold`` (0.5) score 1.0 -- a corridor in which GBFS
   and Focal Search break the tie by f, i.e. search it like A* -- and every other cell
   keeps its PPM rounded down to ``outside_levels`` (8) bands (computed in the windows
   only, see :func:`corridor_score`'s ``boxes``): where the corridor is
   wrong, the search leaves it towards higher PPM band by band and in A* order within a
   band, which finds near-optimal detours (docs/results, session 6: continuous PPM
   outside, i.e. greedy, 107.2% cost on Paris_1_256; 8 bands 102.7%, 4 bands 101.5%, at
   51.0 / 62.1 / 65.7% of A*'s expansions).
5. **The tube.** Every free cell of the top-level route's block components, and of the
   blocks within ``tube_spread`` (2) blocks of them, scores at least ``tube`` (0.45):
   above every band off the corridor. Those components hold a path under the map's rule,
   so where the corridor breaks (a one-cell maze corridor the network misses, a window on
   a wrong route) the search follows the tube instead of flooding the map in A*'s order;
   two blocks wide, it holds near-straight paths. Only where the top level pools
   ``tube_from`` (4) or more cells a side (maps over 128 cells): at 128 the windows cover
   most of the map and the network's own bands guide better.
6. **Skipped levels** (``skip_levels``, on): from the top level's block route straight
   to the full resolution. Pooled intermediate levels close one-cell corridors and open
   walls, and their routes placed the full-size windows on wrong routes.

   Measured (docs/results, session 11; MovingAI maps at native size, 245 tasks, GBFS+PPM):
   19.7% of A*'s expansions at 100.84% cost with both, mazes 10-27% (103-113% before);
   a tube at 0.05 one block wide: 22.2% at 101.60%; that tube and skipped levels: 13.4% at
   101.42% (random maps 107%).

Every network call is a batch of ``tile x tile`` inputs, so network memory is bounded
by the batch size whatever the map size, and the number of windows grows with the route
length (not the area). Tasks are guided in groups of at most :data:`GROUP_CELLS` map cells;
a :class:`PyramidCache` (a planner keeps one) holds each map's pooled fractions and block
graphs, found again by the map's content, and the zeroed level arrays the next group or
call reuses. The coarse-level GBFS runs are the method's own search work:
their expansions are returned (``guide_expansions``) and :class:`~transpath.planning.planners.Planner`
adds them to the task's expansions. Coarse routes allow corner cutting by default (a
diagonal between two pooled blocks says little about the cells inside them; forbidding it
measured worse); the final search on the real map uses the planner's rule.

Grids are (H, W) ``bool``, True = blocked, indexed (row, col); starts and goals (row, col).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from transpath.errors import TranspathError

#: ``predict(grids (B, tile, tile) bool, starts (B, 2), goals (B, 2)) -> (B, tile, tile)``
#: float PPM in [0, 1].
Predict = Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]

#: Pool thresholds tried in order when a coarser one disconnects start and goal.
RELAXED_THRESHOLDS: tuple[float, ...] = (0.5, 0.75, 1.0 - 1e-9)


@dataclass(frozen=True)
class PyramidConfig:
    """Parameters of :func:`pyramid_ppm` (see the module docstring)."""

    tile: int = 64
    step: int = 32
    reach: int = 28
    background: float = 0.3
    pool_threshold: float = 0.25
    corridor_threshold: float = 0.5
    corridor_dilation: int = 1
    outside_levels: int = 8  # outside the corridor the PPM is rounded down to this many levels
    tube: float = 0.45  # the least score of the top-level route's block components (0: off)
    tube_spread: int = 2  # ... and of every free cell within this many blocks of them
    tube_from: int = 4  # only where the top level pools at least this many cells a side
    skip_levels: bool = True  # from the top level's block route straight to full size
    #: maps up to this side go through the network whole, not the pyramid (None: the
    #: largest side the weights were trained on, for the planners of native_planners;
    #: see native_side)
    native: int | None = None
    #: the planners that guide maps up to the weights' training size whole by default.
    #: Measured (docs/results, session 12; weights trained on 64 and 128, suite at 128):
    #: GBFS+PPM 67.9% -> 38.9% of A*'s expansions (cost 100.2% -> 105.0%); FS+PPM 76.1%
    #: -> 79.0%, 120.3% on the held-out families with the paper's order (``focal-ppm-paper``
    #: keeps the pyramid). WA*+PPM (session 13, suite at 128): whole-map PPM 14-102% of A*
    #: where the pyramid's gives 74-123%. FS+PPM in WA*+PPM's order (session 17, suite at 128,
    #: no safeguard): 53.2% whole against 76.4% through the pyramid (held-out families 62.4%
    #: against 71.5%; movingai-random 87.1% against 172.6%), at 101.7% cost against 100.1%
    native_planners: tuple[str, ...] = ("gbfs-ppm", "wastar-ppm", "focal-ppm")

    def __post_init__(self) -> None:
        if self.tile < 8 or self.tile % 8:
            raise TranspathError(f"pyramid: tile must be a multiple of 8, >= 8, got {self.tile}")
        if not 1 <= self.step <= self.tile:
            raise TranspathError(f"pyramid: step must be in [1, tile], got {self.step}")
        if not 1 <= 2 * self.reach < self.tile:
            raise TranspathError(f"pyramid: reach must be in [1, tile / 2), got {self.reach}")
        if not 0.0 <= self.pool_threshold < 1.0:
            raise TranspathError("pyramid: pool_threshold must be in [0, 1)")
        if not 0.0 <= self.background < 1.0:
            raise TranspathError("pyramid: background must be in [0, 1)")
        if not 0.0 <= self.tube < 1.0:
            raise TranspathError("pyramid: tube must be in [0, 1)")
        if self.tube_spread < 0:
            raise TranspathError("pyramid: tube_spread must be >= 0")
        if self.tube_from < 2:
            raise TranspathError("pyramid: tube_from must be >= 2")
        if self.native is not None and not 8 <= self.native <= 4096:
            raise TranspathError(f"pyramid: native must be in 8..4096, got {self.native}")


def native_side(cfg: PyramidConfig, weights_metadata: dict | None = None,
                planner: str | None = None) -> int:
    """The largest map side guided by one network call on the whole map: ``cfg.native``
    if set, else, for a ``planner`` (base name) of ``cfg.native_planners`` or None, the
    largest of the weights' ``train_map_sizes`` (metadata written by ``transpath export``;
    64 when absent or unreadable); at least ``cfg.tile``, at most 256."""
    import json

    if cfg.native is not None:
        return max(cfg.native, cfg.tile)
    side = cfg.tile
    if planner is not None and planner not in cfg.native_planners:
        return side
    raw = (weights_metadata or {}).get("train_map_sizes")
    if raw:
        try:
            sizes = json.loads(raw) if isinstance(raw, str) else list(raw)
            side = max([side, *(int(v) for v in sizes)])
        except (ValueError, TypeError):
            pass
    return min(side, 256)

#: Windows of one level whose box and ends agree to within this many cells share one
#: network input (short routes give near-identical windows).
SHARE_CELLS = 4


@dataclass
class _Task:
    grid: np.ndarray
    start: tuple[int, int]
    goal: tuple[int, int]
    levels: list[int]
    owner: int = 0  # the task's index in its group
    level: int = 0  # index into levels of the next level to compute
    ppm: np.ndarray | None = None  # the last computed level's stitched PPM
    route: list[tuple[int, int]] | None = None  # the last computed level's route
    next_route: list[tuple[int, int]] | None = None  # the route already on the next level
    guide_expansions: int = 0
    windows: int = 0
    # the corners of the windows written in ppm (None: a top-level array, not pooled); at
    # the end, those of the full-resolution level
    boxes: list[tuple[int, int]] | None = None
    map_key: bytes = b""  # the grid's content key in the PyramidCache
    # the top-level route's block components: (block row, block col, component id) and the
    # block graph's labels (the tube, see corridor_score's caller _scores)
    tube: list[tuple[int, int, int]] | None = None
    tube_graph: BlockGraph | None = None


def needs_pyramid(shape: tuple[int, int], tile: int = 64) -> bool:
    """Whether a grid of ``shape`` (H, W) is larger than one network tile."""
    return max(shape) > tile


def pyramid_levels(shape: tuple[int, int], tile: int = 64) -> list[int]:
    """Pool factors from the top level down to 1, e.g. ``[4, 2, 1]`` for 256x256, tile 64."""
    k = 1
    while math.ceil(max(shape) / k) > tile:
        k *= 2
    out = []
    while k >= 1:
        out.append(k)
        k //= 2
    return out


def _task_levels(shape: tuple[int, int], cfg: PyramidConfig) -> list[int]:
    """The levels a task descends: :func:`pyramid_levels`, or with ``cfg.skip_levels`` its
    top level and the full resolution only."""
    levels = pyramid_levels(shape, cfg.tile)
    return [levels[0], 1] if cfg.skip_levels and len(levels) > 2 else levels


def pool_fraction(grid: np.ndarray, k: int) -> np.ndarray:
    """Blocked fraction of each ``k x k`` block: (ceil(H/k), ceil(W/k)) float; the part of a
    block beyond the map's edge counts as blocked."""
    h, w = grid.shape
    ph, pw = -(-h // k) * k, -(-w // k) * k
    p = np.ones((ph, pw), dtype=np.float32)
    p[:h, :w] = grid
    return p.reshape(ph // k, k, pw // k, k).mean(axis=(1, 3))


def _connected(grid: np.ndarray, a: tuple[int, int], b: tuple[int, int]) -> bool:
    from scipy import ndimage

    lab, _ = ndimage.label(~grid, structure=np.ones((3, 3), dtype=bool))
    return bool(lab[a] > 0 and lab[a] == lab[b])


def level_grid(grid: np.ndarray, k: int, start: tuple[int, int], goal: tuple[int, int],
               threshold: float = 0.25, fraction: np.ndarray | None = None) -> np.ndarray:
    """The level-``k`` grid of a task: ``k x k`` blocks pooled at ``threshold`` (relaxed
    until the task's coarse start and goal connect), start and goal free. ``k == 1``: the
    grid itself."""
    if k == 1:
        return grid
    frac = pool_fraction(grid, k) if fraction is None else fraction
    cs, cg = (start[0] // k, start[1] // k), (goal[0] // k, goal[1] // k)
    g = frac > threshold
    for thr in (threshold, *[t for t in RELAXED_THRESHOLDS if t > threshold]):
        g = frac > thr
        g[cs] = False
        g[cg] = False
        if _connected(g, cs, cg):
            break
    return g


def _block_cell(grid: np.ndarray, r: int, c: int, f: int) -> tuple[int, int] | None:
    """The free cell of ``grid`` in block (r, c) of size ``f`` nearest the block centre."""
    sub = grid[r * f:(r + 1) * f, c * f:(c + 1) * f]
    fr, fc = np.nonzero(~sub)
    if len(fr) == 0:
        return None
    i = int(np.argmin((fr - (sub.shape[0] - 1) / 2) ** 2 + (fc - (sub.shape[1] - 1) / 2) ** 2))
    return r * f + int(fr[i]), c * f + int(fc[i])


def _snap(sub: np.ndarray, a: tuple[int, int]) -> tuple[int, int] | None:
    """``a`` if free in ``sub``, else the nearest free cell (None if all blocked)."""
    if not sub[a]:
        return a
    fr, fc = np.nonzero(~sub)
    if len(fr) == 0:
        return None
    i = int(np.argmin((fr - a[0]) ** 2 + (fc - a[1]) ** 2))
    return int(fr[i]), int(fc[i])


def route_windows(grid: np.ndarray, route: Sequence[tuple[int, int]], cfg: PyramidConfig
                  ) -> list[tuple[np.ndarray, tuple[int, int], tuple[int, int], int, int]]:
    """Windows along ``route`` (cells of ``grid``): (tile x tile bool window, local start,
    local goal, top row, left column); cells beyond the grid's edge are blocked."""
    h, w = grid.shape
    t = cfg.tile
    pts = np.asarray(route, dtype=np.float64).reshape(-1, 2)
    d = np.r_[0.0, np.cumsum(np.hypot(*np.diff(pts, axis=0).T))] if len(pts) > 1 else np.zeros(1)
    length = float(d[-1])
    n = max(1, math.ceil(length / cfg.step))
    out = []
    for a in np.linspace(0.0, length, n + 1):
        i0 = min(int(np.searchsorted(d, max(0.0, a - cfg.reach))), len(pts) - 1)
        i1 = int(np.searchsorted(d, min(length, a + cfg.reach), side="right")) - 1
        i1 = min(max(i1, i0), len(pts) - 1)
        p0, p1 = pts[i0].astype(int), pts[i1].astype(int)
        r0 = int(np.clip((p0[0] + p1[0]) // 2 - t // 2, 0, max(0, h - t)))
        c0 = int(np.clip((p0[1] + p1[1]) // 2 - t // 2, 0, max(0, w - t)))
        sub = np.ones((t, t), dtype=bool)
        part = grid[r0:r0 + t, c0:c0 + t]
        sub[:part.shape[0], :part.shape[1]] = part
        a0 = (int(p0[0]) - r0, int(p0[1]) - c0)
        a1 = (int(p1[0]) - r0, int(p1[1]) - c0)
        if min(a0 + a1) < 0 or max(a0 + a1) >= t:
            continue
        s0, s1 = _snap(sub, a0), _snap(sub, a1)
        if s0 is None or s1 is None:
            continue
        out.append((sub, s0, s1, r0, c0))
    return out


def corridor_score(ppm: np.ndarray, threshold: float = 0.5, dilation: int = 1,
                   levels: int = 0, boxes: Sequence[tuple[int, int]] | None = None,
                   tile: int = 64) -> np.ndarray:
    """The search score of a stitched PPM: 1.0 on the corridor (cells within ``dilation``
    cells of PPM >= ``threshold``), the PPM (capped at 0.99; with ``levels`` > 0 rounded
    down to multiples of 1 / ``levels``) elsewhere; float32. ``boxes``: the top-left
    corners of the ``tile x tile`` windows outside which ``ppm`` is 0 -- the score is then
    computed in those windows (and ``dilation`` cells around them) only; the same values."""
    if boxes is not None:
        return _corridor_in_boxes(ppm, threshold, dilation, levels, boxes, tile)
    from scipy import ndimage

    core = ppm >= threshold
    if dilation > 0:
        core = ndimage.binary_dilation(core, structure=np.ones((3, 3), bool),
                                       iterations=int(dilation))
    out = np.minimum(ppm, 0.99)
    if levels > 0:
        out = np.floor(out * levels) / levels
    return np.where(core, np.float32(1.0), out).astype(np.float32)


@dataclass(frozen=True)
class BlockGraph:
    """The connected components of a grid's ``k x k`` blocks as a graph (HPA*-style).

    ``labels``: (ceil(H/k) * k, ceil(W/k) * k) int32, each free cell's component (1..n; 0 =
    blocked or beyond the edge); ``cells``: (n + 1, 2) int, each component's free cell
    nearest its centroid (row, col); ``edges``: (n + 1, n + 1) sparse symmetric matrix,
    the octile distance between two components' cells where some move of the map's rule
    joins them. Two components joined by a chain of edges are connected in the map, and
    vice versa: unlike a pooled grid, the graph has exactly the map's passages.
    """

    k: int
    labels: np.ndarray
    cells: np.ndarray
    edges: object  # scipy.sparse.csr_matrix

    def route(self, start: tuple[int, int], goal: tuple[int, int]
              ) -> tuple[list[tuple[int, int]] | None, int, float]:
        """A* from ``start``'s component to ``goal``'s (cells of the map). Returns (the
        components' cells from start to goal, or None when they do not connect; the
        components expanded; the route's cost)."""
        import heapq

        s, g = int(self.labels[start]), int(self.labels[goal])
        indptr, indices, weights = self.edges.indptr, self.edges.indices, self.edges.data
        cells = self.cells

        def h(v: int) -> float:
            dr, dc = abs(int(cells[v, 0] - cells[g, 0])), abs(int(cells[v, 1] - cells[g, 1]))
            return max(dr, dc) + (math.sqrt(2.0) - 1.0) * min(dr, dc)

        # A* with the octile distance between component cells: consistent, as every edge
        # costs the octile distance between its ends
        best = {s: 0.0}
        parent = {s: s}
        closed: set[int] = set()
        heap = [(h(s), 0.0, s)]
        while heap:
            _, d, v = heapq.heappop(heap)
            if v in closed:
                continue
            closed.add(v)
            if v == g:
                break
            for e in range(indptr[v], indptr[v + 1]):
                u = int(indices[e])
                du = d + float(weights[e])
                if du < best.get(u, math.inf):
                    best[u] = du
                    parent[u] = v
                    heapq.heappush(heap, (du + h(u), du, u))
        if g not in closed:
            return None, len(closed), math.inf
        chain = [g]
        while chain[-1] != s:
            chain.append(parent[chain[-1]])
        out = [(int(cells[c, 0]), int(cells[c, 1])) for c in reversed(chain)]
        out[0], out[-1] = start, goal
        return out, len(closed), best[g]


def block_graph(grid: np.ndarray, k: int, corner_cutting: bool = True) -> BlockGraph:
    """The :class:`BlockGraph` of ``grid`` ((H, W) bool, True = blocked) at block size
    ``k`` under the move rule ``corner_cutting``."""
    from scipy import ndimage, sparse

    h, w = grid.shape
    bh, bw = -(-h // k), -(-w // k)
    free = np.zeros((bh * k, bw * k), dtype=bool)
    free[:h, :w] = ~np.asarray(grid, dtype=bool)
    # label all blocks at once: a stack of k x k blocks, connected within a block only
    st = np.zeros((3, 3, 3), dtype=bool)
    st[1] = True if corner_cutting else ndimage.generate_binary_structure(2, 1)
    stack = free.reshape(bh, k, bw, k).transpose(0, 2, 1, 3).reshape(-1, k, k)
    lab, n = ndimage.label(stack, structure=st)
    labels = lab.reshape(bh, bw, k, k).transpose(0, 2, 1, 3).reshape(bh * k, bw * k)
    labels = labels.astype(np.int32)
    rr, cc = np.nonzero(labels)
    ids = labels[rr, cc]
    size = np.maximum(np.bincount(ids, minlength=n + 1), 1)
    mr = np.bincount(ids, rr, minlength=n + 1) / size
    mc = np.bincount(ids, cc, minlength=n + 1) / size
    # each component's cell nearest its centroid (the first in raster order on a tie)
    d = (rr - mr[ids]) ** 2 + (cc - mc[ids]) ** 2
    best = np.full(n + 1, np.inf)
    np.minimum.at(best, ids, d)
    near = np.flatnonzero(d == best[ids])
    _, first = np.unique(ids[near], return_index=True)
    first = near[first]
    cells = np.zeros((n + 1, 2), dtype=np.int64)
    cells[ids[first]] = np.stack([rr[first], cc[first]], axis=1)
    a_parts, b_parts = [], []
    hh, ww = labels.shape
    for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):  # every move once, across blocks only
        c0, c1 = max(0, -dc), ww - max(0, dc)
        a = labels[:hh - dr, c0:c1]
        b = labels[dr:, c0 + dc:c1 + dc]
        ok = (a > 0) & (b > 0) & (a != b)
        if dr and dc and not corner_cutting:
            ok &= free[:hh - dr, c0 + dc:c1 + dc] & free[dr:, c0:c1]
        a_parts.append(a[ok])
        b_parts.append(b[ok])
    a = np.concatenate(a_parts).astype(np.int64)
    b = np.concatenate(b_parts).astype(np.int64)
    pair = np.unique(np.minimum(a, b) * (n + 1) + np.maximum(a, b))
    a, b = pair // (n + 1), pair % (n + 1)
    d = np.abs(cells[a] - cells[b])
    cost = d.max(axis=1) + (math.sqrt(2.0) - 1.0) * d.min(axis=1) + 1e-6
    edges = sparse.coo_matrix((np.r_[cost, cost], (np.r_[a, b], np.r_[b, a])),
                              shape=(n + 1, n + 1)).tocsr()
    return BlockGraph(k, labels, cells, edges)


def _corridor_in_boxes(ppm: np.ndarray, threshold: float, dilation: int, levels: int,
                       boxes: Sequence[tuple[int, int]], tile: int) -> np.ndarray:
    """:func:`corridor_score` of a PPM that is 0 outside the windows ``boxes``."""
    h, w = ppm.shape
    d = max(0, int(dilation))
    out = np.zeros((h, w), np.float32)
    for r0, c0 in sorted(set(boxes)):
        # the window and d cells around it are written; 2d around it are read
        wr0, wc0 = max(0, r0 - d), max(0, c0 - d)
        wr1, wc1 = min(h, r0 + tile + d), min(w, c0 + tile + d)
        rr0, rc0 = max(0, r0 - 2 * d), max(0, c0 - 2 * d)
        rr1, rc1 = min(h, r0 + tile + 2 * d), min(w, c0 + tile + 2 * d)
        sc = corridor_score(ppm[rr0:rr1, rc0:rc1], threshold, dilation, levels)
        out[wr0:wr1, wc0:wc1] = sc[wr0 - rr0:wr1 - rr0, wc0 - rc0:wc1 - rc0]
    return out


def _route(grid: np.ndarray, start: tuple[int, int], goal: tuple[int, int],
           ppm: np.ndarray, corner_cutting: bool) -> tuple[list[tuple[int, int]] | None, int]:
    """GBFS on ``ppm``: the route (None if not found) and its expansions."""
    from transpath.search import gbfs

    r = gbfs(grid, start, goal, ppm, corner_cutting=corner_cutting)
    route = [(int(a), int(b)) for a, b in r.path] if r.found else None
    return route, int(r.expansions)


def _refine_route(task: _Task, g: np.ndarray, f: int) -> list[tuple[int, int]]:
    """The coarser level's route mapped onto this level's grid ``g`` (pool ratio ``f``)."""
    k = task.levels[task.level]
    cs, cg = (task.start[0] // k, task.start[1] // k), (task.goal[0] // k, task.goal[1] // k)
    if task.next_route is not None:
        route, task.next_route = task.next_route, None
        return route
    assert task.route is not None
    mid = [_block_cell(g, r, c, f) for r, c in task.route[1:-1]]
    return [cs, *[p for p in mid if p is not None], cg]


_Input = tuple[np.ndarray, tuple[int, int], tuple[int, int]]  # (window, local start, goal)
_Placed = list[tuple[int, int, int]]  # (network input index, top row, left column)


def _coarse_cells(task: _Task, k: int) -> tuple[tuple[int, int], tuple[int, int]]:
    return (task.start[0] // k, task.start[1] // k), (task.goal[0] // k, task.goal[1] // k)


_Background = tuple[np.ndarray, int, float]  # (coarser level's PPM, pool ratio, weight)


def _plan_level(task: _Task, g: np.ndarray, cfg: PyramidConfig, inputs: list[_Input],
                shared: dict[tuple[int, ...], tuple[int, int, int]]
                ) -> tuple[_Placed, _Background | None]:
    """Queue the network inputs of a task's next level on its level grid ``g``; returns
    where their outputs go and the background (None at the top level)."""
    k = task.levels[task.level]
    if task.ppm is None:  # the top level: no network (its route is the block graph's)
        return [], None
    f = task.levels[task.level - 1] // k
    bg = (task.ppm, f, cfg.background)  # the background, computed in the windows only
    placed: _Placed = []
    q = SHARE_CELLS
    for sub, a0, a1, r0, c0 in route_windows(g, _refine_route(task, g, f), cfg):
        # near-identical windows (same box and ends to within SHARE_CELLS cells) share one
        # network input
        key = (task.owner, task.level, r0 // q, c0 // q, *(v // q for v in a0 + a1))
        if key not in shared:
            shared[key] = (len(inputs), r0, c0)
            inputs.append((sub, a0, a1))
        placed.append(shared[key])
    return placed, bg


def _stitch(g: np.ndarray, placed: _Placed, bg: _Background | None, out: np.ndarray,
            tile: int, pool: _Pool) -> np.ndarray:
    """A level's PPM: in each window, the maximum of the network output and the background
    (``weight`` x the coarser level's PPM, upsampled); 0 outside the windows, so that the
    work grows with the number of windows, not with the map's area (below the top level
    the array comes from ``pool``)."""
    h, w = g.shape
    if bg is None:  # top level: no network output, the route is marked later
        return np.zeros((h, w), np.float32)
    coarse, f, weight = bg
    ppm = pool.take((h, w))
    for i, r0, c0 in placed:
        hh, ww = min(tile, h - r0), min(tile, w - c0)
        rows = np.minimum(np.arange(r0, r0 + hh) // f, coarse.shape[0] - 1)
        cols = np.minimum(np.arange(c0, c0 + ww) // f, coarse.shape[1] - 1)
        win = ppm[r0:r0 + hh, c0:c0 + ww]
        np.maximum(win, weight * coarse[rows[:, None], cols[None, :]], out=win)
        np.maximum(win, out[i][:hh, :ww], out=win)
    return ppm


def _on_level(cells: Sequence[tuple[int, int]], k: int) -> list[tuple[int, int]]:
    """Map cells to level ``k`` (cell // k), dropping consecutive repeats."""
    out: list[tuple[int, int]] = []
    for r, c in cells:
        p = (r // k, c // k)
        if not out or out[-1] != p:
            out.append(p)
    return out


def _top_route(task: _Task, graph: BlockGraph) -> list[tuple[int, int]] | None:
    """The top level's route: A* through the block graph (None when start and goal do not
    connect); the next level's route is the same, on its grid."""
    cells, exps, _ = graph.route(task.start, task.goal)
    task.guide_expansions += exps
    if cells is None:
        return None
    k = graph.k
    task.tube = list(dict.fromkeys((r // k, c // k, int(graph.labels[r, c])) for r, c in cells))
    task.tube_graph = graph
    task.next_route = _on_level(cells, task.levels[1])
    return _on_level(cells, graph.k)


def _advance(task: _Task, g: np.ndarray, ppm: np.ndarray, corner_cutting: bool,
             graph: BlockGraph | None = None, pool: _Pool | None = None,
             boxes: list[tuple[int, int]] | None = None) -> None:
    """Store a level's PPM (``boxes``: the windows written in it when it came from
    ``pool``; the coarser level's array goes back there); above the full resolution, find
    the route the next level refines (at the top level A* through ``graph``, marked in
    the PPM as the guidance; below it GBFS on the PPM)."""
    k = task.levels[task.level]
    if k > 1:
        cs, cg = _coarse_cells(task, k)
        top = task.level == 0
        if top:
            route = _top_route(task, graph) if graph is not None else None
        else:
            route, exps = _route(g, cs, cg, ppm, corner_cutting)
            task.guide_expansions += exps
        if route is None:  # keep the coarser route, or a straight line
            f = task.levels[task.level - 1] // k if task.route is not None else 1
            route = ([(r * f + f // 2, c * f + f // 2) for r, c in task.route]
                     if task.route is not None else [cs, cg])
        task.route = route
        if top:  # the route is the guidance
            rc = np.array(route)
            ppm[rc[:, 0], rc[:, 1]] = 1.0
    if pool is not None and task.ppm is not None and task.boxes is not None:
        pool.give(task.ppm, task.boxes)  # the coarser level is no longer needed
    task.ppm = ppm
    task.boxes = boxes
    task.level += 1


def _scores(tasks: Sequence[_Task], cfg: PyramidConfig) -> tuple[list[np.ndarray], np.ndarray]:
    """Each task's score map (:func:`corridor_score` of its full-resolution PPM, in its
    windows only, raised to ``cfg.tube`` on its tube) and its coarse-route expansions."""
    maps = [corridor_score(t.ppm, cfg.corridor_threshold, cfg.corridor_dilation,  # type: ignore[arg-type]
                           cfg.outside_levels, None if t.boxes is None else list(t.boxes),
                           cfg.tile) for t in tasks]
    if cfg.tube > 0:
        for t, m in zip(tasks, maps, strict=True):
            if t.tube is not None and t.tube_graph is not None and \
                    t.tube_graph.k >= cfg.tube_from:
                mark_tube(m, t.tube_graph, t.tube, cfg.tube, cfg.tube_spread)
    return maps, np.array([t.guide_expansions for t in tasks], dtype=np.int64)


def mark_tube(score: np.ndarray, graph: BlockGraph, tube: Sequence[tuple[int, int, int]],
              value: float, spread: int = 0) -> None:
    """Raise ``score`` ((H, W) float32, in place) to at least ``value`` on the free cells of
    the block components ``tube`` ((block row, block col, component id) of ``graph``).

    The components of the top-level route (A* through the map's :class:`BlockGraph`) hold
    a path from start to goal under the map's move rule: consecutive components touch by a
    legal move and each is connected. Where the network's corridor breaks (a wrong window,
    a one-cell maze corridor the network misses), GBFS and Focal Search then leave it for
    the tube, band above every other cell off the corridor, instead of flooding the map
    in A*'s order (docs/results, session 11)."""
    k = graph.k
    h, w = score.shape
    v = np.float32(value)
    if spread > 0:
        blocks = {(br + dr, bc + dc) for br, bc, _ in tube for dr in range(-spread, spread + 1)
                  for dc in range(-spread, spread + 1)}
        for br, bc in blocks:
            r0, c0 = br * k, bc * k
            if r0 < 0 or c0 < 0 or r0 >= h or c0 >= w:
                continue
            r1, c1 = min(h, r0 + k), min(w, c0 + k)
            blk = score[r0:r1, c0:c1]
            on = graph.labels[r0:r1, c0:c1] > 0
            np.maximum(blk, np.where(on, v, np.float32(0.0)), out=blk)
        return
    for br, bc, cid in tube:
        r0, c0 = br * k, bc * k
        r1, c1 = min(h, r0 + k), min(w, c0 + k)
        if r0 >= h or c0 >= w:
            continue
        blk = score[r0:r1, c0:c1]
        on = graph.labels[r0:r1, c0:c1] == cid
        np.maximum(blk, np.where(on, v, np.float32(0.0)), out=blk)


def pyramid_ppm(grids: Sequence[np.ndarray], starts: np.ndarray, goals: np.ndarray,
                predict: Predict, config: PyramidConfig | None = None, *,
                corner_cutting: bool = True, map_corner_cutting: bool | None = None,
                cache: PyramidCache | None = None) -> tuple[list[np.ndarray], np.ndarray]:
    """Guidance maps of N tasks on grids of any size (module docstring).

    ``grids``: N (H, W) bool arrays (True = blocked; sizes may differ); ``starts``,
    ``goals``: (N, 2) int (row, col), free cells. ``predict``: the PPM network on a batch
    of ``tile x tile`` maps (it should chunk large batches itself). ``corner_cutting``: the
    move rule of the coarse routes (planners leave it True, see above);
    ``map_corner_cutting``: the map's own rule, that of the block graph (None: the same).
    ``cache``: what to reuse across calls (a :class:`PyramidCache`; None: a fresh one).
    Tasks go through the levels together, one network batch per level, in groups of at
    most :data:`GROUP_CELLS` map cells (the next group reuses a group's level arrays).
    Returns the N score maps (float32, aligned with the grids: :func:`corridor_score` of
    the stitched PPM) and (N,) int64 expansions of the coarse-level route searches.
    """
    from transpath.search import chunk_ranges

    cfg = config or PyramidConfig()
    cache = cache if cache is not None else PyramidCache()
    rule = corner_cutting if map_corner_cutting is None else bool(map_corner_cutting)
    glist = [np.asarray(g, dtype=bool) for g in grids]
    st, gl = np.asarray(starts), np.asarray(goals)
    if len(st) != len(glist) or len(gl) != len(glist):
        raise TranspathError(f"pyramid: {len(glist)} grids but {len(st)} starts and "
                             f"{len(gl)} goals")
    keys: dict[int, bytes] = {}  # id(grid) -> content key, computed once per call
    for g in glist:
        if id(g) not in keys:
            keys[id(g)] = map_key(g)
    maps: list[np.ndarray] = []
    guide = np.zeros(len(glist), dtype=np.int64)
    for lo, hi in chunk_ranges([g.size for g in glist], GROUP_CELLS):
        tasks = [_Task(glist[i], (int(st[i][0]), int(st[i][1])), (int(gl[i][0]), int(gl[i][1])),
                       _task_levels(glist[i].shape, cfg), i - lo,
                       map_key=keys[id(glist[i])])
                 for i in range(lo, hi)]
        _descend(tasks, predict, cfg, cache, corner_cutting, rule)
        m, exps = _scores(tasks, cfg)
        for task in tasks:  # the full-resolution PPMs are in the score maps now
            if task.ppm is not None and task.boxes is not None:
                cache.pool.give(task.ppm, task.boxes)
            task.ppm = None
        maps.extend(m)
        guide[lo:hi] = exps
    return maps, guide


def _descend(tasks: list[_Task], predict: Predict, cfg: PyramidConfig, cache: PyramidCache,
             corner_cutting: bool, rule: bool) -> None:
    """Take every task from its top level to the full resolution, one network batch per
    round (every unfinished descent's next level)."""
    while True:
        todo = [task for task in tasks if task.level < len(task.levels)]
        if not todo:
            break
        inputs: list[_Input] = []
        shared: dict[tuple[int, ...], tuple[int, int, int]] = {}
        plans = []
        for task in todo:
            k = task.levels[task.level]
            frac = cache.fraction(task.map_key, task.grid, k) if k > 1 else None
            g = level_grid(task.grid, k, task.start, task.goal, cfg.pool_threshold, frac)
            plans.append((g, *_plan_level(task, g, cfg, inputs, shared)))
        out = np.zeros((0, cfg.tile, cfg.tile), np.float32)
        if inputs:
            out = np.asarray(predict(np.stack([x[0] for x in inputs]),
                                     np.array([x[1] for x in inputs], dtype=np.int64),
                                     np.array([x[2] for x in inputs], dtype=np.int64)),
                             dtype=np.float32)
        for task, (g, placed, bg) in zip(todo, plans, strict=True):
            task.windows += len(placed)
            boxes = [(r0, c0) for _, r0, c0 in placed] if bg is not None else None
            graph = None
            k = task.levels[task.level]
            if task.level == 0 and k > 1:
                graph = cache.graph(task.map_key, task.grid, k, rule)
            _advance(task, g, _stitch(g, placed, bg, out, cfg.tile, cache.pool), corner_cutting,
                     graph, cache.pool, boxes)


#: Map cells guided together (:func:`pyramid_ppm`): more tasks go in groups, so that the
#: level arrays of one group are reused by the next instead of fresh memory (which costs
#: more than the work on a VM: docs/results, sessions 7-8).
GROUP_CELLS = 1 << 24


class _Pool:
    """Zeroed float32 level arrays by shape: an array handed back is zeroed where it was
    written (its windows) and handed out again; at most ``limit`` bytes are kept."""

    def __init__(self, tile: int = 64, limit: int = 1 << 30) -> None:
        self.tile, self.limit, self.kept = tile, limit, 0
        self.free: dict[tuple[int, int], list[np.ndarray]] = {}

    def take(self, shape: tuple[int, int]) -> np.ndarray:
        """A zeroed float32 array of ``shape``."""
        have = self.free.get(shape)
        if have:
            arr = have.pop()
            self.kept -= arr.nbytes
            return arr
        return np.zeros(shape, np.float32)

    def give(self, arr: np.ndarray, boxes: Sequence[tuple[int, int]]) -> None:
        """Hand back ``arr``, written only in the ``tile x tile`` windows at ``boxes``."""
        if self.kept + arr.nbytes > self.limit:
            return
        t = self.tile
        for r0, c0 in set(boxes):
            arr[r0:r0 + t, c0:c0 + t] = 0.0
        self.free.setdefault(arr.shape, []).append(arr)
        self.kept += arr.nbytes


def map_key(grid: np.ndarray) -> bytes:
    """A key of a grid's content (shape and blake2b of its packed cells): the same map in
    another array, or the same array edited, is told apart from others by it."""
    import hashlib

    digest = hashlib.blake2b(np.packbits(grid, axis=None).tobytes(), digest_size=16).digest()
    return str(grid.shape).encode() + digest


class PyramidCache:
    """What :func:`pyramid_ppm` reuses across calls: per map (by :func:`map_key`) the
    pooled fractions and the block graphs, and zeroed level arrays. A
    :class:`~transpath.planning.planners.Planner` keeps one, so that planning again on the same map
    builds nothing twice; ``maps``: how many maps' structures are kept (least recently
    used dropped first)."""

    def __init__(self, maps: int = 4, tile: int = 64) -> None:
        from collections import OrderedDict

        self.maps = maps
        self.pool = _Pool(tile)
        self._per_map: OrderedDict[bytes, dict[tuple, object]] = OrderedDict()

    def _entry(self, key: bytes) -> dict[tuple, object]:
        entry = self._per_map.pop(key, None)
        if entry is None:
            entry = {}
            while len(self._per_map) >= self.maps:
                self._per_map.popitem(last=False)
        self._per_map[key] = entry
        return entry

    def fraction(self, key: bytes, grid: np.ndarray, k: int) -> np.ndarray:
        """:func:`pool_fraction` of ``grid`` (content key ``key``) at ``k``, once per map."""
        entry = self._entry(key)
        if ("fraction", k) not in entry:
            entry[("fraction", k)] = pool_fraction(grid, k)
        return entry[("fraction", k)]  # type: ignore[return-value]

    def graph(self, key: bytes, grid: np.ndarray, k: int, corner_cutting: bool) -> BlockGraph:
        """:func:`block_graph` of ``grid`` (content key ``key``), once per map, ``k`` and
        rule."""
        entry = self._entry(key)
        gk = ("graph", k, bool(corner_cutting))
        if gk not in entry:
            entry[gk] = block_graph(grid, k, corner_cutting)
        return entry[gk]  # type: ignore[return-value]
