"""Numba kernels of learned guidance over jump points: JPS's successors (the pruned
directions and their jumps, :mod:`._jps`) searched in the order of a learned map.

One kernel source, compiled per (queue mode, heuristic mode) pair as in ``_kernels``:

* ``Q_ASTAR`` / ``H_OCTILE``: plain JPS (smallest canonical f, then largest g, then first
  pushed): the same jump points, expansions and cost as :func:`._jps.jps` (a test checks
  it); the reference the guided modes are measured against.
* ``Q_GBFS`` / ``H_OCTILE``: greedy best-first over jump points, the highest ``score``
  (PPM) at the jump point first, then the smaller canonical f, the larger g, FIFO.
* ``Q_FOCAL`` / ``H_OCTILE``: Focal Search over jump points: OPEN in f-order, FOCAL the open
  jump points with ``f <= fw * f_min``, highest score first (three heaps as in
  ``_kernels``); cost at most ``fw`` times the optimum (below).
* ``Q_ASTAR`` / ``H_CF``: WA*+CF over jump points, ``f = g + octile / max(cf, cf_floor)``.

JPS prunes a node's successors by the direction it was *entered* from; that is exact
for A*'s order (a node is expanded once, from its best parent). Out of that order a
node may be closed from one direction and reached later from another whose successors
(forced neighbours) it never generated, and the search could miss the goal. So in the
guided modes every node keeps two direction masks (uint8, ``_DR`` order): ``todo``, the
directions still to jump in, and ``done``, those jumped in with the node's current g.
Reaching a node from direction d adds the directions JPS keeps for d (:func:`._jps.
_successor_dirs`) that are not done; a closed node with new directions is opened again
(under its current g) and expands only those. A strictly smaller g (by ``REOPEN_EPS``
for a closed node, only with ``reopen``) sets the parent and makes every direction due
again. Every arrival at every node is thus expanded, which keeps the search complete;
and for Focal the standard argument holds on the canonical optimal path's jump points
(the first of them not yet expanded with its optimal g and its canonical direction is
open with that g, so ``f_min <= C*``), hence ``cost <= fw * C*``.

Scores and cf are per cell of the *unpadded* grid (flat, H*W), read at the jump point;
node buffers are over the padded grid, as in ``_jps``. Expansions are the jump points
taken off OPEN / FOCAL (the goal included), scanned the cells the jumps step onto.

``spin``: a busy-wait of ``spin`` rounds of :func:`spin_rounds` per expansion (0: none),
written into ``sink[0]`` so that it is not optimised away: the benchmark of a simulated
per-expansion cost (``benchmarks/break_even_cost.py``) checks its model with it.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numba.cpython.unsafe.numbers import trailing_zeros

from transpath.search._jit import bind_globals
from transpath.search._jps import (
    _DC,
    _DR,
    CNT_CARD,
    _count_f,
    _diagonal,
    _path,
    _straight,
    _successor_dirs,
    count_g,
    encode,
)
from transpath.search._kernels import (
    H_CF,
    H_OCTILE,
    Q_ASTAR,
    Q_FOCAL,
    Q_GBFS,
    REOPEN_EPS,
    _octile,
    append_path,
    batch_results,
    bits_value,
    entry_id,
    fbits,
    gbits,
    heap_compact,
    heap_pop,
    heap_push,
    heap_top,
    is_live,
    open_start,
    sbits,
    uidx,
)

#: the (queue mode, heuristic mode) pairs compiled here
MODE_PAIRS = ((Q_ASTAR, H_OCTILE), (Q_GBFS, H_OCTILE), (Q_FOCAL, H_OCTILE), (Q_ASTAR, H_CF))


@njit(cache=True, inline="always")
def spin_rounds(acc, rounds):
    """``rounds`` xorshift steps of ``acc`` (uint64): a busy-wait the compiler cannot fold."""
    for _ in range(rounds):
        acc ^= acc << np.uint64(13)
        acc ^= acc >> np.uint64(7)
        acc ^= acc << np.uint64(17)
    return acc


@njit(cache=True)
def spin_alone(rounds, reps):
    """``reps`` busy-waits of ``rounds`` rounds (the calibration of ``spin``)."""
    acc = np.uint64(88172645463325252)
    for _ in range(reps):
        acc = spin_rounds(acc, rounds)
    return acc


def _guided_kernel(QM: int, HM: int):
    """The guided JPS kernel for queue mode ``QM`` and heuristic mode ``HM`` (compile-time
    constants); named ``jps_guided_q{QM}_h{HM}`` (a cache file of its own)."""
    multi = not (QM == Q_ASTAR and HM == H_OCTILE)  # the direction masks (module docstring)

    def jps_guided(pg, rows, cols, H, W, s, t, cc, fw, hmap, score, cf_floor, reopen, spin,
                   g, cnt, parent, state, todo, done, expanded, path_out, ka, kb, kc, sink):
        """Guided JPS from ``s`` to ``t`` (unpadded flat) on an encoded grid
        (:func:`._jps.encode`). ``fw``: Focal's bound; ``hmap``: cf (H_CF), ``score``: the
        secondary key (Q_GBFS, Q_FOCAL), both flat H*W or size 1 when unused. Buffers
        over the padded cells: ``g``, ``cnt``, ``parent``, ``state`` (stamps, one more),
        ``todo`` / ``done`` (uint8), ``path_out``; heaps ``ka`` (3 words, 4 for Q_GBFS),
        ``kb`` (3) and ``kc`` (4; Q_FOCAL only). Returns (found, cost, expansions,
        scanned, path_len)."""
        Wp = W + 2
        mark = expanded.shape[0] > 0
        focal = QM == Q_FOCAL
        by_score = QM == Q_GBFS
        wa = 4 if by_score else 3
        reop = reopen and multi
        sR = s // W + 1
        sC = s - (sR - 1) * W + 1
        tR = t // W + 1
        tC = t - (tR - 1) * W + 1
        ps = sR * Wp + sC
        pt = tR * Wp + tC
        op, closed = open_start(state, g, ps)
        cnt[ps] = 0
        parent[ps] = -1
        todo[ps] = 0xFF
        done[ps] = 0
        sa = 0
        sb = 0
        sc = 0
        counter = 0
        acc = np.uint64(88172645463325252)
        if HM == H_CF:
            cf = hmap[s]
            fs = _octile(sR, sC, tR, tC) / (cf if cf > cf_floor else cf_floor)
        else:
            fs = _count_f(np.int64(0), sR, sC, tR, tC)
        eid = entry_id(counter, ps)
        if by_score:
            sa = heap_push(ka, 4, sa, sbits(-score[s]), fbits(fs), gbits(0.0), eid)
        else:
            sa = heap_push(ka, 3, sa, fbits(fs), gbits(0.0), eid, eid)
        if focal:
            sc = heap_push(kc, 4, sc, sbits(-score[s]), fbits(fs), gbits(0.0), eid)
        counter += 1
        found = False
        expansions = 0
        scanned = 0
        while True:
            n = -1
            if focal:
                while sc > 0:
                    x, gw = heap_top(kc, 4)
                    sc = heap_pop(kc, 4, sc)
                    if is_live(state, g, x, gw, op):
                        n = x
                        break
            else:
                while sa > 0:
                    x, gw = heap_top(ka, wa)
                    sa = heap_pop(ka, wa, sa)
                    if is_live(state, g, x, gw, op):
                        n = x
                        break
            if n < 0:
                break
            un = uidx(n)
            state[un] = closed
            expansions += 1
            if spin > 0:
                acc = spin_rounds(acc, spin)
            R = n // Wp
            C = n - R * Wp
            if mark:
                expanded[(R - 1) * W + C - 1] = True
            if n == pt:
                found = True
                break
            if focal:  # make OPEN's top valid: it gives f_min below
                while sa > 0:
                    x, gw = heap_top(ka, 3)
                    if is_live(state, g, x, gw, op):
                        break
                    sa = heap_pop(ka, 3, sa)
            dirs = np.int64(todo[un])
            todo[un] = 0
            done[un] |= np.uint8(dirs)
            cn = cnt[un]
            while dirs:
                k = np.int64(trailing_zeros(np.uint64(dirs)))
                dirs &= dirs - 1
                dr = _DR[k]
                dc = _DC[k]
                if k < 4:
                    m, steps, scn = _straight(rows, cols, Wp, R, C, dr, dc, cc, tR, tC)
                    cm = cn + steps * CNT_CARD
                else:
                    m, steps, scn = _diagonal(pg, rows, cols, Wp, R, C, dr, dc, cc, pt, tR, tC)
                    cm = cn + steps
                scanned += scn
                if m < 0:
                    continue
                um = uidx(m)
                mR = m // Wp
                mC = m - mR * Wp
                arrive = np.uint8(_successor_dirs(pg, Wp, mR, mC, dr, dc, cc))
                gm = count_g(cm)
                st = state[um]
                improve = True  # g, counts and parent set from n
                if st < op:  # unseen
                    todo[um] = arrive
                    done[um] = 0
                elif st == op:  # open
                    if not gm < g[um]:
                        if multi:
                            todo[um] |= arrive & ~done[um]
                        continue
                    if not multi:
                        todo[um] = arrive
                    elif reop:
                        todo[um] |= arrive | done[um]
                        done[um] = 0
                    else:  # no re-opening: the directions done stay done
                        todo[um] |= arrive & ~done[um]
                elif reop and gm + REOPEN_EPS < g[um]:  # closed, a better g: re-opened
                    todo[um] = arrive | done[um]
                    done[um] = 0
                elif multi:  # closed: opened again, under its own g and parent, for the
                    new = arrive & ~done[um]  # directions it has not jumped in yet
                    if new == 0:
                        continue
                    todo[um] = new
                    improve = False
                    gm = g[um]
                    cm = cnt[um]
                else:
                    continue
                if improve:
                    g[um] = gm
                    cnt[um] = cm
                    parent[um] = n
                state[um] = op
                if HM == H_CF:
                    cf = hmap[(mR - 1) * W + mC - 1]
                    fm = gm + _octile(mR, mC, tR, tC) / (cf if cf > cf_floor else cf_floor)
                else:
                    fm = _count_f(cm, mR, mC, tR, tC)
                eid = entry_id(counter, m)
                if sa == ka.shape[0]:
                    sa = heap_compact(ka, wa, sa, state, g, op)
                if by_score:
                    sa = heap_push(ka, 4, sa, sbits(-score[(mR - 1) * W + mC - 1]), fbits(fm),
                                   gbits(gm), eid)
                else:
                    sa = heap_push(ka, 3, sa, fbits(fm), gbits(gm), eid, eid)
                if focal:
                    if sb == kb.shape[0]:
                        sb = heap_compact(kb, 3, sb, state, g, op)
                    sb = heap_push(kb, 3, sb, fbits(fm), gbits(gm), eid, eid)
                counter += 1
            if focal and sa > 0:  # the open nodes now within the bound move into FOCAL
                bound = fw * bits_value(ka[0, 0])
                while sb > 0 and bits_value(kb[0, 0]) <= bound:
                    x, gw = heap_top(kb, 3)
                    fx = kb[0, 0]
                    ngx = kb[0, 1]
                    eid = kb[0, 2]
                    sb = heap_pop(kb, 3, sb)
                    if is_live(state, g, x, gw, op):
                        if sc == kc.shape[0]:
                            sc = heap_compact(kc, 4, sc, state, g, op)
                        xR = x // Wp
                        sc = heap_push(kc, 4, sc, sbits(-score[(xR - 1) * W + x - xR * Wp - 1]),
                                       fx, ngx, eid)
        sink[0] = acc
        plen = 0
        cost = np.inf
        if found:
            cost = count_g(cnt[pt])
            plen = _path(parent, pt, Wp, W, path_out)
        return found, cost, expansions, scanned, plen

    name = f"jps_guided_q{QM}_h{HM}"
    jps_guided.__name__ = name
    jps_guided.__qualname__ = name
    return njit(cache=True, _nrt=False)(jps_guided)


_KERNELS = {pair: _guided_kernel(*pair) for pair in MODE_PAIRS}


#: the guided kernel the batch template calls; each batch kernel binds its own variant here
#: (``transpath.search._jit.bind_globals``: a closure over a dispatcher would miss numba's
#: cache in every new process)
_variant = None


def _jps_guided_batch(grids, gidx, H, W, starts, goals, cc, fw, hmaps, scores, cf_floor,
                     reopen, spin, want_expanded, g, cnt, parent, state, todo, done,
                     path_tmp, ka, kb, kc, pg, rows, cols, sink):
    """The kernel on N tasks, task i on ``grids[gidx[i]]`` ((G, H*W) bool; ``starts`` /
    ``goals`` unpadded flat); ``hmaps`` / ``scores`` (N, H*W) or (1, 1) when unused;
    ``pg`` / ``rows`` / ``cols`` as :func:`._jps.jps_batch`. Returns (found, cost,
    expansions, scanned, offsets, paths, expanded)."""
    N = gidx.shape[0]
    HW = H * W
    found, cost, exps, offsets, paths, expanded = batch_results(N, HW, want_expanded)
    scans = np.empty(N, np.int64)
    use_h = hmaps.shape[1] == HW
    use_s = scores.shape[1] == HW
    for j in range(grids.shape[0]):
        encode(grids[j], H, W, pg[j], rows[j], cols[j])
    total = 0
    for i in range(N):
        j = gidx[i]
        hm = hmaps[i] if use_h else hmaps[0]
        sm = scores[i] if use_s else scores[0]
        found[i], cost[i], exps[i], scans[i], plen = _variant(
            pg[j], rows[j], cols[j], H, W, starts[i], goals[i], cc, fw, hm, sm, cf_floor,
            reopen, spin, g, cnt, parent, state, todo, done, expanded[i], path_tmp, ka, kb, kc,
            sink)
        paths, total = append_path(paths, total, path_tmp, plen)
        offsets[i + 1] = total
    return found, cost, exps, scans, offsets, paths[:total], expanded



def _batch_kernel(QM: int, HM: int):
    """The batch kernel of one guided variant, named ``jps_guided_batch_q{QM}_h{HM}``."""
    name = f"jps_guided_batch_q{QM}_h{HM}"
    return njit(cache=True)(bind_globals(_jps_guided_batch, name, _variant=_KERNELS[(QM, HM)]))


_BATCHES = {pair: _batch_kernel(*pair) for pair in MODE_PAIRS}


def kernel_for(qmode: int, hmode: int):
    """The compiled single-task kernel of a mode pair of :data:`MODE_PAIRS`."""
    return _KERNELS[(qmode, hmode)]


def batch_for(qmode: int, hmode: int):
    """The compiled batch kernel of a mode pair of :data:`MODE_PAIRS`."""
    return _BATCHES[(qmode, hmode)]
