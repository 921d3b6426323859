"""Numba kernels for the dataset's ground truth (flat arrays, no Python objects).

Grids are passed flat: ``blocked`` is a C-ordered ``uint8``/``bool`` array of
``H * W`` cells (1/True = blocked), a cell is the flat index ``r * W + c``.
Distances are ``float64`` with ``inf`` for blocked or unreachable cells.

* :func:`dijkstra8` -- 8-connected Dijkstra (cardinal 1, diagonal sqrt(2)).
* :func:`line_of_sight` / :func:`segment_cells` -- the supercover walk between
  two cell centres that honours the corner-cutting rule.
* :func:`anyangle_field` -- Theta* with a zero heuristic run to exhaustion: an
  any-angle "Dijkstra" giving, for every cell, a Theta* path cost from the source
  and its Theta* parent.
* :func:`mark_path_cells` -- cells crossed by the any-angle parent chain.
* :func:`components` -- connected components under the move rule.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

_SQRT2 = math.sqrt(2.0)
_DR = np.array([-1, 1, 0, 0, -1, -1, 1, 1], dtype=np.int64)
_DC = np.array([0, 0, -1, 1, -1, 1, -1, 1], dtype=np.int64)


@njit(cache=True)
def _move_ok(blocked, h, w, r, c, k, cc):
    nr = r + _DR[k]
    nc = c + _DC[k]
    if nr < 0 or nr >= h or nc < 0 or nc >= w:
        return False
    if blocked[nr * w + nc]:
        return False
    if k >= 4 and not cc:
        if blocked[nr * w + c] or blocked[r * w + nc]:
            return False
    return True


@njit(cache=True)
def pad(blocked, h, w):
    """Copy of the flat grid with a one-cell blocked border: ((h + 2) * (w + 2),) uint8."""
    w2 = w + 2
    pb = np.ones((h + 2) * w2, dtype=np.uint8)
    for r in range(h):
        for c in range(w):
            pb[(r + 1) * w2 + c + 1] = 1 if blocked[r * w + c] else 0
    return pb


@njit(cache=True)
def _unpad(a, h, w):
    w2 = w + 2
    out = np.empty(h * w, dtype=a.dtype)
    for r in range(h):
        for c in range(w):
            out[r * w + c] = a[(r + 1) * w2 + c + 1]
    return out


@njit(cache=True)
def _offsets(w2):
    return np.array([-w2, w2, -1, 1, -w2 - 1, -w2 + 1, w2 - 1, w2 + 1], dtype=np.int64)


@njit(cache=True)
def dijkstra8(blocked, h, w, src, cc):
    """8-connected distances from flat cell ``src``; inf where unreachable/blocked.

    Exact Dijkstra with two FIFO queues (one per edge cost, 1 and sqrt(2)): each
    queue receives keys in nondecreasing order, so the smaller head is the minimum.
    """
    w2 = w + 2
    n2 = (h + 2) * w2
    if blocked[src]:
        return np.full(h * w, np.inf)
    pb = pad(blocked, h, w)
    offs = _offsets(w2)
    dist = np.full(n2, np.inf)
    done = np.zeros(n2, dtype=np.uint8)
    cap = 4 * n2 + 4
    q1k = np.empty(cap)
    q1v = np.empty(cap, dtype=np.int64)
    q2k = np.empty(cap)
    q2v = np.empty(cap, dtype=np.int64)
    h1 = t1 = h2 = t2 = 0
    s = (src // w + 1) * w2 + src % w + 1
    dist[s] = 0.0
    q1k[0] = 0.0
    q1v[0] = s
    t1 = 1
    while h1 < t1 or h2 < t2:
        if h2 >= t2 or (h1 < t1 and q1k[h1] <= q2k[h2]):
            d = q1k[h1]
            u = q1v[h1]
            h1 += 1
        else:
            d = q2k[h2]
            u = q2v[h2]
            h2 += 1
        if done[u]:
            continue
        done[u] = 1
        for k in range(8):
            v = u + offs[k]
            if pb[v] or done[v]:
                continue
            if k < 4:
                nd = d + 1.0
                if nd < dist[v]:
                    dist[v] = nd
                    q1k[t1] = nd
                    q1v[t1] = v
                    t1 += 1
            else:
                if not cc:
                    dc = 1 if (k == 5 or k == 7) else -1
                    if pb[u + dc] or pb[v - dc]:
                        continue
                nd = d + _SQRT2
                if nd < dist[v]:
                    dist[v] = nd
                    q2k[t2] = nd
                    q2v[t2] = v
                    t2 += 1
    return _unpad(dist, h, w)


@njit(cache=True)
def line_of_sight(blocked, h, w, r0, c0, r1, c1, cc):
    """Whether the segment between the centres of (r0, c0) and (r1, c1) is free.

    Walks the cells whose interior the segment crosses (supercover). Where it
    passes exactly through a grid corner it steps diagonally; with ``cc`` False
    both cells beside that corner must then be free (the move rule's analogue).
    """
    dr = r1 - r0
    dc = c1 - c0
    sr = 1 if dr > 0 else -1
    sc = 1 if dc > 0 else -1
    ar = abs(dr)
    ac = abs(dc)
    r = r0
    c = c0
    ir = 0
    ic = 0
    while ir < ar or ic < ac:
        d = (1 + 2 * ic) * ar - (1 + 2 * ir) * ac
        if d == 0:
            if not cc and (blocked[(r + sr) * w + c] or blocked[r * w + c + sc]):
                return False
            r += sr
            c += sc
            ir += 1
            ic += 1
        elif d < 0:
            c += sc
            ic += 1
        else:
            r += sr
            ir += 1
        if blocked[r * w + c]:
            return False
    return True


@njit(cache=True)
def segment_cells(mask, w, r0, c0, r1, c1):
    """Set ``mask`` (flat uint8) to 1 on the supercover cells of a segment."""
    dr = r1 - r0
    dc = c1 - c0
    sr = 1 if dr > 0 else -1
    sc = 1 if dc > 0 else -1
    ar = abs(dr)
    ac = abs(dc)
    r = r0
    c = c0
    ir = 0
    ic = 0
    mask[r * w + c] = 1
    while ir < ar or ic < ac:
        d = (1 + 2 * ic) * ar - (1 + 2 * ir) * ac
        if d == 0:
            r += sr
            c += sc
            ir += 1
            ic += 1
        elif d < 0:
            c += sc
            ic += 1
        else:
            r += sr
            ir += 1
        mask[r * w + c] = 1


@njit(cache=True, inline="always")
def _los_p(pb, w2, r0, c0, r1, c1, cc):
    """line_of_sight on a padded grid (coordinates of the padded grid), incremental form."""
    dr = r1 - r0
    dc = c1 - c0
    sr = w2 if dr > 0 else -w2
    sc = 1 if dc > 0 else -1
    ar = abs(dr)
    ac = abs(dc)
    idx = r0 * w2 + c0
    steps = ar + ac
    # d = (1 + 2 ic) ar - (1 + 2 ir) ac, updated as ic / ir advance
    d = ar - ac
    while steps > 0:
        if d == 0:
            if not cc and (pb[idx + sr] or pb[idx + sc]):
                return False
            idx += sr + sc
            d += 2 * ar - 2 * ac
            steps -= 2
        elif d < 0:
            idx += sc
            d += 2 * ar
            steps -= 1
        else:
            idx += sr
            d -= 2 * ac
            steps -= 1
        if pb[idx]:
            return False
    return True


@njit(cache=True)
def _theta_core(blocked, h, w, src, dst, cc, limit, heuristic):
    """Basic Theta* on the padded grid; see :func:`anyangle_field` / :func:`theta_star`."""
    w2 = w + 2
    n2 = (h + 2) * w2
    pb = pad(blocked, h, w)
    offs = _offsets(w2)
    dist = np.full(n2, np.inf)
    parent = np.full(n2, -1, dtype=np.int64)
    done = np.zeros(n2, dtype=np.uint8)
    cap = 8 * n2 + 8
    keys = np.empty(cap)
    vals = np.empty(cap, dtype=np.int64)
    s = (src // w + 1) * w2 + src % w + 1
    t = (dst // w + 1) * w2 + dst % w + 1 if dst >= 0 else -1
    tr = t // w2
    tc = t - tr * w2
    reached = np.inf
    if not blocked[src]:
        dist[s] = 0.0
        parent[s] = s
        keys[0] = 0.0
        vals[0] = s
        size = 1
    else:
        size = 0
    while size > 0:
        key = keys[0]
        u = vals[0]
        size -= 1
        kk = keys[size]
        vv = vals[size]
        i = 0
        while True:
            lft = 2 * i + 1
            if lft >= size:
                break
            m = lft
            if lft + 1 < size and keys[lft + 1] < keys[lft]:
                m = lft + 1
            if kk <= keys[m]:
                break
            keys[i] = keys[m]
            vals[i] = vals[m]
            i = m
        keys[i] = kk
        vals[i] = vv
        if done[u]:
            continue
        d = dist[u]
        if not heuristic and key > d:
            continue
        if d > limit:
            break
        done[u] = 1
        if u == t:
            reached = d
            if heuristic:
                break
        r = u // w2
        c = u - r * w2
        p = parent[u]
        pr = p // w2
        pc = p - pr * w2
        dp = dist[p]
        for k in range(8):
            v = u + offs[k]
            if pb[v] or done[v]:
                continue
            if k >= 4 and not cc:
                dc = 1 if (k == 5 or k == 7) else -1
                if pb[u + dc] or pb[v - dc]:
                    continue
            vr = v // w2
            vc = v - vr * w2
            # dist[p] + |p v| <= d + c(u, v) (triangle inequality): if even the
            # shortcut cannot improve v, neither can the step (exact skip).
            nd = dp + math.sqrt(float((vr - pr) * (vr - pr) + (vc - pc) * (vc - pc)))
            if nd >= dist[v]:
                continue
            if p != u and _los_p(pb, w2, pr, pc, vr, vc, cc):
                par = p
            else:
                nd = d + (1.0 if k < 4 else _SQRT2)
                if nd >= dist[v]:
                    continue
                par = u
            dist[v] = nd
            parent[v] = par
            key = nd
            if heuristic:
                key += math.sqrt(float((vr - tr) * (vr - tr) + (vc - tc) * (vc - tc)))
            i = size
            size += 1
            while i > 0:
                q = (i - 1) >> 1
                if keys[q] <= key:
                    break
                keys[i] = keys[q]
                vals[i] = vals[q]
                i = q
            keys[i] = key
            vals[i] = v
    # back to unpadded indices
    out_d = np.full(h * w, np.inf)
    out_p = np.full(h * w, -1, dtype=np.int64)
    for r in range(h):
        for c in range(w):
            j = (r + 1) * w2 + c + 1
            if heuristic and not done[j]:
                continue
            if dist[j] <= limit:
                out_d[r * w + c] = dist[j]
            pj = parent[j]
            if pj >= 0:
                out_p[r * w + c] = (pj // w2 - 1) * w + (pj % w2 - 1)
    return out_d, out_p, reached


@njit(cache=True)
def anyangle_field(blocked, h, w, src, cc, limit=np.inf):
    """Theta* (Nash et al., basic variant) from ``src`` with h = 0, run to exhaustion.

    Returns ``(dist, parent)``: ``dist[v]`` the Theta* path cost from ``src`` to
    ``v`` (Euclidean length between cell centres; inf if unreachable/blocked) and
    ``parent[v]`` its any-angle parent (-1 if none; ``src`` is its own parent).
    With a finite ``limit`` the run stops once the smallest open cost exceeds it:
    every cell whose cost is <= ``limit`` gets exactly the value of the full run
    (nodes are settled in cost order); the others are left at inf.
    """
    d, p, _ = _theta_core(blocked, h, w, src, -1, cc, limit, False)
    return d, p


@njit(cache=True)
def theta_star(blocked, h, w, src, dst, cc):
    """Theta* (basic, Euclidean heuristic) from ``src`` to ``dst``; stops at ``dst``.

    Returns ``(cost, parent)``; cost is inf if ``dst`` is unreachable. Follow
    ``parent`` from ``dst`` to get the any-angle vertices.
    """
    if blocked[src] or blocked[dst]:
        return np.inf, np.full(h * w, -1, dtype=np.int64)
    _, p, reached = _theta_core(blocked, h, w, src, dst, cc, np.inf, True)
    return reached, p


@njit(cache=True)
def mark_path_cells(parent, w, target, mask):
    """Mark (flat uint8 ``mask``) the cells crossed by the parent chain from ``target``.

    Returns the number of vertices on the chain (0 if ``target`` is unreachable).
    """
    if parent[target] < 0:
        return 0
    v = target
    nv = 1
    while True:
        p = parent[v]
        vr = v // w
        pr = p // w
        segment_cells(mask, w, pr, p - pr * w, vr, v - vr * w)
        if p == v:
            break
        v = p
        nv += 1
    return nv


@njit(cache=True)
def components(blocked, h, w, cc):
    """Label connected free cells under the move rule; returns (labels, sizes).

    ``labels`` is flat int64 (-1 on blocked cells); ``sizes[k]`` is the size of
    component ``k``. With ``cc`` False diagonal steps need both orthogonal
    neighbours free, so components are the 4-connected ones.
    """
    n = h * w
    labels = np.full(n, -1, dtype=np.int64)
    sizes = np.zeros(n, dtype=np.int64)
    stack = np.empty(n, dtype=np.int64)
    ncomp = 0
    for s in range(n):
        if blocked[s] or labels[s] >= 0:
            continue
        labels[s] = ncomp
        top = 0
        stack[0] = s
        top = 1
        cnt = 0
        while top > 0:
            top -= 1
            u = stack[top]
            cnt += 1
            r = u // w
            c = u - r * w
            for k in range(8):
                if not _move_ok(blocked, h, w, r, c, k, cc):
                    continue
                v = (r + _DR[k]) * w + (c + _DC[k])
                if labels[v] < 0:
                    labels[v] = ncomp
                    stack[top] = v
                    top += 1
        sizes[ncomp] = cnt
        ncomp += 1
    return labels, sizes[:ncomp].copy()


@njit(cache=True)
def ppm_ratio(num, ds, dg, out):
    """out[i] = min(1, num / (ds[i] + dg[i])) where finite and positive, else 0."""
    for i in range(ds.shape[0]):
        den = ds[i] + dg[i]
        if np.isfinite(den) and den > 0.0:
            v = num / den
            out[i] = 1.0 if v > 1.0 else v
        else:
            out[i] = 1.0 if den == 0.0 else 0.0

