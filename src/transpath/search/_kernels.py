"""Numba kernels of the search engine (flat arrays only, no Python objects).

Cells are flat indices ``n = row * W + col`` into a C-ordered ``(H, W)`` grid
given as a flat ``uint8``/``bool`` array (nonzero = blocked). Every kernel takes
preallocated work buffers so that batches reuse them; the ``state`` buffer
(0 = unseen, 1 = open, 2 = closed) must be all zero on entry and is left all
zero on exit (only the cells listed in ``touched`` are reset).

The priority queues are indexed binary heaps (``heap`` holds nodes, ``pos`` the
slot of each node) so a node sits at most once in each heap: a better ``g``
re-keys it in place and gives it a fresh insertion number (FIFO tie-break).

Queue orders (``kind`` argument of the heap helpers):

* ``KIND_F``: smaller ``f``, then larger ``g``, then smaller insertion number;
* ``KIND_SCORE``: larger ``score``, then smaller ``f``, larger ``g``, insertion.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

SQRT2 = math.sqrt(2.0)
OCT = SQRT2 - 1.0

KIND_F = 0
KIND_SCORE = 1

#: queue modes of :func:`best_first`
Q_ASTAR = 0  # one heap in KIND_F order
Q_FOCAL = 1  # OPEN (KIND_F), not-in-focal (KIND_F) and FOCAL (KIND_SCORE)
Q_GBFS = 2  # one heap in KIND_SCORE order

#: heuristic modes of :func:`best_first`
H_OCTILE = 0  # hweight * octile(n, goal)
H_MAP = 1  # hmap[n]
H_CF = 2  # octile(n, goal) / max(hmap[n], cf_floor)

REOPEN_EPS = 1e-9

_DR = np.array([-1, 1, 0, 0, -1, -1, 1, 1], dtype=np.int64)
_DC = np.array([0, 0, -1, 1, -1, 1, -1, 1], dtype=np.int64)


# --------------------------------------------------------------------------- heaps
@njit(cache=True, inline="always")
def _less(kind, a, b, f, g, score, seq):
    if kind == KIND_SCORE:
        if score[a] != score[b]:
            return score[a] > score[b]
    if f[a] != f[b]:
        return f[a] < f[b]
    if g[a] != g[b]:
        return g[a] > g[b]
    return seq[a] < seq[b]


@njit(cache=True, inline="always")
def _sift_up(kind, heap, pos, i, f, g, score, seq):
    n = heap[i]
    while i > 0:
        p = (i - 1) >> 1
        m = heap[p]
        if _less(kind, n, m, f, g, score, seq):
            heap[i] = m
            pos[m] = i
            i = p
        else:
            break
    heap[i] = n
    pos[n] = i


@njit(cache=True, inline="always")
def _sift_down(kind, heap, pos, size, i, f, g, score, seq):
    n = heap[i]
    while True:
        left = 2 * i + 1
        if left >= size:
            break
        best = left
        right = left + 1
        if right < size and _less(kind, heap[right], heap[left], f, g, score, seq):
            best = right
        m = heap[best]
        if _less(kind, m, n, f, g, score, seq):
            heap[i] = m
            pos[m] = i
            i = best
        else:
            break
    heap[i] = n
    pos[n] = i


@njit(cache=True, inline="always")
def heap_push(kind, heap, pos, size, node, f, g, score, seq):
    """Insert ``node``; returns the new size."""
    heap[size] = node
    pos[node] = size
    _sift_up(kind, heap, pos, size, f, g, score, seq)
    return size + 1


@njit(cache=True, inline="always")
def heap_pop(kind, heap, pos, size, f, g, score, seq):
    """Remove the best node; returns (node, new size). ``size`` must be > 0."""
    top = heap[0]
    size -= 1
    if size > 0:
        heap[0] = heap[size]
        pos[heap[0]] = 0
        _sift_down(kind, heap, pos, size, 0, f, g, score, seq)
    return top, size


@njit(cache=True, inline="always")
def heap_remove(kind, heap, pos, size, node, f, g, score, seq):
    """Remove ``node`` (which must be in the heap); returns the new size."""
    i = pos[node]
    size -= 1
    if i != size:
        last = heap[size]
        heap[i] = last
        pos[last] = i
        _sift_up(kind, heap, pos, i, f, g, score, seq)
        _sift_down(kind, heap, pos, size, pos[last], f, g, score, seq)
    return size


@njit(cache=True, inline="always")
def heap_update(kind, heap, pos, size, node, f, g, score, seq):
    """Restore heap order after the keys of ``node`` changed."""
    _sift_up(kind, heap, pos, pos[node], f, g, score, seq)
    _sift_down(kind, heap, pos, size, pos[node], f, g, score, seq)


# --------------------------------------------------------------------------- helpers
@njit(cache=True, inline="always")
def _octile(r, c, tr, tc):
    dr = abs(r - tr)
    dc = abs(c - tc)
    if dr < dc:
        return OCT * dr + dc
    return OCT * dc + dr


@njit(cache=True, inline="always")
def _heuristic(n, W, tr, tc, hmode, hweight, hmap, cf_floor):
    if hmode == H_MAP:
        return hmap[n]
    r = n // W
    c = n - r * W
    o = _octile(r, c, tr, tc)
    if hmode == H_OCTILE:
        return hweight * o
    cf = hmap[n]
    if cf < cf_floor:
        cf = cf_floor
    return o / cf


@njit(cache=True, inline="always")
def _trace(parent, t, path_out):
    """Write the parent chain ending at ``t`` into ``path_out`` start-first; returns length."""
    k = 0
    n = t
    while n >= 0:
        path_out[k] = n
        k += 1
        n = parent[n]
    # reverse in place
    i = 0
    j = k - 1
    while i < j:
        tmp = path_out[i]
        path_out[i] = path_out[j]
        path_out[j] = tmp
        i += 1
        j -= 1
    return k


@njit(cache=True, inline="always")
def _grid_path_cost(path, k, W):
    total = 0.0
    for i in range(1, k):
        a = path[i - 1]
        b = path[i]
        ra = a // W
        rb = b // W
        if ra != rb and (a - ra * W) != (b - rb * W):
            total += SQRT2
        else:
            total += 1.0
    return total


# --------------------------------------------------------------------------- best-first
@njit(cache=True)
def best_first(grid, H, W, s, t, qmode, hmode, hweight, fw, hmap, score, cf_floor, cc, reopen,
               g, f, harr, seq, parent, state, infocal, touched,
               heap_a, pos_a, heap_b, pos_b, heap_c, pos_c, expanded, path_out):
    """Generic best-first search from ``s`` to ``t`` (flat indices).

    ``qmode``: Q_ASTAR / Q_FOCAL (bound factor ``fw``) / Q_GBFS. ``hmode``: H_OCTILE
    (times ``hweight``), H_MAP or H_CF. ``score`` (secondary key, higher first) is
    read by Q_FOCAL and Q_GBFS only. ``expanded`` is a bool array of size H*W or 0.
    Returns (found, cost, expansions, path_len); the path is in ``path_out``.
    """
    mark = expanded.shape[0] > 0
    kind_main = KIND_SCORE if qmode == Q_GBFS else KIND_F
    tr = t // W
    tc = t - tr * W
    counter = 0
    nt = 0
    sa = 0
    sb = 0
    sc = 0

    state[s] = 1
    touched[nt] = s
    nt += 1
    g[s] = 0.0
    harr[s] = _heuristic(s, W, tr, tc, hmode, hweight, hmap, cf_floor)
    f[s] = harr[s]
    seq[s] = counter
    counter += 1
    parent[s] = -1
    sa = heap_push(kind_main, heap_a, pos_a, sa, s, f, g, score, seq)
    if qmode == Q_FOCAL:
        sc = heap_push(KIND_SCORE, heap_c, pos_c, sc, s, f, g, score, seq)
        infocal[s] = 1

    found = False
    expansions = 0
    while True:
        if qmode == Q_FOCAL:
            if sc == 0:
                break
            n, sc = heap_pop(KIND_SCORE, heap_c, pos_c, sc, f, g, score, seq)
            infocal[n] = 0
            sa = heap_remove(KIND_F, heap_a, pos_a, sa, n, f, g, score, seq)
        else:
            if sa == 0:
                break
            n, sa = heap_pop(kind_main, heap_a, pos_a, sa, f, g, score, seq)
        state[n] = 2
        expansions += 1
        if mark:
            expanded[n] = True
        if n == t:
            found = True
            break
        r = n // W
        c = n - r * W
        gn = g[n]
        for k in range(8):
            dr = _DR[k]
            dc = _DC[k]
            nr = r + dr
            nc = c + dc
            if nr < 0 or nr >= H or nc < 0 or nc >= W:
                continue
            m = nr * W + nc
            if grid[m]:
                continue
            if k >= 4:
                if not cc and (grid[n + dr * W] or grid[n + dc]):
                    continue
                gm = gn + SQRT2
            else:
                gm = gn + 1.0
            st = state[m]
            if st == 0:
                touched[nt] = m
                nt += 1
                harr[m] = _heuristic(m, W, tr, tc, hmode, hweight, hmap, cf_floor)
            elif st == 1:
                if not gm < g[m]:
                    continue
                g[m] = gm
                f[m] = gm + harr[m]
                seq[m] = counter
                counter += 1
                parent[m] = n
                if qmode == Q_FOCAL:
                    heap_update(KIND_F, heap_a, pos_a, sa, m, f, g, score, seq)
                    if infocal[m]:
                        heap_update(KIND_SCORE, heap_c, pos_c, sc, m, f, g, score, seq)
                    else:
                        heap_update(KIND_F, heap_b, pos_b, sb, m, f, g, score, seq)
                        if f[m] <= fw * f[heap_a[0]]:
                            sb = heap_remove(KIND_F, heap_b, pos_b, sb, m, f, g, score, seq)
                            sc = heap_push(KIND_SCORE, heap_c, pos_c, sc, m, f, g, score, seq)
                            infocal[m] = 1
                else:
                    heap_update(kind_main, heap_a, pos_a, sa, m, f, g, score, seq)
                continue
            else:
                if not (reopen and gm + REOPEN_EPS < g[m]):
                    continue
            # new or re-opened node
            state[m] = 1
            g[m] = gm
            f[m] = gm + harr[m]
            seq[m] = counter
            counter += 1
            parent[m] = n
            sa = heap_push(kind_main, heap_a, pos_a, sa, m, f, g, score, seq)
            if qmode == Q_FOCAL:
                if f[m] <= fw * f[heap_a[0]]:
                    sc = heap_push(KIND_SCORE, heap_c, pos_c, sc, m, f, g, score, seq)
                    infocal[m] = 1
                else:
                    sb = heap_push(KIND_F, heap_b, pos_b, sb, m, f, g, score, seq)
        if qmode == Q_FOCAL and sa > 0:
            bound = fw * f[heap_a[0]]
            while sb > 0 and f[heap_b[0]] <= bound:
                x, sb = heap_pop(KIND_F, heap_b, pos_b, sb, f, g, score, seq)
                sc = heap_push(KIND_SCORE, heap_c, pos_c, sc, x, f, g, score, seq)
                infocal[x] = 1

    plen = 0
    cost = np.inf
    if found:
        plen = _trace(parent, t, path_out)
        cost = _grid_path_cost(path_out, plen, W)
    for i in range(nt):
        state[touched[i]] = 0
        if qmode == Q_FOCAL:
            infocal[touched[i]] = 0
    return found, cost, expansions, plen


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
    f = np.empty(HW, np.float64)
    harr = np.empty(HW, np.float64)
    seq = np.empty(HW, np.int64)
    parent = np.empty(HW, np.int64)
    state = np.zeros(HW, np.uint8)
    touched = np.empty(HW, np.int64)
    heap_a = np.empty(HW, np.int64)
    pos_a = np.empty(HW, np.int64)
    nf = HW if qmode == Q_FOCAL else 1
    infocal = np.zeros(nf, np.uint8)
    heap_b = np.empty(nf, np.int64)
    pos_b = np.empty(nf, np.int64)
    heap_c = np.empty(nf, np.int64)
    pos_c = np.empty(nf, np.int64)
    path_tmp = np.empty(HW, np.int64)
    found = np.zeros(N, np.bool_)
    cost = np.empty(N, np.float64)
    exps = np.empty(N, np.int64)
    offsets = np.zeros(N + 1, np.int64)
    cap = 1024
    paths = np.empty(cap, np.int64)
    if want_expanded:
        expanded = np.zeros((N, HW), np.bool_)
    else:
        expanded = np.zeros((N, 0), np.bool_)
    use_h = hmaps.shape[1] == HW
    use_s = scores.shape[1] == HW
    total = 0
    for i in range(N):
        hm = hmaps[i] if use_h else hmaps[0]
        sm = scores[i] if use_s else scores[0]
        fd, cst, ex, plen = best_first(
            grids[gidx[i]], H, W, starts[i], goals[i], qmode, hmode, hweight, fw, hm, sm, cf_floor,
            cc, reopen, g, f, harr, seq, parent, state, infocal, touched,
            heap_a, pos_a, heap_b, pos_b, heap_c, pos_c, expanded[i], path_tmp)
        found[i] = fd
        cost[i] = cst
        exps[i] = ex
        if total + plen > cap:
            cap = max(2 * cap, total + plen)
            bigger = np.empty(cap, np.int64)
            bigger[:total] = paths[:total]
            paths = bigger
        paths[total:total + plen] = path_tmp[:plen]
        total += plen
        offsets[i + 1] = total
    return found, cost, exps, offsets, paths[:total], expanded


# --------------------------------------------------------------------------- dijkstra
@njit(cache=True)
def dijkstra_into(grid, H, W, s, cc, dist, state, seq, heap, pos, dummy):
    """Fill ``dist`` (size H*W, float64) with the distance from ``s``; inf elsewhere.

    ``state`` must be zero on entry; it is left holding 2 for reached cells.
    """
    dist[:] = np.inf
    size = 0
    counter = 0
    dist[s] = 0.0
    state[s] = 1
    seq[s] = 0
    size = heap_push(KIND_F, heap, pos, size, s, dist, dist, dummy, seq)
    while size > 0:
        n, size = heap_pop(KIND_F, heap, pos, size, dist, dist, dummy, seq)
        state[n] = 2
        r = n // W
        c = n - r * W
        dn = dist[n]
        for k in range(8):
            dr = _DR[k]
            dc = _DC[k]
            nr = r + dr
            nc = c + dc
            if nr < 0 or nr >= H or nc < 0 or nc >= W:
                continue
            m = nr * W + nc
            if grid[m] or state[m] == 2:
                continue
            if k >= 4:
                if not cc and (grid[n + dr * W] or grid[n + dc]):
                    continue
                dm = dn + SQRT2
            else:
                dm = dn + 1.0
            if state[m] == 0:
                counter += 1
                dist[m] = dm
                seq[m] = counter
                state[m] = 1
                size = heap_push(KIND_F, heap, pos, size, m, dist, dist, dummy, seq)
            elif dm < dist[m]:
                counter += 1
                dist[m] = dm
                seq[m] = counter
                heap_update(KIND_F, heap, pos, size, m, dist, dist, dummy, seq)


@njit(cache=True)
def dijkstra_batch(grids, gidx, H, W, sources, cc):
    """Distance maps (N, H*W) from ``sources[i]`` on ``grids[gidx[i]]`` ((G, H*W))."""
    N = gidx.shape[0]
    HW = H * W
    out = np.empty((N, HW), np.float64)
    state = np.zeros(HW, np.uint8)
    seq = np.empty(HW, np.int64)
    heap = np.empty(HW, np.int64)
    pos = np.empty(HW, np.int64)
    dummy = np.zeros(1, np.float64)
    for i in range(N):
        state[:] = 0
        dijkstra_into(grids[gidx[i]], H, W, sources[i], cc, out[i], state, seq, heap, pos, dummy)
    return out


# --------------------------------------------------------------------------- theta*
@njit(cache=True, inline="always")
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


@njit(cache=True)
def segment_cells(W, a, b, out, k):
    """Append to ``out`` (from index ``k``) the cells crossed going from ``a`` to ``b``,
    excluding ``a``; returns the new length."""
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


@njit(cache=True)
def theta_star(grid, H, W, s, t, cc, g, f, seq, parent, state, touched, heap, pos, dummy,
               expanded, path_out):
    """Theta* (Nash et al. 2007) between cell centres, Euclidean heuristic.

    Returns (found, cost, expansions, n_vertices); vertices in ``path_out``.
    """
    mark = expanded.shape[0] > 0
    counter = 0
    nt = 0
    size = 0
    state[s] = 1
    touched[nt] = s
    nt += 1
    g[s] = 0.0
    f[s] = _euclid(s, t, W)
    seq[s] = 0
    counter += 1
    parent[s] = s
    size = heap_push(KIND_F, heap, pos, size, s, f, g, dummy, seq)
    found = False
    expansions = 0
    while size > 0:
        n, size = heap_pop(KIND_F, heap, pos, size, f, g, dummy, seq)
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
            nr = r + dr
            nc = c + dc
            if nr < 0 or nr >= H or nc < 0 or nc >= W:
                continue
            m = nr * W + nc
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
                state[m] = 1
                g[m] = gm
                f[m] = gm + _euclid(m, t, W)
                seq[m] = counter
                counter += 1
                parent[m] = par
                size = heap_push(KIND_F, heap, pos, size, m, f, g, dummy, seq)
            elif gm < g[m]:
                g[m] = gm
                f[m] = gm + _euclid(m, t, W)
                seq[m] = counter
                counter += 1
                parent[m] = par
                heap_update(KIND_F, heap, pos, size, m, f, g, dummy, seq)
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
        i = 0
        j = k - 1
        while i < j:
            tmp = path_out[i]
            path_out[i] = path_out[j]
            path_out[j] = tmp
            i += 1
            j -= 1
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
    f = np.empty(HW, np.float64)
    seq = np.empty(HW, np.int64)
    parent = np.empty(HW, np.int64)
    state = np.zeros(HW, np.uint8)
    touched = np.empty(HW, np.int64)
    heap = np.empty(HW, np.int64)
    pos = np.empty(HW, np.int64)
    dummy = np.zeros(1, np.float64)
    path_tmp = np.empty(HW, np.int64)
    found = np.zeros(N, np.bool_)
    cost = np.empty(N, np.float64)
    exps = np.empty(N, np.int64)
    offsets = np.zeros(N + 1, np.int64)
    cap = 1024
    paths = np.empty(cap, np.int64)
    if want_expanded:
        expanded = np.zeros((N, HW), np.bool_)
    else:
        expanded = np.zeros((N, 0), np.bool_)
    total = 0
    for i in range(N):
        fd, cst, ex, plen = theta_star(grids[gidx[i]], H, W, starts[i], goals[i], cc, g, f, seq,
                                       parent, state, touched, heap, pos, dummy, expanded[i],
                                       path_tmp)
        found[i] = fd
        cost[i] = cst
        exps[i] = ex
        if total + plen > cap:
            cap = max(2 * cap, total + plen)
            bigger = np.empty(cap, np.int64)
            bigger[:total] = paths[:total]
            paths = bigger
        paths[total:total + plen] = path_tmp[:plen]
        total += plen
        offsets[i + 1] = total
    return found, cost, exps, offsets, paths[:total], expanded
