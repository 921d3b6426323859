"""Numba kernels of Jump Point Search (online, no preprocessing, optimal).

JPS (Harabor & Grastien 2011, 2014) is A* over *jump points*: from each expanded node
it moves in the directions that the pruning rules keep and follows each one in a
straight line (a *jump*) until it meets the goal, a dead end or a cell with a forced
neighbour; only those cells enter OPEN. Both move rules of :mod:`transpath.grid`:

* ``cc`` False (no corner cutting, the GPPC rule; canonical JPS): a diagonal step
  needs both side cells free. Moving straight into ``x`` from ``p``, a side cell of
  ``x`` is forced when it is free and the same side of ``p`` is blocked (then the
  straight move that way and the diagonal one forward are kept); diagonal moves
  have no forced neighbours.
* ``cc`` True (corner cutting, the original 2011 rules): a diagonal step only needs
  its target free. Moving straight, the forward diagonal on a side is forced when the
  side cell is blocked and the cell beyond it free; moving diagonally, the diagonal
  turning back on a side is forced when the cell behind on that side is blocked and
  the one next to it free.

A diagonal jump stops at a cell from which one of its two straight components finds
a jump point (or the goal); the start expands in all eight directions.

Grid encoding (:func:`encode`, O(cells), kept per grid like the legal-move table of
``_kernels``): the grid padded with one ring of blocked cells (``pg``, uint8, row
``R`` = grid row ``R - 1``), so no step needs a bounds test, plus its blocked cells
as bit rows (``rows``: one per padded row) and bit columns (``cols``: one per padded
column; the transposed grid), bit ``j + OFF`` of a line holding cell ``j``
(everything outside the padded grid reads as blocked). A straight jump reads 64
cells of its line and of the two lines beside it at once and finds the first dead
end or forced neighbour with one count of trailing (leading, going back) zeros --
the block-based jumps of Harabor & Grastien 2014; the same stops as cell by cell.

Node buffers (padded cells ``(H + 2) * (W + 2)``): ``g`` (float64), ``cnt`` (int64
move counts: cardinal moves in the high 32 bits, diagonal ones in the low 32; g is
``a + b * sqrt(2)`` evaluated once from them, so equal-cost paths give the same
float: canonical costs), ``parent`` (int64), ``state`` (the epoch stamps of
``_kernels``), a 3-word heap of ``_kernels`` in A*'s order (smallest f, then
largest g, then first inserted) with the canonical ``f = (a + hc) + (b + hd) *
sqrt(2)`` (octile ``hc + hd * sqrt(2)``: consistent on jumps, so nothing is
re-opened). Allocation-free and without reference counting, as ``_kernels``.

Counts: *expansions* are the jump points taken off OPEN (the goal included);
*scanned* the cells the jumps step onto (a free cell a jump reaches counts once per
jump that reaches it; the blocked cell that ends a jump does not count).

JPS+ (:func:`jump_table`, :func:`jps_plus`; Harabor & Grastien 2014, Rabin's layout):
the same search with every jump read from a table built once per grid and rule (8
sweeps, one int32 per cell and direction: the steps to the jump point the online jump
would stop at, or minus the steps to where it dies). The goal, which the table cannot
know, is found by position: a straight jump whose line holds the goal within its
reach stops there, a diagonal one whose quadrant holds it stops where it reaches the
goal's row or column (then a straight jump from there finds it). Same costs; jump
points and their count may differ a little from :func:`jps`'s; nothing is scanned.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numba.cpython.unsafe.numbers import leading_zeros, trailing_zeros

from transpath.search._jit import bind_globals
from transpath.search._kernels import (
    SQRT2,
    append_path,
    batch_results,
    entry_id,
    fbits,
    gbits,
    heap_compact,
    heap_pop,
    heap_push,
    heap_top,
    is_live,
    open_start,
    uidx,
)

#: bit offset of cell 0 in a bit line (room for the windows read left of the grid)
OFF = 64
#: a cardinal step in a move-count word; a diagonal step adds 1
CNT_CARD = np.int64(1) << np.int64(32)
_LOW = np.int64(0xFFFFFFFF)
_ONE = np.uint64(1)
#: the 8 directions, in the order of ``_kernels``' moves: N, S, W, E, NW, NE, SW, SE
_DR = np.array([-1, 1, 0, 0, -1, -1, 1, 1], dtype=np.int64)
_DC = np.array([0, 0, -1, 1, -1, 1, -1, 1], dtype=np.int64)


def line_words(height: int, width: int) -> int:
    """uint64 words per bit line of :func:`encode` for an (unpadded) grid of this shape."""
    return (max(height, width) + 2 + OFF + 64) // 64 + 2


@njit(cache=True, _nrt=False)
def pad_grid(grid, H, W, pg):
    """The flat grid ``grid`` (bool, H*W, True = blocked) with a ring of blocked cells
    around it into ``pg`` (uint8, (H + 2) * (W + 2))."""
    Hp = H + 2
    Wp = W + 2
    for C in range(Wp):
        pg[C] = 1
        pg[(Hp - 1) * Wp + C] = 1
    for R in range(1, Hp - 1):
        pg[R * Wp] = 1
        pg[R * Wp + Wp - 1] = 1
        base = (R - 1) * W - 1
        for C in range(1, Wp - 1):
            pg[R * Wp + C] = 1 if grid[base + C] else 0


@njit(cache=True, _nrt=False)
def encode(grid, H, W, pg, rows, cols):
    """Encode the flat grid ``grid`` (bool, H*W, True = blocked): ``pg`` the padded grid
    (:func:`pad_grid`), ``rows`` ((>= H + 2, NW) uint64) its bit rows and ``cols``
    ((>= W + 2, NW)) its bit columns (module docstring); NW = :func:`line_words`."""
    Hp = H + 2
    Wp = W + 2
    pad_grid(grid, H, W, pg)
    ones = ~np.uint64(0)
    for i in range(Hp):
        for k in range(rows.shape[1]):
            rows[i, k] = ones
    for i in range(Wp):
        for k in range(cols.shape[1]):
            cols[i, k] = ones
    for R in range(1, Hp - 1):
        for C in range(1, Wp - 1):
            if not pg[R * Wp + C]:
                q = C + OFF
                rows[R, q >> 6] &= ~(_ONE << np.uint64(q & 63))
                q = R + OFF
                cols[C, q >> 6] &= ~(_ONE << np.uint64(q & 63))


@njit(cache=True, inline="always")
def _rd(bits, y, pos):
    """64 bits of line ``y`` from cell ``pos`` on (bit k = cell pos + k)."""
    q = pos + OFF
    i = q >> 6
    o = np.uint64(q & 63)
    uy = uidx(y)
    return ((bits[uy, uidx(i)] >> o)
            | ((bits[uy, uidx(i + 1)] << _ONE) << (np.uint64(63) - o)))


@njit(cache=True, inline="always", _nrt=False)
def _scan(bits, y, x, fwd, cc, gy, gx):
    """Straight jump along line ``y`` of ``bits`` from cell ``x`` (exclusive), towards
    higher cells if ``fwd`` else lower; ``(gy, gx)`` the goal in these coordinates.
    Returns (the cell it stops at, or -1 at a dead end; cells scanned)."""
    if fwd:
        p = x + 1
        while True:
            wr = _rd(bits, y, p)
            a = _rd(bits, y - 1, p)
            b = _rd(bits, y + 1, p)
            if cc:  # a side blocked here, free one step ahead
                f = (a & ~_rd(bits, y - 1, p + 1)) | (b & ~_rd(bits, y + 1, p + 1))
            else:  # a side free here, blocked one step back
                f = (~a & _rd(bits, y - 1, p - 1)) | (~b & _rd(bits, y + 1, p - 1))
            stop = wr | f
            if stop:
                k = np.int64(trailing_zeros(stop))
                j = p + k
                break
            p += 64
        if gy == y and x < gx and gx <= j:
            return gx, gx - x
        if (wr >> np.uint64(k)) & _ONE:
            return -1, j - x - 1
        return j, j - x
    p = x - 1
    while True:
        q = p - 63  # the window ends at p
        wr = _rd(bits, y, q)
        a = _rd(bits, y - 1, q)
        b = _rd(bits, y + 1, q)
        if cc:
            f = (a & ~_rd(bits, y - 1, q - 1)) | (b & ~_rd(bits, y + 1, q - 1))
        else:
            f = (~a & _rd(bits, y - 1, q + 1)) | (~b & _rd(bits, y + 1, q + 1))
        stop = wr | f
        if stop:
            k = np.int64(leading_zeros(stop))
            j = p - k
            break
        p -= 64
    if gy == y and j <= gx and gx < x:
        return gx, x - gx
    if (wr >> np.uint64(63 - k)) & _ONE:
        return -1, x - j - 1
    return j, x - j


@njit(cache=True, inline="always", _nrt=False)
def _straight(rows, cols, Wp, R, C, dr, dc, cc, tR, tC):
    """Straight jump from padded (R, C) in direction (dr, dc) (one of them 0): (the
    flat padded cell it stops at or -1, steps, cells scanned)."""
    if dr == 0:
        j, sc = _scan(rows, R, C, dc > 0, cc, tR, tC)
        if j < 0:
            return np.int64(-1), np.int64(0), sc
        return R * Wp + j, abs(j - C), sc
    j, sc = _scan(cols, C, R, dr > 0, cc, tC, tR)
    if j < 0:
        return np.int64(-1), np.int64(0), sc
    return j * Wp + C, abs(j - R), sc


@njit(cache=True, inline="always", _nrt=False)
def _diagonal(pg, rows, cols, Wp, R, C, dr, dc, cc, t, tR, tC):
    """Diagonal jump from padded (R, C) in direction (dr, dc): (the flat padded cell it
    stops at or -1, steps, cells scanned)."""
    steps = 0
    scanned = 0
    while True:
        if not cc and (pg[uidx((R + dr) * Wp + C)] or pg[uidx(R * Wp + C + dc)]):
            return np.int64(-1), np.int64(0), scanned
        R += dr
        C += dc
        n = R * Wp + C
        if pg[uidx(n)]:
            return np.int64(-1), np.int64(0), scanned
        steps += 1
        scanned += 1
        if n == t:
            return n, steps, scanned
        if cc and ((pg[uidx(R * Wp + C - dc)] and not pg[uidx((R + dr) * Wp + C - dc)])
                   or (pg[uidx((R - dr) * Wp + C)] and not pg[uidx((R - dr) * Wp + C + dc)])):
            return n, steps, scanned
        j, sc = _scan(rows, R, C, dc > 0, cc, tR, tC)
        scanned += sc
        if j >= 0:
            return n, steps, scanned
        j, sc = _scan(cols, C, R, dr > 0, cc, tC, tR)
        scanned += sc
        if j >= 0:
            return n, steps, scanned


@njit(cache=True, inline="always")
def _dir(d):
    """The index (``_DR`` / ``_DC`` order) of direction (dr, dc) given as 3 * dr + dc."""
    # 3*dr+dc: N -3, S 3, W -1, E 1, NW -4, NE -2, SW 2, SE 4
    if d == -3:
        return 0
    if d == 3:
        return 1
    if d == -1:
        return 2
    if d == 1:
        return 3
    if d == -4:
        return 4
    if d == -2:
        return 5
    if d == 2:
        return 6
    return 7


@njit(cache=True, inline="always", _nrt=False)
def _successor_dirs(pg, Wp, R, C, dr, dc, cc):
    """Bit mask (``_DR`` order) of the directions the pruning rules keep at padded
    (R, C) reached moving (dr, dc) (module docstring)."""
    mask = 1 << _dir(3 * dr + dc)
    if dr != 0 and dc != 0:
        mask |= (1 << _dir(3 * dr)) | (1 << _dir(dc))
        if cc:
            if pg[uidx(R * Wp + C - dc)] and not pg[uidx((R + dr) * Wp + C - dc)]:
                mask |= 1 << _dir(3 * dr - dc)
            if pg[uidx((R - dr) * Wp + C)] and not pg[uidx((R - dr) * Wp + C + dc)]:
                mask |= 1 << _dir(-3 * dr + dc)
        return mask
    # straight: the two sides (sr, sc) perpendicular to (dr, dc)
    for side in (-1, 1):
        sr = side if dr == 0 else 0
        sc = side if dc == 0 else 0
        if cc:
            if pg[uidx((R + sr) * Wp + C + sc)] and not pg[uidx((R + sr + dr) * Wp + C + sc + dc)]:
                mask |= 1 << _dir(3 * (sr + dr) + sc + dc)
        elif (not pg[uidx((R + sr) * Wp + C + sc)]
              and pg[uidx((R + sr - dr) * Wp + C + sc - dc)]):
            mask |= (1 << _dir(3 * sr + sc)) | (1 << _dir(3 * (sr + dr) + sc + dc))
    return mask


@njit(cache=True, inline="always")
def count_g(cnt):
    """The canonical g of a move-count word: ``a + b * sqrt(2)``."""
    return np.float64(cnt >> np.int64(32)) + np.float64(cnt & _LOW) * SQRT2


@njit(cache=True, inline="always")
def _count_f(cnt, R, C, tR, tC):
    """The canonical ``f = (a + hc) + (b + hd) * sqrt(2)`` (octile h = hc + hd sqrt(2))."""
    dr = abs(R - tR)
    dc = abs(C - tC)
    lo = dr if dr < dc else dc
    hc = dr + dc - 2 * lo
    return ((np.float64(cnt >> np.int64(32)) + np.float64(hc))
            + (np.float64(cnt & _LOW) + np.float64(lo)) * SQRT2)


@njit(cache=True, inline="always", _nrt=False)
def _table_steps(dist, un, k, dr, dc, gr, gc, adr, adc):
    """JPS+'s jump from padded cell ``un`` in direction ``k`` (``dr``, ``dc``) read from
    its table row ``dist[un]``, stopped at the goal's line where it lies within reach
    (``gr``, ``gc``: the signs towards the goal; ``adr``, ``adc``: its distances); the
    steps to the jump point, or 0 for none."""
    kd = np.int64(dist[un, k])
    gd = 0
    if k < 4:
        if dr == 0:
            gd = adc if (gr == 0 and gc == dc) else 0
        else:
            gd = adr if (gc == 0 and gr == dr) else 0
    elif gr == dr and gc == dc:
        gd = adr if adr < adc else adc
    if gd > 0 and gd <= abs(kd):
        return gd
    return kd if kd > 0 else 0


#: whether the template below reads its jumps from a table (JPS+) or scans for them
#: (JPS); each kernel binds its own value (:func:`._jit.bind_globals`)
_PLUS = False


def _jump_search(pg, rows, cols, dist, H, W, s, t, cc, g, cnt, parent, state, expanded,
                 path_out, keys):
    """JPS (``_PLUS`` False: jumps scanned on ``rows`` / ``cols``, ``dist`` unused) or
    JPS+ (``_PLUS`` True: jumps read from the table ``dist``, ``rows`` / ``cols`` unused)
    from ``s`` to ``t``: see :func:`jps` and :func:`jps_plus`."""
    Wp = W + 2
    mark = expanded.shape[0] > 0
    sR = s // W + 1
    sC = s - (sR - 1) * W + 1
    tR = t // W + 1
    tC = t - (tR - 1) * W + 1
    ps = sR * Wp + sC
    pt = tR * Wp + tC
    op, closed = open_start(state, g, ps)
    cnt[ps] = 0
    parent[ps] = -1
    size = 0
    counter = 0
    eid = entry_id(counter, ps)
    size = heap_push(keys, 3, size, fbits(_count_f(np.int64(0), sR, sC, tR, tC)), gbits(0.0),
                     eid, eid)
    counter += 1
    found = False
    expansions = 0
    scanned = 0
    while size > 0:
        n, gw = heap_top(keys, 3)
        size = heap_pop(keys, 3, size)
        if not is_live(state, g, n, gw, op):
            continue
        state[uidx(n)] = closed
        expansions += 1
        R = n // Wp
        C = n - R * Wp
        if mark:
            expanded[(R - 1) * W + C - 1] = True
        if n == pt:
            found = True
            break
        p = parent[uidx(n)]
        if p < 0:
            dirs = 0xFF
        else:
            pR = p // Wp
            pC = p - pR * Wp
            dr = (R > pR) - (R < pR)
            dc = (C > pC) - (C < pC)
            dirs = _successor_dirs(pg, Wp, R, C, dr, dc, cc)
        cn = cnt[uidx(n)]
        gr = (tR > R) - (tR < R)
        gc = (tC > C) - (tC < C)
        adr = abs(tR - R)
        adc = abs(tC - C)
        while dirs:
            k = np.int64(trailing_zeros(np.uint64(dirs)))
            dirs &= dirs - 1
            dr = _DR[k]
            dc = _DC[k]
            if _PLUS:
                steps = _table_steps(dist, uidx(n), k, dr, dc, gr, gc, adr, adc)
                if steps == 0:
                    continue
                m = n + steps * (dr * Wp + dc)
            else:
                if k < 4:
                    m, steps, sc = _straight(rows, cols, Wp, R, C, dr, dc, cc, tR, tC)
                else:
                    m, steps, sc = _diagonal(pg, rows, cols, Wp, R, C, dr, dc, cc, pt, tR, tC)
                scanned += sc
                if m < 0:
                    continue
            cm = cn + (steps * CNT_CARD if k < 4 else steps)
            um = uidx(m)
            st = state[um]
            if st == closed:
                continue
            gm = count_g(cm)
            if st == op and not gm < g[um]:
                continue
            state[um] = op
            g[um] = gm
            cnt[um] = cm
            parent[um] = n
            if size == keys.shape[0]:
                size = heap_compact(keys, 3, size, state, g, op)
            mR = m // Wp
            eid = entry_id(counter, m)
            size = heap_push(keys, 3, size, fbits(_count_f(cm, mR, m - mR * Wp, tR, tC)),
                             gbits(gm), eid, eid)
            counter += 1
    plen = 0
    cost = np.inf
    if found:
        cost = count_g(cnt[pt])
        plen = _path(parent, pt, Wp, W, path_out)
    return found, cost, expansions, scanned, plen


@njit(cache=True, _nrt=False)
def _path(parent, pt, Wp, W, out):
    """Every cell of the path ending at padded ``pt`` (its jump points joined by
    straight / diagonal lines) into ``out`` as unpadded flat indices, start first;
    returns its length."""
    k = 0  # the jump points, goal first
    n = pt
    while n >= 0:
        out[k] = n
        k += 1
        n = parent[n]
    i = 0
    j = k - 1
    while i < j:  # start first
        x = out[i]
        out[i] = out[j]
        out[j] = x
        i += 1
        j -= 1
    total = 1
    for i in range(1, k):
        a = out[i - 1]
        b = out[i]
        dr = abs(a // Wp - b // Wp)
        dc = abs(a % Wp - b % Wp)
        total += dr if dr > dc else dc
    # expand in place from the back: jump point i lands at index >= i, so the
    # points still to read (indices < i) are never overwritten
    pos = total - 1
    for i in range(k - 1, 0, -1):
        b = out[i]
        a = out[i - 1]
        bR = b // Wp
        bC = b - bR * Wp
        aR = a // Wp
        aC = a - aR * Wp
        sr = (aR > bR) - (aR < bR)
        sc = (aC > bC) - (aC < bC)
        R = bR
        C = bC
        while R != aR or C != aC:
            out[pos] = (R - 1) * W + C - 1
            pos -= 1
            R += sr
            C += sc
    s = out[0]
    sR = s // Wp
    out[0] = (sR - 1) * W + (s - sR * Wp) - 1
    return total


#: JPS from ``s`` to ``t`` (flat indices into the *unpadded* H x W grid) on the encoded
#: grid ``pg`` / ``rows`` / ``cols`` (:func:`encode`); ``dist`` unused (any (0, 8) int32).
#: ``cc``: corner cutting. ``g``, ``cnt``, ``parent``, ``state`` (stamps), ``keys`` (3-word
#: heap, ``heap_capacity`` of the padded cells) and ``path_out`` (int64): buffers of at
#: least (H + 2) * (W + 2) entries (``state`` one more). ``expanded``: bool, H*W to mark
#: the expanded jump points, or size 0. Returns (found, cost, expansions, scanned,
#: path_len); ``path_out[:path_len]``: every cell of the path (unpadded flat indices),
#: start first.
jps = njit(cache=True, _nrt=False)(bind_globals(_jump_search, "jps", _PLUS=False))


@njit(cache=True)
def jps_batch(grids, gidx, H, W, starts, goals, cc, want_expanded, g, cnt, parent, state,
              path_tmp, keys, pg, rows, cols):
    """:func:`jps` on N tasks, task i on ``grids[gidx[i]]`` ((G, H*W) bool; ``starts``
    / ``goals`` unpadded flat). ``pg`` ((G, (H+2)*(W+2)) uint8), ``rows`` ((G, H+2,
    NW)), ``cols`` ((G, W+2, NW)) are overwritten with each grid's encoding. Returns
    (found, cost, expansions, scanned, offsets, paths, expanded), task i's path in
    ``paths[offsets[i]:offsets[i + 1]]``."""
    N = gidx.shape[0]
    found, cost, exps, offsets, paths, expanded = batch_results(N, H * W, want_expanded)
    scans = np.empty(N, np.int64)
    for j in range(grids.shape[0]):
        encode(grids[j], H, W, pg[j], rows[j], cols[j])
    no_table = np.zeros((0, 8), np.int32)
    total = 0
    for i in range(N):
        j = gidx[i]
        found[i], cost[i], exps[i], scans[i], plen = jps(
            pg[j], rows[j], cols[j], no_table, H, W, starts[i], goals[i], cc, g, cnt, parent,
            state, expanded[i], path_tmp, keys)
        paths, total = append_path(paths, total, path_tmp, plen)
        offsets[i + 1] = total
    return found, cost, exps, scans, offsets, paths[:total], expanded


# --------------------------------------------------------------------------- JPS+
@njit(cache=True, inline="always", _nrt=False)
def _forced_straight(pg, Wp, R, C, dr, dc, cc):
    """Whether padded (R, C), entered moving straight (dr, dc), has a forced neighbour
    (where :func:`_scan` stops)."""
    for side in (-1, 1):
        sr = side if dr == 0 else 0
        sc = side if dc == 0 else 0
        if cc:
            if pg[uidx((R + sr) * Wp + C + sc)] and not pg[uidx((R + sr + dr) * Wp + C + sc + dc)]:
                return True
        elif not pg[uidx((R + sr) * Wp + C + sc)] and pg[uidx((R + sr - dr) * Wp + C + sc - dc)]:
            return True
    return False


@njit(cache=True, _nrt=False)
def jump_table(pg, H, W, cc, dist):
    """JPS+'s precomputed jumps of the padded grid ``pg`` (:func:`pad_grid`): ``dist[n,
    k]`` (int32, ((H+2) * (W+2), 8)) for direction k (``_DR`` order) from free padded
    cell n: ``+d`` when the jump of :func:`jps` (goal aside) stops at a jump point d
    steps away, ``-d`` when it dies after d steps (0: the first step is illegal); one
    row of 8 per cell, so that an expansion reads one cache line.
    Straight directions first, the diagonals from them (a diagonal stops where a
    straight component finds a jump point)."""
    Hp = H + 2
    Wp = W + 2
    for i in range(Hp * Wp):
        for k in range(8):
            dist[i, k] = 0
    for k in range(8):
        dr = _DR[k]
        dc = _DC[k]
        kv = 1 if dr > 0 else 0  # the straight components of a diagonal: N / S
        kh = 3 if dc > 0 else 2  # W / E
        for ir in range(1, Hp - 1):
            R = Hp - 1 - ir if dr > 0 else ir  # the cell ahead is done first
            for ic in range(1, Wp - 1):
                C = Wp - 1 - ic if dc > 0 else ic
                n = R * Wp + C
                if pg[n]:
                    continue
                y = n + dr * Wp + dc
                if pg[y] or (k >= 4 and not cc and (pg[n + dr * Wp] or pg[n + dc])):
                    continue  # dist 0
                if k < 4:
                    stop = _forced_straight(pg, Wp, R + dr, C + dc, dr, dc, cc)
                else:
                    stop = dist[y, kv] > 0 or dist[y, kh] > 0
                    if cc and not stop:
                        yR = R + dr
                        yC = C + dc
                        stop = ((pg[yR * Wp + yC - dc] and not pg[(yR + dr) * Wp + yC - dc])
                                or (pg[(yR - dr) * Wp + yC]
                                    and not pg[(yR - dr) * Wp + yC + dc]))
                if stop:
                    dist[n, k] = 1
                else:
                    d = dist[y, k]
                    dist[n, k] = d + 1 if d > 0 else d - 1


#: JPS+ from ``s`` to ``t`` (unpadded flat): :func:`jps` with every jump read from ``dist``
#: (:func:`jump_table` of the same rule, rows of the padded cells) and the goal found on
#: the way by its position (a straight jump reaching it, or a diagonal one reaching its row
#: or column first, stops there); ``rows`` / ``cols`` unused (any (0, 0) uint64). Buffers
#: and results as :func:`jps` (scanned: 0).
jps_plus = njit(cache=True, _nrt=False)(bind_globals(_jump_search, "jps_plus", _PLUS=True))


@njit(cache=True)
def jps_plus_batch(pg, dist, gidx, H, W, starts, goals, cc, want_expanded, g, cnt, parent,
                   state, path_tmp, keys):
    """:func:`jps_plus` on N tasks, task i on grid ``gidx[i]`` of the encoded grids ``pg``
    ((G, (H+2)*(W+2))) and their jump tables ``dist`` ((G, (H+2)*(W+2), 8) int32, filled by
    the caller); results as :func:`jps_batch`."""
    N = gidx.shape[0]
    found, cost, exps, offsets, paths, expanded = batch_results(N, H * W, want_expanded)
    no_lines = np.zeros((0, 0), np.uint64)
    total = 0
    for i in range(N):
        j = gidx[i]
        found[i], cost[i], exps[i], _, plen = jps_plus(
            pg[j], no_lines, no_lines, dist[j], H, W, starts[i], goals[i], cc, g, cnt, parent,
            state, expanded[i], path_tmp, keys)
        paths, total = append_path(paths, total, path_tmp, plen)
        offsets[i + 1] = total
    return found, cost, exps, np.zeros(N, np.int64), offsets, paths[:total], expanded
