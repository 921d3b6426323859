"""Procedural map families drawn whole at any size: the generalisation benchmark's maps
and the ``--source families`` training data.

Unlike :mod:`transpath.data.diverse` (32x32 quadrants tiled into 64x64 maps), each
generator draws one coherent ``size x size`` map, so structures span the whole map
(a maze's corridors, a room plan's doors, a warehouse's aisles):

* ``random``: independent obstacles at a density drawn from 10-40%;
* ``caves``: smoothed noise (a Gaussian-filtered random field cut at a density of
  25-50%) or a cellular automaton (the 5/4 rule from 40-52% fill);
* ``maze``: a perfect maze (depth-first backtracker) with corridors of width 1-8 and
  walls of width 1-2, a few extra openings;
* ``rooms``: recursive division: chambers split by 1-cell walls, each wall pierced by
  one or two doors of width 1-4, down to rooms of 4-12 cells;
* ``city``: rectangular blocks between streets of width 1-4, each block a building, a
  few buildings with courtyards, some blocks empty;
* ``shapes``: random squares, discs and crosses of mixed sizes, plus scattered blocked
  cells (the UPath recipe);
* ``warehouse`` (held out): racks of shelving 1-2 cells deep in rows, split by cross
  aisles, with a free border lane;
* ``traps`` (held out): U- and C-shaped concave obstacles of many sizes and
  orientations (bug traps for greedy search), over light clutter;
* ``rings`` (held out): concentric square or round walls, each with one to three gaps.

:data:`TRAIN_FAMILIES` are the families training may draw; :data:`HELDOUT_FAMILIES`
are only ever used by the benchmark (:mod:`transpath.evaluate.suite`), so that it
measures map classes the weights never saw.

Arrays are ``bool`` indexed ``(row, col)``, ``True`` = blocked. Generation is
deterministic per ``(family, size, seed, index)``.
"""

from __future__ import annotations

import zlib
from collections.abc import Callable

import numpy as np
from scipy import ndimage

from transpath.errors import TranspathError

Rng = np.random.Generator


def _random(rng: Rng, s: int) -> np.ndarray:
    return rng.random((s, s)) < rng.uniform(0.10, 0.40)


def _caves(rng: Rng, s: int) -> np.ndarray:
    if rng.random() < 0.5:
        sigma = rng.uniform(1.0, max(1.5, s / 16))
        field = ndimage.gaussian_filter(rng.standard_normal((s, s)), sigma, mode="wrap")
        return field > np.quantile(field, 1.0 - rng.uniform(0.25, 0.50))
    g = rng.random((s, s)) < rng.uniform(0.40, 0.52)
    kernel = np.ones((3, 3))
    for _ in range(int(rng.integers(4, 6))):
        n = ndimage.convolve(g.astype(np.int8), kernel, mode="constant", cval=1)
        g = n >= 5
    return g


def _maze(rng: Rng, s: int) -> np.ndarray:
    corridor = int(rng.integers(1, 9))
    wall = int(rng.integers(1, 3))
    pitch = corridor + wall
    n = max(2, (s - wall) // pitch)
    g = np.ones((s, s), dtype=bool)
    off = max(0, (s - (n * pitch + wall)) // 2)

    def cell(i: int, j: int) -> tuple[slice, slice]:
        r0 = off + wall + i * pitch
        c0 = off + wall + j * pitch
        return slice(r0, min(s, r0 + corridor)), slice(c0, min(s, c0 + corridor))

    seen = np.zeros((n, n), dtype=bool)
    stack = [(int(rng.integers(n)), int(rng.integers(n)))]
    seen[stack[0]] = True
    g[cell(*stack[0])] = False
    steps = ((0, 1), (1, 0), (0, -1), (-1, 0))
    while stack:
        i, j = stack[-1]
        nxt = [(i + di, j + dj) for di, dj in steps
               if 0 <= i + di < n and 0 <= j + dj < n and not seen[i + di, j + dj]]
        if not nxt:
            stack.pop()
            continue
        a, b = nxt[int(rng.integers(len(nxt)))]
        seen[a, b] = True
        _open_between(g, cell(i, j), cell(a, b))
        g[cell(a, b)] = False
        stack.append((a, b))
    for _ in range(int(rng.integers(0, n + 1))):  # a few loops
        i, j = (int(v) for v in rng.integers(0, n, size=2))
        di, dj = steps[int(rng.integers(4))]
        if 0 <= i + di < n and 0 <= j + dj < n:
            _open_between(g, cell(i, j), cell(i + di, j + dj))
    return g


def _open_between(g: np.ndarray, a: tuple[slice, slice], b: tuple[slice, slice]) -> None:
    """Clear the bounding box of two corridor cells (the wall between them)."""
    r0, r1 = min(a[0].start, b[0].start), max(a[0].stop, b[0].stop)
    c0, c1 = min(a[1].start, b[1].start), max(a[1].stop, b[1].stop)
    g[r0:r1, c0:c1] = False


def _rooms(rng: Rng, s: int) -> np.ndarray:
    g = np.zeros((s, s), dtype=bool)
    min_room = int(rng.integers(4, 13))

    def divide(r0: int, r1: int, c0: int, c1: int) -> None:
        h, w = r1 - r0, c1 - c0
        if h < 2 * min_room + 1 and w < 2 * min_room + 1:
            return
        horizontal = h > w if h != w else bool(rng.random() < 0.5)
        if horizontal and h < 2 * min_room + 1:
            horizontal = False
        if not horizontal and w < 2 * min_room + 1:
            horizontal = True
        if horizontal:
            r = int(rng.integers(r0 + min_room, r1 - min_room))
            g[r, c0:c1] = True
            _doors(g, rng, r, c0, c1, True)
            divide(r0, r, c0, c1)
            divide(r + 1, r1, c0, c1)
        else:
            c = int(rng.integers(c0 + min_room, c1 - min_room))
            g[r0:r1, c] = True
            _doors(g, rng, c, r0, r1, False)
            divide(r0, r1, c0, c)
            divide(r0, r1, c + 1, c1)

    divide(0, s, 0, s)
    return g


def _doors(g: np.ndarray, rng: Rng, line: int, a: int, b: int, horizontal: bool) -> None:
    for _ in range(1 + int(rng.random() < 0.3)):
        w = int(min(rng.integers(1, 5), b - a))
        p = int(rng.integers(a, b - w + 1))
        if horizontal:
            g[line, p:p + w] = False
        else:
            g[p:p + w, line] = False


def _city(rng: Rng, s: int) -> np.ndarray:
    g = np.zeros((s, s), dtype=bool)

    def cuts() -> list[tuple[int, int]]:
        out, p = [], int(rng.integers(0, 4))
        while p < s:
            block = int(rng.integers(5, 17))
            out.append((p, min(s, p + block)))
            p += block + int(rng.integers(1, 5))
        return out

    for r0, r1 in cuts():
        for c0, c1 in cuts():
            u = rng.random()
            if u < 0.12:
                continue  # an empty lot
            g[r0:r1, c0:c1] = True
            if u > 0.85 and r1 - r0 >= 7 and c1 - c0 >= 7:  # a courtyard with a gate
                g[r0 + 2:r1 - 2, c0 + 2:c1 - 2] = False
                side = int(rng.integers(4))
                mid_r, mid_c = (r0 + r1) // 2, (c0 + c1) // 2
                if side == 0:
                    g[r0:r0 + 2, mid_c] = False
                elif side == 1:
                    g[r1 - 2:r1, mid_c] = False
                elif side == 2:
                    g[mid_r, c0:c0 + 2] = False
                else:
                    g[mid_r, c1 - 2:c1] = False
    return g


def _shapes(rng: Rng, s: int) -> np.ndarray:
    g = np.zeros((s, s), dtype=bool)
    rr, cc = np.mgrid[0:s, 0:s]
    area = s * s
    target = rng.uniform(0.10, 0.35) * area
    while g.sum() < target:
        kind = int(rng.integers(3))
        size = int(rng.integers(2, max(3, s // 4)))
        r, c = (int(v) for v in rng.integers(0, s, size=2))
        if kind == 0:
            g[max(0, r - size):r + size, max(0, c - size):c + size] = True
        elif kind == 1:
            g |= (rr - r) ** 2 + (cc - c) ** 2 <= size * size
        else:
            t = int(rng.integers(1, 3))
            g[max(0, r - size):r + size, max(0, c - t):c + t] = True
            g[max(0, r - t):r + t, max(0, c - size):c + size] = True
    g |= rng.random((s, s)) < rng.uniform(0.0, 0.05)  # scattered blocked cells
    return g


def _warehouse(rng: Rng, s: int) -> np.ndarray:
    g = np.zeros((s, s), dtype=bool)
    depth = int(rng.integers(1, 3))
    aisle = int(rng.integers(1, 4))
    run = int(rng.integers(6, max(8, s // 3)))
    cross = int(rng.integers(1, 4))
    border = int(rng.integers(1, 4))
    vertical = bool(rng.random() < 0.5)
    r = border
    while r + depth <= s - border:
        c = border
        while c < s - border:
            g[r:r + depth, c:min(s - border, c + run)] = True
            c += run + cross
        r += depth + aisle
    if rng.random() < 0.3:  # pallets left in the aisles
        g |= rng.random((s, s)) < 0.02
    return g.T.copy() if vertical else g


def _traps(rng: Rng, s: int) -> np.ndarray:
    g = rng.random((s, s)) < rng.uniform(0.0, 0.06)
    for _ in range(int(rng.integers(2, max(3, s // 10)))):
        h = int(rng.integers(5, max(6, s // 2)))
        w = int(rng.integers(5, max(6, s // 2)))
        t = int(rng.integers(1, 3))
        r, c = int(rng.integers(0, max(1, s - h))), int(rng.integers(0, max(1, s - w)))
        u = np.zeros((h, w), dtype=bool)
        u[:t, :] = True
        u[:, :t] = True
        u[:, w - t:] = True
        if rng.random() < 0.4:  # a C: the mouth narrowed to a slot
            u[h - t:, :w // 3] = True
            u[h - t:, w - w // 3:] = True
        u = np.rot90(u, int(rng.integers(4)))
        hh, ww = u.shape
        g[r:r + hh, c:c + ww] |= u[:s - r, :s - c]
    return g


def _rings(rng: Rng, s: int) -> np.ndarray:
    g = np.zeros((s, s), dtype=bool)
    rr, cc = np.mgrid[0:s, 0:s]
    cr, cc0 = rng.uniform(0.3, 0.7, size=2) * s
    round_rings = bool(rng.random() < 0.5)
    d = (np.hypot(rr - cr, cc - cc0) if round_rings
         else np.maximum(np.abs(rr - cr), np.abs(cc - cc0)))
    ang = np.arctan2(rr - cr, cc - cc0)
    gap_w = rng.uniform(3, 6)
    radius = rng.uniform(3, 6)
    while radius < s:
        wall = (d >= radius) & (d < radius + 1)
        for a in rng.uniform(-np.pi, np.pi, size=int(rng.integers(1, 4))):
            da = np.abs(np.angle(np.exp(1j * (ang - a))))
            wall &= da * np.maximum(d, 1.0) > gap_w / 2
        g |= wall
        radius += rng.uniform(3, 8)
    return g


FAMILIES: dict[str, Callable[[Rng, int], np.ndarray]] = {
    "random": _random, "caves": _caves, "maze": _maze, "rooms": _rooms, "city": _city,
    "shapes": _shapes, "warehouse": _warehouse, "traps": _traps, "rings": _rings,
}
#: families training may draw (``transpath data build --source families``)
TRAIN_FAMILIES: tuple[str, ...] = ("random", "caves", "maze", "rooms", "city", "shapes")
#: families only the benchmark draws: map classes the trained weights never saw
HELDOUT_FAMILIES: tuple[str, ...] = ("warehouse", "traps", "rings")
#: the streams of the splits (a benchmark map is never a training map)
SPLIT_STREAMS: dict[str, int] = {"train": 1, "val": 2, "test": 3, "bench": 4}


def family_map(family: str, size: int, seed: int, index: int, split: str = "bench"
               ) -> np.ndarray:
    """Map ``index`` of ``family`` at ``size x size``: (size, size) bool, True = blocked.

    Deterministic per (family, size, seed, index, split)."""
    if family not in FAMILIES:
        raise TranspathError(f"family: expected one of {', '.join(FAMILIES)}, got {family!r}")
    if not 16 <= size <= 4096:
        raise TranspathError(f"size: must be in 16..4096, got {size}")
    if split not in SPLIT_STREAMS:
        raise TranspathError(f"split: expected one of {', '.join(SPLIT_STREAMS)}, got {split!r}")
    key = zlib.crc32(family.encode())
    rng = np.random.default_rng([seed, SPLIT_STREAMS[split], key, size, index])
    return np.ascontiguousarray(FAMILIES[family](rng, size), dtype=bool)

