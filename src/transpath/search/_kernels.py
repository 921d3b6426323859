"""Numba kernels of the search engine (flat arrays only, no Python objects).

Cells are flat indices ``n = row * W + col`` into a C-ordered ``(H, W)`` grid given
as a flat ``bool`` array (True = blocked).

Priority queues are 4-ary heaps whose entries carry their keys inline: a float64
row ``(k0, k1, k2, seq)`` of ``keys`` plus the node in ``nodes``; entries compare
lexicographically on that row. ``seq`` is the insertion number, unique, so the
order is total and deterministic. A node whose ``g`` improves is pushed again
with a fresh ``seq``; its older entries become stale (their ``seq`` differs from
the node's current one, or the node is closed) and are dropped when they
surface: they are never expanded nor counted. A full heap is compacted (stale
entries removed, heap rebuilt); a capacity of ``2 * H * W + 8`` rows (see
:func:`heap_capacity`) therefore always suffices.

Key rows: f-order ``(f, -g, 0, seq)``: smaller f, then larger g, then FIFO;
score-order ``(-score, f, -g, seq)``: higher score, then smaller f, larger g, FIFO.

The search kernels (:func:`best_first`, :func:`theta_star`, :func:`dijkstra_into`)
allocate nothing: every buffer is passed in, so batches and repeated calls reuse
them, and they are compiled without numba's reference counting (``_nrt=False``),
which would otherwise dominate the run time. Per-node buffers: ``g``, ``hval``,
``seq`` (float64), ``parent``, ``touched`` (int64), ``state`` (uint8: 0 unseen,
1 open, 2 closed). ``state`` must be all zero on entry and is left all zero on
exit (only the cells listed in ``touched`` are reset), so a search costs
O(cells touched), not O(H * W).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

SQRT2 = math.sqrt(2.0)
OCT = SQRT2 - 1.0

#: queue modes of :func:`best_first`
Q_ASTAR = 0  # one heap in f-order
Q_FOCAL = 1  # OPEN (f-order), NOT-IN-FOCAL (f-order) and FOCAL (score-order)
Q_GBFS = 2  # one heap in score-order

#: heuristic modes of :func:`best_first`
H_OCTILE = 0  # hweight * octile(n, goal)
H_MAP = 1  # hmap[n]
H_CF = 2  # octile(n, goal) / max(hmap[n], cf_floor)
H_COST = 3  # octile(n, goal); hmap[n] >= 0 is a per-cell cost added to g on entering n
            # (Neural A*'s guidance cost map); the returned cost is still the path's

#: a closed node is re-opened only when its g improves by more than this
REOPEN_EPS = 1e-9

_DR = np.array([-1, 1, 0, 0, -1, -1, 1, 1], dtype=np.int64)
_DC = np.array([0, 0, -1, 1, -1, 1, -1, 1], dtype=np.int64)


def heap_capacity(cells: int) -> int:
    """Rows a heap needs for a grid of ``cells`` cells (compaction keeps it enough)."""
    return 2 * cells + 8


# --------------------------------------------------------------------------- heaps
@njit(cache=True, inline="always")
def _lt_vals(a0, a1, a2, a3, b0, b1, b2, b3):
    if a0 != b0:
        return a0 < b0
    if a1 != b1:
        return a1 < b1
    if a2 != b2:
        return a2 < b2
    return a3 < b3


@njit(cache=True, inline="always", _nrt=False)
def _sift_down(keys, nodes, size, i):
    """Move the entry at slot ``i`` down to its place."""
    x0 = keys[i, 0]
    x1 = keys[i, 1]
    x2 = keys[i, 2]
    x3 = keys[i, 3]
    node = nodes[i]
    while True:
        c = 4 * i + 1
        if c >= size:
            break
        best = c
        end = c + 4
        if end > size:
            end = size
        for j in range(c + 1, end):
            if _lt_vals(keys[j, 0], keys[j, 1], keys[j, 2], keys[j, 3],
                        keys[best, 0], keys[best, 1], keys[best, 2], keys[best, 3]):
                best = j
        if _lt_vals(keys[best, 0], keys[best, 1], keys[best, 2], keys[best, 3], x0, x1, x2, x3):
            keys[i, 0] = keys[best, 0]
            keys[i, 1] = keys[best, 1]
            keys[i, 2] = keys[best, 2]
            keys[i, 3] = keys[best, 3]
            nodes[i] = nodes[best]
            i = best
        else:
            break
    keys[i, 0] = x0
    keys[i, 1] = x1
    keys[i, 2] = x2
    keys[i, 3] = x3
    nodes[i] = node


@njit(cache=True, _nrt=False)
def heap_compact(keys, nodes, size, state, seq):
    """Drop the stale entries (node not open, or ``seq`` not the node's) and rebuild
    the heap; returns the new size."""
    j = 0
    for i in range(size):
        x = nodes[i]
        if state[x] == 1 and seq[x] == keys[i, 3]:
            keys[j, 0] = keys[i, 0]
            keys[j, 1] = keys[i, 1]
            keys[j, 2] = keys[i, 2]
            keys[j, 3] = keys[i, 3]
            nodes[j] = x
            j += 1
    i = (j - 2) // 4
    while i >= 0:
        _sift_down(keys, nodes, j, i)
        i -= 1
    return j


@njit(cache=True, inline="always", _nrt=False)
def heap_push(keys, nodes, size, k0, k1, k2, k3, node):
    """Insert an entry (a free row must exist); returns the new size."""
    i = size
    while i > 0:
        p = (i - 1) >> 2
        if _lt_vals(k0, k1, k2, k3, keys[p, 0], keys[p, 1], keys[p, 2], keys[p, 3]):
            keys[i, 0] = keys[p, 0]
            keys[i, 1] = keys[p, 1]
            keys[i, 2] = keys[p, 2]
            keys[i, 3] = keys[p, 3]
            nodes[i] = nodes[p]
            i = p
        else:
            break
    keys[i, 0] = k0
    keys[i, 1] = k1
    keys[i, 2] = k2
    keys[i, 3] = k3
    nodes[i] = node
    return size + 1


@njit(cache=True, inline="always", _nrt=False)
def heap_pop(keys, nodes, size):
    """Drop the top entry (read it first: ``nodes[0]``, ``keys[0]``); returns new size."""
    size -= 1
    if size > 0:
        keys[0, 0] = keys[size, 0]
        keys[0, 1] = keys[size, 1]
        keys[0, 2] = keys[size, 2]
        keys[0, 3] = keys[size, 3]
        nodes[0] = nodes[size]
        _sift_down(keys, nodes, size, 0)
    return size


# --------------------------------------------------------------------------- helpers
@njit(cache=True, inline="always")
def _octile(r, c, tr, tc):
    dr = abs(r - tr)
    dc = abs(c - tc)
    if dr < dc:
        return OCT * dr + dc
    return OCT * dc + dr


@njit(cache=True, inline="always", _nrt=False)
def _heuristic(n, r, c, tr, tc, hmode, hweight, hmap, cf_floor):
    if hmode == H_MAP:
        return hmap[n]
    o = _octile(r, c, tr, tc)
    if hmode == H_OCTILE or hmode == H_COST:
        return hweight * o
    cf = hmap[n]
    if cf < cf_floor:
        cf = cf_floor
    return o / cf


@njit(cache=True, _nrt=False)
def _reverse(a, k):
    i = 0
    j = k - 1
    while i < j:
        x = a[i]
        a[i] = a[j]
        a[j] = x
        i += 1
        j -= 1


@njit(cache=True, _nrt=False)
def _trace(parent, t, path_out, W):
    """Write the parent chain ending at ``t`` into ``path_out`` start-first.

    Returns (length, 8-connected cost summed from the start)."""
    k = 0
    n = t
    while n >= 0:
        path_out[k] = n
        k += 1
        n = parent[n]
    _reverse(path_out, k)
    total = 0.0
    for i in range(1, k):
        a = path_out[i - 1]
        b = path_out[i]
        ra = a // W
        rb = b // W
        total += SQRT2 if (ra != rb and a - ra * W != b - rb * W) else 1.0
    return k, total


# --------------------------------------------------------------------------- best-first
@njit(cache=True, _nrt=False)
def best_first(grid, H, W, s, t, qmode, hmode, hweight, fw, hmap, score, cf_floor, cc, reopen,
               g, hval, seq, parent, state, touched, expanded, path_out,
               ka, na, kb, nb, kc, nc):
    """Generic best-first search from ``s`` to ``t`` (flat indices) on ``grid``.

    ``qmode``: Q_ASTAR, Q_FOCAL (bound factor ``fw``) or Q_GBFS. ``hmode``: H_OCTILE
    (times ``hweight``), H_MAP or H_CF (``hmap``, floor ``cf_floor``), or H_COST
    (octile h; ``hmap`` a cell cost added to g). ``score`` is
    the secondary key of Q_FOCAL / Q_GBFS (higher first). ``cc``: corner cutting.
    ``reopen``: re-open closed nodes reached with a smaller g. ``expanded``: bool
    array of size H*W to mark, or of size 0. Heaps ``(ka, na)`` (main / OPEN),
    ``(kb, nb)`` (focal: open, not in FOCAL) and ``(kc, nc)`` (focal: FOCAL) need
    :func:`heap_capacity` rows (the last two only for Q_FOCAL).
    Returns (found, cost, expansions, path_len); the path is in ``path_out``.
    """
    mark = expanded.shape[0] > 0
    cell_cost = hmode == H_COST
    focal = qmode == Q_FOCAL
    by_score = qmode == Q_GBFS
    tr = t // W
    tc = t - tr * W
    sa = 0
    sb = 0
    sc = 0
    counter = 0.0

    state[s] = 1
    touched[0] = s
    nt = 1
    g[s] = 0.0
    hval[s] = _heuristic(s, s // W, s % W, tr, tc, hmode, hweight, hmap, cf_floor)
    seq[s] = counter
    parent[s] = -1
    fs = hval[s]
    if by_score:
        sa = heap_push(ka, na, sa, -score[s], fs, -0.0, counter, s)
    else:
        sa = heap_push(ka, na, sa, fs, -0.0, 0.0, counter, s)
    if focal:
        sc = heap_push(kc, nc, sc, -score[s], fs, -0.0, counter, s)
    counter += 1.0

    found = False
    expansions = 0
    while True:
        # ---- select the next node, dropping stale entries
        n = -1
        if focal:
            while sc > 0:
                x = nc[0]
                valid = state[x] == 1 and seq[x] == kc[0, 3]
                sc = heap_pop(kc, nc, sc)
                if valid:
                    n = x
                    break
        else:
            while sa > 0:
                x = na[0]
                valid = state[x] == 1 and seq[x] == ka[0, 3]
                sa = heap_pop(ka, na, sa)
                if valid:
                    n = x
                    break
        if n < 0:
            break
        state[n] = 2
        expansions += 1
        if mark:
            expanded[n] = True
        if n == t:
            found = True
            break
        if focal:  # make OPEN's top valid: it gives f_min below
            while sa > 0 and not (state[na[0]] == 1 and seq[na[0]] == ka[0, 3]):
                sa = heap_pop(ka, na, sa)
        # ---- expand
        r = n // W
        c = n - r * W
        gn = g[n]
        for k in range(8):
            dr = _DR[k]
            dc = _DC[k]
            rr = r + dr
            cm = c + dc
            if rr < 0 or rr >= H or cm < 0 or cm >= W:
                continue
            m = rr * W + cm
            if grid[m]:
                continue
            if k >= 4:
                if not cc and (grid[n + dr * W] or grid[n + dc]):
                    continue
                gm = gn + SQRT2
            else:
                gm = gn + 1.0
            if cell_cost:
                gm += hmap[m]
            st = state[m]
            if st == 0:
                touched[nt] = m
                nt += 1
                hval[m] = _heuristic(m, rr, cm, tr, tc, hmode, hweight, hmap, cf_floor)
            elif st == 1:
                if not gm < g[m]:
                    continue
            elif not (reopen and gm + REOPEN_EPS < g[m]):
                continue
            state[m] = 1
            g[m] = gm
            seq[m] = counter
            parent[m] = n
            fm = gm + hval[m]
            if sa == ka.shape[0]:
                sa = heap_compact(ka, na, sa, state, seq)
            if by_score:
                sa = heap_push(ka, na, sa, -score[m], fm, -gm, counter, m)
            else:
                sa = heap_push(ka, na, sa, fm, -gm, 0.0, counter, m)
            if focal:  # parked outside FOCAL until f_min is known again (below)
                if sb == kb.shape[0]:
                    sb = heap_compact(kb, nb, sb, state, seq)
                sb = heap_push(kb, nb, sb, fm, -gm, 0.0, counter, m)
            counter += 1.0
        if focal and sa > 0:
            # move the open nodes within the bound (new ones, and older ones if f_min rose)
            # into FOCAL. OPEN's top holds f_min: it was made valid above, pushes are
            # valid, and a superseded top has the f of its replacement.
            bound = fw * ka[0, 0]
            while sb > 0 and kb[0, 0] <= bound:
                x = nb[0]
                valid = state[x] == 1 and seq[x] == kb[0, 3]
                fx = kb[0, 0]
                ngx = kb[0, 1]
                sx = kb[0, 3]
                sb = heap_pop(kb, nb, sb)
                if valid:
                    if sc == kc.shape[0]:
                        sc = heap_compact(kc, nc, sc, state, seq)
                    sc = heap_push(kc, nc, sc, -score[x], fx, ngx, sx, x)

    plen = 0
    cost = np.inf
    if found:
        plen, cost = _trace(parent, t, path_out, W)
    for i in range(nt):
        state[touched[i]] = 0
    return found, cost, expansions, plen


@njit(cache=True)
def _append_path(paths, total, src, plen):
    """Append ``src[:plen]`` to the growable ``paths``; returns (paths, new total)."""
    if total + plen > paths.shape[0]:
        bigger = np.empty(max(2 * paths.shape[0], total + plen), np.int64)
        bigger[:total] = paths[:total]
        paths = bigger
    paths[total:total + plen] = src[:plen]
    return paths, total + plen


@njit(cache=True)
def best_first_batch(grids, gidx, H, W, starts, goals, qmode, hmode, hweight, fw, hmaps, scores,
                     cf_floor, cc, reopen, want_expanded):
    """Run :func:`best_first` on N tasks: task i searches ``grids[gidx[i]]`` ((G, H*W)).

    ``hmaps``/``scores``: (N, H*W), or (1, 1) when unused. Returns (found, cost,
    expansions, offsets, paths, expanded) with task i's path in
    ``paths[offsets[i]:offsets[i + 1]]``."""
    N = gidx.shape[0]
    HW = H * W
    g = np.empty(HW, np.float64)
    hval = np.empty(HW, np.float64)
    seq = np.empty(HW, np.float64)
    parent = np.empty(HW, np.int64)
    state = np.zeros(HW, np.uint8)
    touched = np.empty(HW, np.int64)
    path_tmp = np.empty(HW, np.int64)
    cap = 2 * HW + 8
    capf = cap if qmode == Q_FOCAL else 1
    ka = np.empty((cap, 4), np.float64)
    na = np.empty(cap, np.int64)
    kb = np.empty((capf, 4), np.float64)
    nb = np.empty(capf, np.int64)
    kc = np.empty((capf, 4), np.float64)
    nc = np.empty(capf, np.int64)
    found = np.zeros(N, np.bool_)
    cost = np.empty(N, np.float64)
    exps = np.empty(N, np.int64)
    offsets = np.zeros(N + 1, np.int64)
    paths = np.empty(1024, np.int64)
    expanded = np.zeros((N, HW if want_expanded else 0), np.bool_)
    use_h = hmaps.shape[1] == HW
    use_s = scores.shape[1] == HW
    total = 0
    for i in range(N):
        hm = hmaps[i] if use_h else hmaps[0]
        sm = scores[i] if use_s else scores[0]
        fd, cst, ex, plen = best_first(
            grids[gidx[i]], H, W, starts[i], goals[i], qmode, hmode, hweight, fw, hm, sm,
            cf_floor, cc, reopen, g, hval, seq, parent, state, touched, expanded[i], path_tmp,
            ka, na, kb, nb, kc, nc)
        found[i] = fd
        cost[i] = cst
        exps[i] = ex
        paths, total = _append_path(paths, total, path_tmp, plen)
        offsets[i + 1] = total
    return found, cost, exps, offsets, paths[:total], expanded


# --------------------------------------------------------------------------- dijkstra
@njit(cache=True, _nrt=False)
def dijkstra_into(grid, H, W, s, cc, dist, state, seq, keys, nodes):
    """Fill ``dist`` (size H*W, float64) with the distance from ``s``; inf elsewhere.

    ``state`` (uint8) must be zero on entry and is left 2 on every reached cell;
    ``seq`` (float64, H*W) is scratch; ``keys``/``nodes``: a heap of
    :func:`heap_capacity` rows.
    """
    for i in range(H * W):
        dist[i] = np.inf
    size = 0
    counter = 0.0
    dist[s] = 0.0
    state[s] = 1
    seq[s] = counter
    size = heap_push(keys, nodes, size, 0.0, 0.0, 0.0, counter, s)
    while size > 0:
        n = nodes[0]
        valid = state[n] == 1 and seq[n] == keys[0, 3]
        size = heap_pop(keys, nodes, size)
        if not valid:
            continue
        state[n] = 2
        dn = dist[n]
        r = n // W
        c = n - r * W
        for k in range(8):
            dr = _DR[k]
            dc = _DC[k]
            rr = r + dr
            cm = c + dc
            if rr < 0 or rr >= H or cm < 0 or cm >= W:
                continue
            m = rr * W + cm
            if grid[m] or state[m] == 2:
                continue
            if k >= 4:
                if not cc and (grid[n + dr * W] or grid[n + dc]):
                    continue
                dm = dn + SQRT2
            else:
                dm = dn + 1.0
            if dm < dist[m]:
                counter += 1.0
                dist[m] = dm
                state[m] = 1
                seq[m] = counter
                if size == keys.shape[0]:
                    size = heap_compact(keys, nodes, size, state, seq)
                size = heap_push(keys, nodes, size, dm, 0.0, 0.0, counter, m)


@njit(cache=True)
def dijkstra_batch(grids, gidx, H, W, sources, cc):
    """Distance maps (N, H*W) from ``sources[i]`` on ``grids[gidx[i]]`` ((G, H*W))."""
    N = gidx.shape[0]
    HW = H * W
    out = np.empty((N, HW), np.float64)
    state = np.zeros(HW, np.uint8)
    seq = np.empty(HW, np.float64)
    keys = np.empty((2 * HW + 8, 4), np.float64)
    nodes = np.empty(2 * HW + 8, np.int64)
    for i in range(N):
        state[:] = 0
        dijkstra_into(grids[gidx[i]], H, W, sources[i], cc, out[i], state, seq, keys, nodes)
    return out


# --------------------------------------------------------------------------- theta*
@njit(cache=True, _nrt=False)
def line_of_sight(grid, W, a, b, cc):
    """Whether the segment between the centres of cells ``a`` and ``b`` (flat) is free.

    Walks the cells whose interior the segment crosses (exact integer test). Where
    it passes exactly through a cell corner, the two side cells must also be free
    when ``cc`` (corner cutting) is False.
    """
    r = a // W
    c = a - r * W
    r1 = b // W
    c1 = b - r1 * W
    dr = abs(r1 - r)
    dc = abs(c1 - c)
    sr = 1 if r1 > r else -1
    sc = 1 if c1 > c else -1
    if grid[r * W + c]:
        return False
    ir = 0
    ic = 0
    while ir < dr or ic < dc:
        lhs = (1 + 2 * ic) * dr
        rhs = (1 + 2 * ir) * dc
        if lhs == rhs:
            if not cc and (grid[(r + sr) * W + c] or grid[r * W + c + sc]):
                return False
            r += sr
            c += sc
            ir += 1
            ic += 1
        elif lhs < rhs:
            c += sc
            ic += 1
        else:
            r += sr
            ir += 1
        if grid[r * W + c]:
            return False
    return True


@njit(cache=True, _nrt=False)
def segment_cells(W, a, b, out, k):
    """Append to ``out`` (from index ``k``) the cells whose interior the segment from
    the centre of ``a`` to the centre of ``b`` crosses, ``a`` excluded; returns the
    new length."""
    r = a // W
    c = a - r * W
    r1 = b // W
    c1 = b - r1 * W
    dr = abs(r1 - r)
    dc = abs(c1 - c)
    sr = 1 if r1 > r else -1
    sc = 1 if c1 > c else -1
    ir = 0
    ic = 0
    while ir < dr or ic < dc:
        lhs = (1 + 2 * ic) * dr
        rhs = (1 + 2 * ir) * dc
        if lhs == rhs:
            r += sr
            c += sc
            ir += 1
            ic += 1
        elif lhs < rhs:
            c += sc
            ic += 1
        else:
            r += sr
            ir += 1
        out[k] = r * W + c
        k += 1
    return k


@njit(cache=True, inline="always")
def _euclid(a, b, W):
    ra = a // W
    rb = b // W
    dr = ra - rb
    dc = (a - ra * W) - (b - rb * W)
    return math.sqrt(dr * dr + dc * dc)


@njit(cache=True, _nrt=False)
def theta_star(grid, H, W, s, t, cc, g, seq, parent, state, touched, expanded, path_out,
               keys, nodes):
    """Theta* (Nash et al. 2007) between cell centres, Euclidean heuristic, f-order,
    no re-opening. Returns (found, cost, expansions, n_vertices); the turning points
    are in ``path_out``."""
    mark = expanded.shape[0] > 0
    size = 0
    counter = 0.0
    state[s] = 1
    touched[0] = s
    nt = 1
    g[s] = 0.0
    seq[s] = counter
    parent[s] = s
    size = heap_push(keys, nodes, size, _euclid(s, t, W), -0.0, 0.0, counter, s)
    counter += 1.0
    found = False
    expansions = 0
    while size > 0:
        n = nodes[0]
        valid = state[n] == 1 and seq[n] == keys[0, 3]
        size = heap_pop(keys, nodes, size)
        if not valid:
            continue
        state[n] = 2
        expansions += 1
        if mark:
            expanded[n] = True
        if n == t:
            found = True
            break
        r = n // W
        c = n - r * W
        p = parent[n]
        for k in range(8):
            dr = _DR[k]
            dc = _DC[k]
            rr = r + dr
            cm = c + dc
            if rr < 0 or rr >= H or cm < 0 or cm >= W:
                continue
            m = rr * W + cm
            if grid[m] or state[m] == 2:
                continue
            if k >= 4:
                if not cc and (grid[n + dr * W] or grid[n + dc]):
                    continue
                step = SQRT2
            else:
                step = 1.0
            if p != n and line_of_sight(grid, W, p, m, cc):
                gm = g[p] + _euclid(p, m, W)
                par = p
            else:
                gm = g[n] + step
                par = n
            if state[m] == 0:
                touched[nt] = m
                nt += 1
            elif not gm < g[m]:
                continue
            state[m] = 1
            g[m] = gm
            seq[m] = counter
            parent[m] = par
            if size == keys.shape[0]:
                size = heap_compact(keys, nodes, size, state, seq)
            size = heap_push(keys, nodes, size, gm + _euclid(m, t, W), -gm, 0.0, counter, m)
            counter += 1.0
    k = 0
    cost = np.inf
    if found:
        n = t
        while True:
            path_out[k] = n
            k += 1
            if parent[n] == n:
                break
            n = parent[n]
        _reverse(path_out, k)
        cost = 0.0
        for i in range(1, k):
            cost += _euclid(path_out[i - 1], path_out[i], W)
    for i in range(nt):
        state[touched[i]] = 0
    return found, cost, expansions, k


@njit(cache=True)
def theta_star_batch(grids, gidx, H, W, starts, goals, cc, want_expanded):
    """Theta* on N tasks (task i on ``grids[gidx[i]]``); returns (found, cost,
    expansions, offsets, vertices, expanded)."""
    N = gidx.shape[0]
    HW = H * W
    g = np.empty(HW, np.float64)
    seq = np.empty(HW, np.float64)
    parent = np.empty(HW, np.int64)
    state = np.zeros(HW, np.uint8)
    touched = np.empty(HW, np.int64)
    path_tmp = np.empty(HW, np.int64)
    keys = np.empty((2 * HW + 8, 4), np.float64)
    nodes = np.empty(2 * HW + 8, np.int64)
    found = np.zeros(N, np.bool_)
    cost = np.empty(N, np.float64)
    exps = np.empty(N, np.int64)
    offsets = np.zeros(N + 1, np.int64)
    paths = np.empty(1024, np.int64)
    expanded = np.zeros((N, HW if want_expanded else 0), np.bool_)
    total = 0
    for i in range(N):
        fd, cst, ex, plen = theta_star(grids[gidx[i]], H, W, starts[i], goals[i], cc, g, seq,
                                       parent, state, touched, expanded[i], path_tmp,
                                       keys, nodes)
        found[i] = fd
        cost[i] = cst
        exps[i] = ex
        paths, total = _append_path(paths, total, path_tmp, plen)
        offsets[i + 1] = total
    return found, cost, exps, offsets, paths[:total], expanded
