"""Numba kernels of the search engine (flat arrays only, no Python objects).

Cells are flat indices ``n = row * W + col`` into a C-ordered ``(H, W)`` grid given
as a flat ``bool`` array (True = blocked).

Priority queues: one 4-ary heap implementation whose entries are rows of 3 or 4
uint64 words in a ``keys`` array, compared lexicographically as unsigned integers
(one compare per word, no float logic). Floats become words that order like them:
:func:`fbits` (f, g >= +0.0: the IEEE bits themselves), :func:`gbits` (~bits(g):
larger g first) and :func:`sbits` (any float: the score). The last word is the
entry's id :func:`entry_id`: the push number ``seq`` (unique, so the order is total
and deterministic) in the high 32 bits, the node in the low 32. Pops are bottom-up
(the hole walks to a leaf along the smaller children, the last entry sifts up) with
a tournament over the four children. A node whose ``g`` improves is pushed again;
its older entries become stale (their g word differs from the node's current g --
g only ever drops strictly --, or the node is closed, see :func:`is_live`) and are
dropped when they surface: they are never expanded nor counted. A full heap is
compacted (stale entries removed, heap rebuilt); a capacity of ``2 * H * W + 8`` rows
(see :func:`heap_capacity`) therefore always suffices.

Hot loops index arrays through :func:`uidx` (the index as uint64): for a signed index
numba emits a negative-index wrap-around test on every access (this and the stamps
below made the searches 8-14% faster: docs/results, session 8).

Key rows: f-order ``(fbits(f), gbits(g), id)`` (3 words): smaller f, then larger g,
then FIFO; score-order ``(sbits(-score), fbits(f), gbits(g), id)`` (4 words): higher
score, then smaller f, larger g, FIFO; Theta*'s ``(fbits(f), fbits(g), id)``: smaller f,
then *smaller* g, FIFO (:func:`theta_star`; its liveness check compares ``fbits``).

Exact ties (:func:`best_first`, every heuristic mode but H_COST): a node's g is not
``g[parent] + step`` -- whose rounding depends on the order of the 1 and sqrt(2) steps,
so that two paths of the same exact length got different bits and the "larger g" rule
applied only by chance -- but is computed from the path's move counts, kept per node
in ``cnt`` (int64: cardinal moves in the high 32 bits, diagonal in the low 32; a step
adds :data:`CNT_CARD` or 1): ``g = a + b * SQRT2`` (:func:`count_g`). sqrt(2) is
irrational, so equal exact lengths have equal counts and hence bit-identical floats;
and distinct ones differ by far more than the two roundings (|p - q sqrt(2)| >
1 / (3 q) for integers, against an error below 2**-50 * g), so the float order is the
exact order. With the octile heuristic (H_OCTILE) f is computed the same way,
``(a + w * hc) + (b + w * hd) * SQRT2`` for ``octile = hc + hd * sqrt(2)``
(:func:`octile_f`): exact for integer weights w (A*'s 1, WA*'s 2; also halves such as
1.5, where ``w * hc`` is exact), and for other w a fixed rounding of one formula, equal
for equal (counts, hc, hd). H_MAP (A*+HL) and H_CF (WA*+CF) add their float h to the
exact g; Focal's bound ``fw * f_min`` and GBFS's second key use these f. H_COST (Neural
A*'s learned cell costs) sums floats as before (``cnt`` unused). Without this, A* on an
empty 64x256 grid expanded 6,822 cells instead of the 256 of one optimal path.
Theta*'s costs are sums of square roots of different integers (no such cheap exact
form): compared as floats. Dijkstra settles every cell; the order among equal
distances changes none of the distances it returns (each is the minimum over the
settled neighbours, in floats).

Dijkstra (:func:`dijkstra_into`) needs no heap: with two move costs, two FIFO queues
(one per cost) each receive keys in nondecreasing order, so the smaller head is the
minimum -- exact, and 2.8x faster than the heap on 64x64 fields (docs/results, session 7).

Compilation is lazy and per variant: :func:`best_first` is generated once per mode pair
(:func:`best_first_for`) and so is its batch kernel (:func:`best_first_batch_for`), so a
first call compiles that algorithm's kernels only (seconds each; cached on disk, see
``search._jit`` for where and for the one-line notice).

The search kernels (:func:`best_first`, :func:`theta_star`, :func:`dijkstra_into`)
allocate nothing: every buffer is passed in, so batches and repeated calls reuse
them, and they are compiled without numba's reference counting (``_nrt=False``),
which would otherwise dominate the run time. Per-node buffers: ``g``, ``hval``
(float64), ``cnt`` (int64, g's move counts), ``parent`` (int64) and ``state``, a uint32 *stamp* array of H*W + 1
entries whose last entry is an epoch counter: each search takes the next two values
(:func:`begin_search`: OPEN = epoch, CLOSED = epoch + 1), so every stamp below OPEN
means unseen and no search has to reset what the previous one touched -- a search
costs O(cells touched), not O(H * W), with no list of touched cells to keep (the
whole array is zeroed once every ~2**31 searches, when the counter would wrap).
A fresh stamp array is ``np.zeros(H * W + 1, np.uint32)``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, types
from numba.cpython.unsafe.numbers import trailing_zeros
from numba.extending import intrinsic

from transpath.search._jit import bind_globals  # first: the cache folder, the compile notice

SQRT2 = math.sqrt(2.0)
OCT = SQRT2 - 1.0

#: queue modes of :func:`best_first`
Q_ASTAR = 0  # one heap in f-order
Q_FOCAL = 1  # OPEN (f-order), NOT-IN-FOCAL (f-order) and FOCAL (score-order)
Q_GBFS = 2  # one heap in score-order
Q_FOCAL_F = 3  # as Q_FOCAL, but FOCAL in the order of f - score: an estimate f-hat of the
               # path's cost, f plus a per-cell term (the bound stays Q_FOCAL's)

#: heuristic modes of :func:`best_first`
H_OCTILE = 0  # hweight * octile(n, goal)
H_MAP = 1  # hmap[n]
H_CF = 2  # octile(n, goal) / max(hmap[n], cf_floor)
H_COST = 3  # octile(n, goal); entering n costs hmap[n] >= 0 in g, no move cost (Neural
            # A*'s guidance cost map); the returned cost is still the path's on the grid

#: a closed node is re-opened only when its g improves by more than this
REOPEN_EPS = 1e-9

_DR = np.array([-1, 1, 0, 0, -1, -1, 1, 1], dtype=np.int64)
_DC = np.array([0, 0, -1, 1, -1, 1, -1, 1], dtype=np.int64)


@njit(cache=True)
def heap_capacity(cells):
    """Rows a heap needs for a grid of ``cells`` cells (compaction keeps it enough)."""
    return 2 * cells + 8


# --------------------------------------------------------------------------- heaps
@intrinsic
def _as_bits(typingctx, x):
    """Reinterpret a float64's bits as uint64 (no conversion)."""
    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], context.get_value_type(types.uint64))
    return types.uint64(types.float64), codegen


@intrinsic
def _as_float(typingctx, x):
    """Reinterpret a uint64's bits as float64 (the inverse of :func:`_as_bits`)."""
    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], context.get_value_type(types.float64))
    return types.float64(types.uint64), codegen


@njit(cache=True, inline="always")
def fbits(x):
    """The IEEE bit pattern of a float64 ``x >= +0.0`` as uint64: orders like ``x``
    (``x + 0.0`` turns -0.0 into +0.0)."""
    return _as_bits(x + 0.0)


@njit(cache=True, inline="always")
def bits_value(u):
    """The float64 whose bits :func:`fbits` gave."""
    return _as_float(u)


@njit(cache=True, inline="always")
def gbits(g):
    """A word that orders ``g >= +0.0`` descending (larger g first): ~bits(g)."""
    return ~fbits(g)


@njit(cache=True, inline="always")
def sbits(x):
    """Any finite float64 as a uint64 that orders like it (-0.0 taken as +0.0)."""
    u = _as_bits(x + 0.0)
    if u >> np.uint64(63):
        return ~u
    return u | np.uint64(0x8000000000000000)


@njit(cache=True, inline="always")
def entry_id(seq, node):
    """The last word of an entry: push number in the high 32 bits, node in the low."""
    return (np.uint64(seq) << np.uint64(32)) | np.uint64(node)


@njit(cache=True, inline="always")
def _lt_words(a0, a1, a2, a3, b0, b1, b2, b3, four):
    """Lexicographic (a0, a1, a2[, a3]) < (b0, b1, b2[, b3]) without branches (the
    comparisons of a heap are coin flips to a branch predictor)."""
    if four:
        last = (a2 < b2) | ((a2 == b2) & (a3 < b3))
    else:
        last = a2 < b2
    return (a0 < b0) | ((a0 == b0) & ((a1 < b1) | ((a1 == b1) & last)))


@njit(cache=True, inline="always")
def uidx(i):
    """A row index as uint64: numba indexes with unsigned integers without the
    negative-index wrap-around test it adds for signed ones (a select per access)."""
    return np.uint64(i)


@njit(cache=True, inline="always")
def _lt(keys, words, i, j):
    """Whether row ``i`` orders before row ``j`` (3 or 4 words, lexicographic)."""
    four = words == 4
    ui, uj = uidx(i), uidx(j)
    return _lt_words(keys[ui, 0], keys[ui, 1], keys[ui, 2], keys[ui, 3] if four else keys[ui, 2],
                     keys[uj, 0], keys[uj, 1], keys[uj, 2], keys[uj, 3] if four else keys[uj, 2],
                     four)


@njit(cache=True, inline="always")
def _lt_row(keys, words, i, x0, x1, x2, x3):
    """Whether row ``i`` orders before the entry (x0, x1, x2[, x3])."""
    four = words == 4
    ui = uidx(i)
    return _lt_words(keys[ui, 0], keys[ui, 1], keys[ui, 2], keys[ui, 3] if four else keys[ui, 2],
                     x0, x1, x2, x3, four)


@njit(cache=True, inline="always")
def _row_lt(x0, x1, x2, x3, keys, words, i):
    """Whether the entry (x0, x1, x2[, x3]) orders before row ``i``."""
    four = words == 4
    ui = uidx(i)
    return _lt_words(x0, x1, x2, x3, keys[ui, 0], keys[ui, 1], keys[ui, 2],
                     keys[ui, 3] if four else keys[ui, 2], four)


@njit(cache=True, inline="always")
def _copy_row(keys, words, dst, src):
    keys[uidx(dst), 0] = keys[uidx(src), 0]
    keys[uidx(dst), 1] = keys[uidx(src), 1]
    keys[uidx(dst), 2] = keys[uidx(src), 2]
    if words == 4:
        keys[uidx(dst), 3] = keys[uidx(src), 3]


@njit(cache=True, inline="always")
def _set_row(keys, words, i, x0, x1, x2, x3):
    keys[uidx(i), 0] = x0
    keys[uidx(i), 1] = x1
    keys[uidx(i), 2] = x2
    if words == 4:
        keys[uidx(i), 3] = x3


@njit(cache=True, inline="always")
def heap_top(keys, words):
    """(node, g word) of the top entry: the node is valid (not stale) iff it is open
    and the g word equals ``gbits(g[node])`` (see :func:`is_live`)."""
    w = keys[0, words - 1]
    return np.int64(w & np.uint64(0xFFFFFFFF)), keys[0, words - 2]


@njit(cache=True, inline="always")
def is_live(state, g, x, gword, op):
    """Whether an entry of node ``x`` with g word ``gword`` is the node's latest
    (``op``: this search's OPEN stamp, :func:`begin_search`): a node is pushed again
    only when its g strictly drops, so older entries carry another g; closed nodes'
    entries are stale too."""
    return state[uidx(x)] == op and gword == gbits(g[uidx(x)])


#: the epoch at which :func:`begin_search` zeroes the stamps instead of wrapping
STAMP_LIMIT = 0xFFFFFFF0


@njit(cache=True, _nrt=False)
def begin_search(state):
    """Start a search on the stamp array ``state`` (uint32, cells + 1; see the module
    docstring): returns this search's OPEN stamp (CLOSED is OPEN + 1; any stamp below
    OPEN means unseen) as int64."""
    last = state.shape[0] - 1
    op = np.int64(state[last]) + 2
    if op >= STAMP_LIMIT:
        for i in range(last):
            state[i] = 0
        op = np.int64(2)
    state[last] = op
    return op



@njit(cache=True, inline="always", _nrt=False)
def open_start(state, g, s):
    """:func:`begin_search`, then cell ``s`` opened with g 0: returns (OPEN, CLOSED)
    stamps of this search."""
    op = begin_search(state)
    state[s] = op
    g[s] = 0.0
    return op, op + 1

# The four heap operations below are NOT numba-inlined (``inline="always"``): inlined at
# every call site they made each kernel variant's compile 3x longer (A* 18.1 s -> 6.9 s,
# GBFS 19.2 s -> 6.0 s cold, first ``plan()`` 26.1 s -> 12.6 s) for 2% of A*'s and 6-13%
# of GBFS's search time (quiet 2-core machine, docs/results session 10). LLVM may still
# inline them.
@njit(cache=True, _nrt=False)
def _sift_up(keys, words, i, x0, x1, x2, x3):
    """Write the entry (x0, x1, x2[, x3]) into the hole at slot ``i``, moving it up
    past the parents it orders before."""
    while i > 0:
        p = (i - 1) >> 2
        if _row_lt(x0, x1, x2, x3, keys, words, p):
            _copy_row(keys, words, i, p)
            i = p
        else:
            break
    _set_row(keys, words, i, x0, x1, x2, x3)


@njit(cache=True, _nrt=False)
def heap_push(keys, words, size, x0, x1, x2, x3):
    """Insert an entry (a free row must exist); returns the new size. A 3-word heap
    ignores ``x3``; the last word is the entry's id (:func:`entry_id`)."""
    _sift_up(keys, words, size, x0, x1, x2, x3)
    return size + 1


@njit(cache=True, _nrt=False)
def _min_child(keys, words, c, size):
    """The smallest of the children ``c .. c + 3`` (those below ``size``)."""
    if c + 3 < size:  # a full set of four: a branch-free tournament
        b01 = c + np.int64(_lt(keys, words, c + 1, c))
        b23 = c + 2 + np.int64(_lt(keys, words, c + 3, c + 2))
        pick = np.int64(_lt(keys, words, b23, b01))
        return b01 + pick * (b23 - b01)
    best = c
    for j in range(c + 1, size):
        if _lt(keys, words, j, best):
            best = j
    return best


@njit(cache=True, _nrt=False)
def heap_pop(keys, words, size):
    """Drop the top entry (read it first: :func:`heap_top`); returns the new size.

    Bottom-up: the hole walks down to a leaf along the smaller children, then the
    last entry is sifted up from there (fewer comparisons than a sift-down: the last
    entry usually belongs near the bottom)."""
    size -= 1
    if size == 0:
        return 0
    x0 = keys[size, 0]
    x1 = keys[size, 1]
    x2 = keys[size, 2]
    x3 = keys[size, 3] if words == 4 else np.uint64(0)
    i = 0
    while True:
        c = 4 * i + 1
        if c >= size:
            break
        best = _min_child(keys, words, c, size)
        _copy_row(keys, words, i, best)
        i = best
    _sift_up(keys, words, i, x0, x1, x2, x3)
    return size


@njit(cache=True, _nrt=False)
def _sift_down(keys, words, k, size):
    """Move the entry at slot ``k`` down past the children (below ``size``) that order
    before it."""
    x0 = keys[k, 0]
    x1 = keys[k, 1]
    x2 = keys[k, 2]
    x3 = keys[k, 3] if words == 4 else np.uint64(0)
    c = 4 * k + 1
    while c < size:
        best = _min_child(keys, words, c, size)
        if not _lt_row(keys, words, best, x0, x1, x2, x3):
            break
        _copy_row(keys, words, k, best)
        k = best
        c = 4 * k + 1
    _set_row(keys, words, k, x0, x1, x2, x3)


@njit(cache=True, _nrt=False)
def heap_compact(keys, words, size, state, g, op, small_g=False):
    """Drop the stale entries (see :func:`is_live`, ``op`` the OPEN stamp; ``small_g``:
    entries whose g word is ``fbits(g)``, Theta*'s) and rebuild the heap; returns the
    new size."""
    last = words - 1
    j = 0
    for i in range(size):
        x = np.int64(keys[i, last] & np.uint64(0xFFFFFFFF))
        gw = keys[i, last - 1]
        if (state[x] == op and gw == fbits(g[x])) if small_g else is_live(state, g, x, gw, op):
            _copy_row(keys, words, j, i)
            j += 1
    # Floyd's heap construction: sift every inner node down
    for i in range((j - 2) // 4, -1, -1):
        _sift_down(keys, words, i, j)
    return j


@njit(cache=True, _nrt=False)
def heap_rekey_octile(keys, words, size, state, g, op, W, tr, tc):
    """Re-key an A* heap (entries ``(f, g, id)``, ``words`` 3) for plain A*: every live
    entry's f becomes g + the octile distance to ``(tr, tc)``; stale entries are dropped
    and the heap rebuilt (:func:`heap_compact`). Returns the new size."""
    last = words - 1
    for i in range(size):
        x = np.int64(keys[i, last] & np.uint64(0xFFFFFFFF))
        if is_live(state, g, x, keys[i, last - 1], op):
            r = x // W
            keys[i, 0] = fbits(g[x] + _octile(r, x - r * W, tr, tc))
    return heap_compact(keys, words, size, state, g, op)


# --------------------------------------------------------------------------- helpers
@njit(cache=True, inline="always")
def _octile(r, c, tr, tc):
    dr = abs(r - tr)
    dc = abs(c - tc)
    if dr < dc:
        return OCT * dr + dc
    return OCT * dc + dr


#: a cardinal step in a move-count word (:func:`count_g`); a diagonal step adds 1
CNT_CARD = np.int64(1) << np.int64(32)
_CNT_LOW = np.int64(0xFFFFFFFF)


@njit(cache=True, inline="always")
def count_g(cnt):
    """The canonical g of a move-count word ``cnt`` (cardinal moves in the high 32 bits,
    diagonal ones in the low 32): ``a + b * SQRT2`` in two roundings, the same float for
    every path with the same counts (see the module docstring)."""
    return np.float64(cnt >> np.int64(32)) + np.float64(cnt & _CNT_LOW) * SQRT2


@njit(cache=True, inline="always")
def octile_f(cnt, r, c, tr, tc, w):
    """The canonical ``f = g + w * octile`` of a node with move counts ``cnt`` at (r, c),
    goal (tr, tc): ``(a + w * hc) + (b + w * hd) * SQRT2`` with ``hc = max - min`` and
    ``hd = min`` of the row and column distances (octile = hc + hd * sqrt(2))."""
    dr = abs(r - tr)
    dc = abs(c - tc)
    lo = dr if dr < dc else dc
    hc = (dr + dc) - 2 * lo
    return ((np.float64(cnt >> np.int64(32)) + w * np.float64(hc))
            + (np.float64(cnt & _CNT_LOW) + w * np.float64(lo)) * SQRT2)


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
@njit(cache=True, inline="always")
def _next_move(mask):
    """The lowest set bit of a move mask: (its index k, the mask without it)."""
    return trailing_zeros(mask), mask & (mask - np.uint8(1))


@njit(cache=True, _nrt=False)
def legal_moves(grid, H, W, cc, out):
    """``out[n]`` (uint8, size H*W): bit k set when move k (``_DR[k]``, ``_DC[k]``) from
    cell n stays on the grid and lands on a free cell and, for a diagonal without
    corner cutting (``cc`` False), both side cells are free; 0 on blocked cells."""
    for r in range(H):
        for c in range(W):
            n = r * W + c
            m = 0
            if not grid[n]:
                for k in range(8):
                    rr = r + _DR[k]
                    cm = c + _DC[k]
                    if rr < 0 or rr >= H or cm < 0 or cm >= W or grid[rr * W + cm]:
                        continue
                    if k >= 4 and not cc and (grid[rr * W + c] or grid[r * W + cm]):
                        continue
                    m |= 1 << k
            out[n] = m


def _best_first_kernel(QM: int, HM: int):
    """The best-first kernel, compiled for queue mode ``QM`` and heuristic mode ``HM``
    (compile-time constants, so that numba folds the other modes' branches out of the
    inner loop; -1: the mode is read from the ``qmode`` / ``hmode`` argument at run time).
    One source for every variant; :func:`best_first_for` picks one. Each variant gets a
    name of its own (``best_first_q{QM}_h{HM}``), hence a numba cache file of its own:
    variants sharing one cache index could be overwritten by another process compiling a
    different variant at the same time, and then load its code."""

    def best_first(moves, H, W, s, t, qmode_arg, hmode_arg, hweight, fw, hmap, score, cf_floor,
                   reopen, g, hval, cnt, parent, state, expanded, path_out, ka, kb, kc,
                   budget=0, resume=False):
        """Generic best-first search from ``s`` to ``t`` (flat indices) on a grid given by
        its legal moves (``moves``, :func:`legal_moves`: the move rule is in there).

        ``qmode``: Q_ASTAR, Q_FOCAL (bound factor ``fw``), Q_FOCAL_F (the same, FOCAL in
        the order of ``f - score``) or Q_GBFS. ``hmode``: H_OCTILE
        (times ``hweight``), H_MAP or H_CF (``hmap``, floor ``cf_floor``), or H_COST
        (octile h; g sums ``hmap`` over the entered cells instead of the move costs). ``score`` is
        the secondary key of Q_FOCAL / Q_GBFS (higher first; Q_FOCAL_F: ``f - score``
        lower first).
        ``g``, ``hval`` (float64) and ``cnt`` (int64, the move counts of g: see the module
        docstring; unused by H_COST) are per-node work buffers of H*W entries.
        ``reopen``: re-open closed nodes reached with a smaller g. ``expanded``: bool
        array of size H*W to mark, or of size 0. Heaps: ``ka`` (main / OPEN: 3 words,
        4 for Q_GBFS), ``kb`` (focal: open, not in FOCAL; 3 words) and ``kc`` (focal:
        FOCAL; 4 words), uint64 arrays of :func:`heap_capacity` rows (the last two only
        for Q_FOCAL). ``budget`` > 0: give up (not found) once that many nodes were
        expanded without reaching ``t`` (the learned planners' safeguard; 0: no limit).
        ``resume`` (Q_ASTAR with ``reopen`` only): at the budget, go on as plain A*
        instead of giving up -- every open node re-keyed to g + octile, the closed ones
        kept (re-opened when reached cheaper), so the path is optimal and the nodes
        already closed with their optimal g are not expanded again.
        Returns (found, cost, expansions, path_len); the path is in ``path_out``.
        """
        qmode = QM if QM >= 0 else qmode_arg
        hmode = HM if HM >= 0 else hmode_arg
        mark = expanded.shape[0] > 0
        wa = 4 if qmode == Q_GBFS else 3  # words of the main heap's entries
        cell_cost = hmode == H_COST
        octile_h = hmode == H_OCTILE or hmode == H_COST
        exact_f = hmode == H_OCTILE  # f from the move counts too (octile_f)
        focal = qmode == Q_FOCAL or qmode == Q_FOCAL_F
        fhat = 1.0 if qmode == Q_FOCAL_F else 0.0  # f's share in FOCAL's key
        by_score = qmode == Q_GBFS
        tr = t // W
        tc = t - tr * W
        sa = 0
        sb = 0
        sc = 0
        counter = 0

        op, closed = open_start(state, g, s)
        cnt[s] = 0
        hval[s] = _heuristic(s, s // W, s % W, tr, tc, hmode, hweight, hmap, cf_floor)
        parent[s] = -1
        if exact_f:
            fs = octile_f(np.int64(0), s // W, s % W, tr, tc, hweight)
        else:
            fs = hval[s]
        eid = entry_id(counter, s)
        if by_score:
            sa = heap_push(ka, wa, sa, sbits(-score[s]), fbits(fs), gbits(0.0), eid)
        else:
            sa = heap_push(ka, wa, sa, fbits(fs), gbits(0.0), eid, eid)
        if focal:
            sc = heap_push(kc, 4, sc, sbits(fhat * fs - score[s]), fbits(fs), gbits(0.0), eid)
        counter += 1

        found = False
        expansions = 0
        astar_now = False  # resumed as plain A* (f = g + octile)
        while True:
            if resume and budget > 0 and expansions >= budget:
                budget = 0  # no limit from here on
                astar_now = True
                sa = heap_rekey_octile(ka, wa, sa, state, g, op, W, tr, tc)
            # ---- select the next node, dropping stale entries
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
            if n < 0 or (budget > 0 and expansions >= budget):
                break
            state[uidx(n)] = closed
            expansions += 1
            if mark:
                expanded[n] = True
            if n == t:
                found = True
                break
            if focal:  # make OPEN's top valid: it gives f_min below
                while sa > 0:
                    x, gw = heap_top(ka, wa)
                    if is_live(state, g, x, gw, op):
                        break
                    sa = heap_pop(ka, wa, sa)
            # ---- expand
            r = n // W
            c = n - r * W
            gn = g[uidx(n)]
            cn = cnt[uidx(n)]
            mask = moves[uidx(n)]
            while mask:  # the legal moves, in the order of _DR / _DC
                k, mask = _next_move(mask)
                rr = r + _DR[k]
                cm = c + _DC[k]
                m = rr * W + cm
                um = uidx(m)
                cmv = cn
                if cell_cost:  # Neural A*: the learned cost replaces the move's
                    gm = gn + hmap[um]
                else:  # canonical: from the move counts, not g[n] + step
                    cmv = cn + (np.int64(1) if k >= 4 else CNT_CARD)
                    gm = count_g(cmv)
                st = state[um]
                if st < op:  # unseen in this search
                    if not octile_h and not astar_now:
                        hval[um] = _heuristic(m, rr, cm, tr, tc, hmode, hweight, hmap, cf_floor)
                elif st == op:
                    if not gm < g[um]:
                        continue
                elif not (reopen and gm + REOPEN_EPS < g[um]):
                    if by_score and gm + REOPEN_EPS < g[um]:
                        # GBFS, a closed node reached cheaper: take the shorter parent
                        # without re-opening it (the expansion order is unchanged, as a
                        # closed node's g keys nothing; the path only gets shorter)
                        g[um] = gm
                        cnt[um] = cmv
                        parent[um] = n
                    continue
                state[um] = op
                g[um] = gm
                if not cell_cost:
                    cnt[um] = cmv
                parent[um] = n
                if exact_f:  # recomputed: cheaper than a store and a load
                    fm = octile_f(cmv, rr, cm, tr, tc, hweight)
                elif octile_h:
                    fm = gm + hweight * _octile(rr, cm, tr, tc)
                elif astar_now:
                    fm = gm + _octile(rr, cm, tr, tc)
                else:
                    fm = gm + hval[um]
                eid = entry_id(counter, m)
                if sa == ka.shape[0]:
                    sa = heap_compact(ka, wa, sa, state, g, op)
                if by_score:
                    sa = heap_push(ka, wa, sa, sbits(-score[um]), fbits(fm), gbits(gm), eid)
                else:
                    sa = heap_push(ka, wa, sa, fbits(fm), gbits(gm), eid, eid)
                if focal:  # parked outside FOCAL until f_min is known again (below)
                    if sb == kb.shape[0]:
                        sb = heap_compact(kb, 3, sb, state, g, op)
                    sb = heap_push(kb, 3, sb, fbits(fm), gbits(gm), eid, eid)
                counter += 1
            if focal and sa > 0:
                # move the open nodes within the bound (new ones, and older ones if f_min rose)
                # into FOCAL. OPEN's top holds f_min: it was made valid above, pushes are
                # valid, and a superseded top has the f of its replacement.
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
                        sc = heap_push(kc, 4, sc, sbits(fhat * bits_value(fx) - score[x]), fx, ngx, eid)

        plen = 0
        cost = np.inf
        if found:
            plen, cost = _trace(parent, t, path_out, W)
        return found, cost, expansions, plen

    name = f"best_first_q{QM}_h{HM}".replace("-", "m")
    best_first.__name__ = name
    best_first.__qualname__ = name
    return njit(cache=True, _nrt=False)(best_first)


#: The generic kernel (modes at run time), e.g. for ``py_func`` tests.
best_first = _best_first_kernel(-1, -1)
#: the (queue, heuristic) mode pairs the search API uses; each gets a compiled variant of
#: its own (and a batch kernel of its own, :func:`best_first_batch_for`)
MODE_PAIRS = ((Q_ASTAR, H_OCTILE), (Q_ASTAR, H_MAP), (Q_ASTAR, H_CF), (Q_ASTAR, H_COST),
              (Q_FOCAL, H_OCTILE), (Q_FOCAL_F, H_OCTILE), (Q_GBFS, H_OCTILE))
_SPECIALIZED = {pair: _best_first_kernel(*pair) for pair in MODE_PAIRS}


def best_first_for(qmode: int, hmode: int):
    """The compiled variant of :func:`best_first` for these modes (the generic one if
    the pair has none); same arguments and results."""
    return _SPECIALIZED.get((qmode, hmode), best_first)


@njit(cache=True)
def batch_results(N, HW, want_expanded):
    """The result arrays of a batch kernel over ``N`` tasks of ``HW`` cells: (found,
    cost, expansions, offsets, paths, expanded); ``paths`` grows with
    :func:`append_path`, ``expanded`` has rows of ``HW`` if ``want_expanded`` else 0."""
    return (np.zeros(N, np.bool_), np.empty(N, np.float64), np.empty(N, np.int64),
            np.zeros(N + 1, np.int64), np.empty(1024, np.int64),
            np.zeros((N, HW if want_expanded else 0), np.bool_))


@njit(cache=True)
def append_path(paths, total, src, plen):
    """Append ``src[:plen]`` to the growable ``paths``; returns (paths, new total)."""
    if total + plen > paths.shape[0]:
        bigger = np.empty(max(2 * paths.shape[0], total + plen), np.int64)
        bigger[:total] = paths[:total]
        paths = bigger
    paths[total:total + plen] = src[:plen]
    return paths, total + plen


#: the search the batch template calls; each batch kernel binds its own variant here
#: (:func:`._jit.bind_globals`)
_variant = best_first


def _best_first_batch(grids, gidx, H, W, starts, goals, qmode, hmode, hweight, fw, hmaps,
                     scores, cf_floor, cc, reopen, want_expanded, g, hval, cnt, parent,
                     state, path_tmp, ka, kb, kc, moves, budgets, resume):
    """Run ``_variant`` (:func:`best_first` or one of its variants) on N tasks: task i searches ``grids[gidx[i]]`` ((G, H*W)).

    ``hmaps``/``scores``: (N, H*W), or (1, 1) when unused. Work buffers as for
    :func:`best_first` (at least H*W cells; ``state`` a stamp array; ``kb``/``kc`` of
    one row unless Q_FOCAL / Q_FOCAL_F) and ``moves`` ((G, H*W) uint8, overwritten with each
    grid's legal moves): passed in so that repeated batches reuse memory. ``budgets``:
    (N,) int64 expansion limits (:func:`best_first`'s ``budget``), or size 0;
    ``resume``: go on as A* at the budget (:func:`best_first`). Returns
    (found, cost, expansions, offsets, paths, expanded) with task i's path in
    ``paths[offsets[i]:offsets[i + 1]]``."""
    N = gidx.shape[0]
    HW = H * W
    found, cost, exps, offsets, paths, expanded = batch_results(N, HW, want_expanded)
    use_h = hmaps.shape[1] == HW
    use_s = scores.shape[1] == HW
    use_b = budgets.shape[0] == N
    for j in range(grids.shape[0]):
        legal_moves(grids[j], H, W, cc, moves[j])
    total = 0
    for i in range(N):
        hm = hmaps[i] if use_h else hmaps[0]
        sm = scores[i] if use_s else scores[0]
        found[i], cost[i], exps[i], plen = _variant(
            moves[gidx[i]], H, W, starts[i], goals[i], qmode, hmode, hweight, fw, hm, sm,
            cf_floor, reopen, g, hval, cnt, parent, state, expanded[i], path_tmp,
            ka, kb, kc, budgets[i] if use_b else np.int64(0), resume)
        paths, total = append_path(paths, total, path_tmp, plen)
        offsets[i + 1] = total
    return found, cost, exps, offsets, paths[:total], expanded


def _batch_kernel(QM: int, HM: int):
    """The batch kernel of one :func:`best_first` variant (``best_first_for(QM, HM)``),
    compiled on its first call only: a batch of one algorithm compiles that algorithm's
    search and nothing else. Named ``best_first_batch_q{QM}_h{HM}`` (a cache file of its
    own, as the variants). The variant is bound as a global, not captured in a closure:
    a closure over a dispatcher misses numba's cache in every new process."""
    name = f"best_first_batch_q{QM}_h{HM}".replace("-", "m")
    return njit(cache=True)(bind_globals(_best_first_batch, name,
                                         _variant=best_first_for(QM, HM)))


_BATCHES = {pair: _batch_kernel(*pair) for pair in MODE_PAIRS}
#: The generic batch kernel (modes at run time; compiles the generic kernel).
best_first_batch = _batch_kernel(-1, -1)


def best_first_batch_for(qmode: int, hmode: int):
    """The batch kernel of :func:`best_first_for` ``(qmode, hmode)`` (arguments and
    results: see ``best_first_batch``'s docstring); the generic one if the pair has none."""
    return _BATCHES.get((qmode, hmode), best_first_batch)


# --------------------------------------------------------------------------- dijkstra
@njit(cache=True)
def fifo_capacity(cells):
    """Entries each of :func:`dijkstra_into`'s two queues needs for ``cells`` cells (a
    node enters the unit-cost queue at most 4 times, the diagonal one at most 4)."""
    return 4 * cells + 4


@njit(cache=True, _nrt=False)
def dijkstra_into(moves, H, W, s, dist, done, qk, qv):
    """Fill ``dist`` (size H*W, float64) with the distance from ``s``; inf elsewhere.

    Exact Dijkstra with two FIFO queues, one per move cost (row 0: cost 1, row 1:
    sqrt(2)): nodes are settled in nondecreasing distance d and each queue receives
    d + its cost, so each queue's keys are nondecreasing and the smaller head is the
    minimum (the unit queue first on a tie). ``moves``: the grid's :func:`legal_moves`
    (the move rule is in there). ``done`` (uint8) must be zero on entry and is left 1
    on every reached cell; ``qk`` (2, C) float64 and ``qv`` (2, C) int32 scratch, C >=
    :func:`fifo_capacity`.
    """
    for i in range(H * W):
        dist[i] = np.inf
    h0 = 0
    t0 = 1
    h1 = 0
    t1 = 0
    dist[s] = 0.0
    qk[0, 0] = 0.0
    qv[0, 0] = s
    while h0 < t0 or h1 < t1:
        if h1 >= t1 or (h0 < t0 and qk[0, uidx(h0)] <= qk[1, uidx(h1)]):
            d = qk[0, uidx(h0)]
            n = np.int64(qv[0, uidx(h0)])
            h0 += 1
        else:
            d = qk[1, uidx(h1)]
            n = np.int64(qv[1, uidx(h1)])
            h1 += 1
        if done[uidx(n)]:
            continue
        done[uidx(n)] = 1
        r = n // W
        c = n - r * W
        mask = moves[uidx(n)]
        while mask:
            k, mask = _next_move(mask)
            m = (r + _DR[k]) * W + c + _DC[k]
            um = uidx(m)
            if done[um]:
                continue
            if k < 4:
                dm = d + 1.0
                if dm < dist[um]:
                    dist[um] = dm
                    qk[0, uidx(t0)] = dm
                    qv[0, uidx(t0)] = m
                    t0 += 1
            else:
                dm = d + SQRT2
                if dm < dist[um]:
                    dist[um] = dm
                    qk[1, uidx(t1)] = dm
                    qv[1, uidx(t1)] = m
                    t1 += 1


@njit(cache=True)
def dijkstra_batch(grids, gidx, H, W, sources, cc):
    """Distance maps (N, H*W) from ``sources[i]`` on ``grids[gidx[i]]`` ((G, H*W))."""
    N = gidx.shape[0]
    HW = H * W
    out = np.empty((N, HW), np.float64)
    done = np.zeros(HW, np.uint8)
    qk = np.empty((2, fifo_capacity(HW)), np.float64)
    qv = np.empty((2, fifo_capacity(HW)), np.int32)
    moves = np.empty((grids.shape[0], HW), np.uint8)
    for j in range(grids.shape[0]):
        legal_moves(grids[j], H, W, cc, moves[j])
    for i in range(N):
        done[:] = 0
        dijkstra_into(moves[gidx[i]], H, W, sources[i], out[i], done, qk, qv)
    return out


# --------------------------------------------------------------------------- theta*
@njit(cache=True, inline="always")
def _segment_start(W, a, b):
    """The walk from the centre of flat cell ``a`` towards that of ``b``: (row, col of
    ``a``, |row step count|, |col step count|, row sign, col sign)."""
    r = a // W
    c = a - r * W
    r1 = b // W
    c1 = b - r1 * W
    return r, c, abs(r1 - r), abs(c1 - c), 1 if r1 > r else -1, 1 if c1 > c else -1


@njit(cache=True, inline="always")
def _segment_step(r, c, ir, ic, dr, dc, sr, sc):
    """One step of the walk (:func:`_segment_start`) into the next cell whose interior
    the segment crosses (exact integer test, ``ir`` / ``ic`` the row / col steps taken);
    returns (r, c, ir, ic, through a corner: both moved at once)."""
    lhs = (1 + 2 * ic) * dr
    rhs = (1 + 2 * ir) * dc
    if lhs <= rhs:
        c += sc
        ic += 1
    if lhs >= rhs:
        r += sr
        ir += 1
    return r, c, ir, ic, lhs == rhs


@njit(cache=True, _nrt=False)
def line_of_sight(grid, W, a, b, cc):
    """Whether the segment between the centres of cells ``a`` and ``b`` (flat) is free.

    Walks the cells whose interior the segment crosses (:func:`_segment_step`). Where
    it passes exactly through a cell corner, the two side cells must also be free
    when ``cc`` (corner cutting) is False.
    """
    r, c, dr, dc, sr, sc = _segment_start(W, a, b)
    if grid[uidx(r * W + c)]:
        return False
    ir = 0
    ic = 0
    while ir < dr or ic < dc:
        r, c, ir, ic, corner = _segment_step(r, c, ir, ic, dr, dc, sr, sc)
        # the two side cells of a corner, seen from the cell entered
        if corner and not cc and (grid[uidx(r * W + c - sc)] or grid[uidx((r - sr) * W + c)]):
            return False
        if grid[uidx(r * W + c)]:
            return False
    return True


@njit(cache=True, _nrt=False)
def segment_cells(W, a, b, out, k):
    """Append to ``out`` (from index ``k``) the cells whose interior the segment from
    the centre of ``a`` to the centre of ``b`` crosses, ``a`` excluded; returns the
    new length."""
    r, c, dr, dc, sr, sc = _segment_start(W, a, b)
    ir = 0
    ic = 0
    while ir < dr or ic < dc:
        r, c, ir, ic, _ = _segment_step(r, c, ir, ic, dr, dc, sr, sc)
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
def theta_star(grid, moves, H, W, s, t, cc, limit, g, parent, state, expanded, path_out,
               keys, dist_out):
    """Theta* (Nash et al. 2007, basic) between cell centres, no re-opening; the one
    any-angle kernel (searches and the dataset's fields).

    ``t >= 0``: towards ``t`` with the Euclidean heuristic, stops when ``t`` is popped;
    the turning points go to ``path_out``. ``t < 0``: the any-angle distance *field* of
    ``s`` (heuristic 0), run until OPEN is empty or the smallest open cost exceeds
    ``limit``; ``dist_out`` (H*W float64, or size 0) receives every settled cell's cost
    and inf elsewhere -- cells settle in cost order, so every cell whose cost is <=
    ``limit`` gets exactly the value of the unlimited run. Order: smallest f, then
    *smallest* g, then earliest inserted (a re-keyed node counts as inserted anew):
    unlike the best-first searches, whose ties go to the largest g, because it gives
    shorter any-angle paths (docs/results, session 7). ``keys``: a 3-word heap. A
    neighbour ``m`` of ``n`` already open is skipped before the line-of-sight test when
    ``g[parent(n)] + |parent(n) m|`` cannot improve it (the step from ``n`` cannot
    either: ``g[n] = g[parent(n)] + |parent(n) n|``, triangle inequality). ``moves``:
    the grid's :func:`legal_moves` for ``cc``. Returns (found, cost, expansions,
    n_vertices); in field mode found is False and cost inf.
    """
    mark = expanded.shape[0] > 0
    field = t < 0
    fill = dist_out.shape[0] > 0
    if fill:
        for i in range(H * W):
            dist_out[i] = np.inf
    size = 0
    counter = 0
    op, closed = open_start(state, g, s)
    parent[s] = s
    eid = entry_id(counter, s)
    size = heap_push(keys, 3, size, fbits(0.0 if field else _euclid(s, t, W)), fbits(0.0),
                     eid, eid)
    counter += 1
    found = False
    expansions = 0
    while size > 0:
        n, gw = heap_top(keys, 3)
        size = heap_pop(keys, 3, size)
        if not (state[uidx(n)] == op and gw == fbits(g[uidx(n)])):
            continue
        if field and g[uidx(n)] > limit:
            break
        state[uidx(n)] = closed
        expansions += 1
        if mark:
            expanded[n] = True
        if fill:
            dist_out[n] = g[uidx(n)]
        if n == t:
            found = True
            break
        r = n // W
        c = n - r * W
        p = parent[uidx(n)]
        gp = g[uidx(p)]
        mask = moves[uidx(n)]
        while mask:
            k, mask = _next_move(mask)
            m = (r + _DR[k]) * W + c + _DC[k]
            um = uidx(m)
            sm = state[um]
            if sm == closed:
                continue
            gm = gp + _euclid(p, m, W)
            if sm == op and not gm < g[um]:
                continue  # even the shortcut through parent(n) cannot improve m
            if p != n and line_of_sight(grid, W, p, m, cc):
                par = p
            else:
                gm = g[uidx(n)] + (SQRT2 if k >= 4 else 1.0)
                par = n
                if sm == op and not gm < g[um]:
                    continue
            state[um] = op
            g[um] = gm
            parent[um] = par
            if size == keys.shape[0]:
                size = heap_compact(keys, 3, size, state, g, op, True)
            eid = entry_id(counter, m)
            size = heap_push(keys, 3, size, fbits(gm if field else gm + _euclid(m, t, W)),
                             fbits(gm), eid, eid)
            counter += 1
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
    return found, cost, expansions, k


@njit(cache=True)
def theta_star_batch(grids, gidx, H, W, starts, goals, cc, want_expanded, g, parent, state,
                     path_tmp, keys, moves):
    """Theta* on N tasks (task i on ``grids[gidx[i]]``; buffers as for
    :func:`best_first_batch`); returns (found, cost, expansions, offsets, vertices,
    expanded)."""
    N = gidx.shape[0]
    HW = H * W
    found, cost, exps, offsets, paths, expanded = batch_results(N, HW, want_expanded)
    for j in range(grids.shape[0]):
        legal_moves(grids[j], H, W, cc, moves[j])
    no_dist = np.empty(0, np.float64)
    total = 0
    for i in range(N):
        found[i], cost[i], exps[i], plen = theta_star(
            grids[gidx[i]], moves[gidx[i]], H, W, starts[i], goals[i], cc, np.inf, g, parent,
            state, expanded[i], path_tmp, keys, no_dist)
        paths, total = append_path(paths, total, path_tmp, plen)
        offsets[i + 1] = total
    return found, cost, exps, offsets, paths[:total], expanded


# --------------------------------------------------------------------------- fields
# Whole-grid fields of one flat grid (bool, H*W), for the dataset's ground truth: each
# allocates its buffers and runs the kernels above.


@njit(cache=True)
def distance_field(grid, H, W, s, cc):
    """8-connected distances from flat cell ``s`` (:func:`dijkstra_into`): (H*W,) float64,
    inf where unreachable or blocked (all inf when ``s`` is blocked)."""
    HW = H * W
    out = np.empty(HW, np.float64)
    if grid[s]:
        out[:] = np.inf
        return out
    moves = np.empty(HW, np.uint8)
    legal_moves(grid, H, W, cc, moves)
    dijkstra_into(moves, H, W, s, out, np.zeros(HW, np.uint8),
                  np.empty((2, fifo_capacity(HW)), np.float64),
                  np.empty((2, fifo_capacity(HW)), np.int32))
    return out


@njit(cache=True)
def _theta_run(grid, H, W, s, t, cc, limit, dist_out):
    HW = H * W
    moves = np.empty(HW, np.uint8)
    legal_moves(grid, H, W, cc, moves)
    path = np.empty(HW, np.int64)
    fd, cost, _, k = theta_star(grid, moves, H, W, s, t, cc, limit, np.empty(HW, np.float64),
                                np.empty(HW, np.int64), np.zeros(HW + 1, np.uint32),
                                np.zeros(0, np.bool_), path,
                                np.empty((heap_capacity(HW), 3), np.uint64), dist_out)
    return fd, cost, path[:k].copy()


@njit(cache=True)
def theta_field(grid, H, W, s, cc, limit):
    """Any-angle distance field of flat cell ``s`` (:func:`theta_star` in field mode):
    (H*W,) float64, inf where unreachable, blocked or above ``limit``."""
    out = np.empty(H * W, np.float64)
    if grid[s]:
        out[:] = np.inf
        return out
    _theta_run(grid, H, W, s, -1, cc, limit, out)
    return out


@njit(cache=True)
def theta_route(grid, H, W, s, t, cc):
    """Theta* from flat ``s`` to flat ``t``: (cost, flat turning points from s to t);
    (inf, empty) when unreachable or an end is blocked."""
    if grid[s] or grid[t]:
        return np.inf, np.zeros(0, np.int64)
    fd, cost, path = _theta_run(grid, H, W, s, t, cc, np.inf, np.zeros(0, np.float64))
    if not fd:
        return np.inf, np.zeros(0, np.int64)
    return cost, path


@njit(cache=True)
def ppm_ratio(num, ds, dg, out):
    """``out[i] = min(1, num / (ds[i] + dg[i]))`` where the sum is finite and positive, 1
    where it is 0, else 0 (the dataset's PPM ratio; flat float64 arrays)."""
    for i in range(ds.shape[0]):
        den = ds[i] + dg[i]
        if np.isfinite(den) and den > 0.0:
            v = num / den
            out[i] = 1.0 if v > 1.0 else v
        else:
            out[i] = 1.0 if den == 0.0 else 0.0
