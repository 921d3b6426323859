"""Procedural 32x32 map classes beyond MP, for training models that generalise.

The MP classes (:mod:`transpath.data.procedural`) are gaps, forests, bug traps and
one maze layout. Users plan on rooms, mazes, caves, cities and clutter; these
generators draw such structures at the 32x32 quadrant scale of the TMP recipe, so
``transpath data build --source diverse`` tiles them into 64x64 maps exactly like
the MP maps (quadrant mixing and x16 symmetries included):

* ``rooms``: a grid of rooms (6-12 cells) with 1-cell walls, each wall segment
  pierced by a 1-3 cell door or removed;
* ``maze``: a perfect maze (depth-first backtracker) with corridors of width 1-3 and
  1-cell walls, a few extra openings;
* ``noise``: independent random obstacles at a density drawn from 10-35%;
* ``caves``: a cellular automaton (4-5 smoothing steps of the 5/4 rule) from 40-52%
  random fill;
* ``city``: rectangular buildings in a street grid of varying block and street size,
  with courtyards and missing blocks;
* ``shapes``: a few random rectangles, discs and bars of mixed sizes;
* ``lines`` (opt-in, not in the default set): thick line segments at any angle --
  staircase walls that a corner-cutting move cannot cross (4-connected) and, now and
  then, 1-cell diagonal chains that it can -- the structure of the built-in example's
  diagonal wall, which the axis-aligned classes never show.

:data:`DIVERSE_CLASSES` (the default of ``--source diverse``) is the set the shipped
weights were trained on; :data:`ALL_DIVERSE_CLASSES` adds the opt-in classes
(``transpath data build --source diverse --classes ...``).

Arrays are ``bool`` indexed ``(map, row, col)``, ``True`` = blocked. Generation is
deterministic per ``(class, seed, split)``.
"""

from __future__ import annotations

import zlib
from collections.abc import Callable, Sequence

import numpy as np

from transpath.errors import TranspathError

S = 32
Rng = np.random.Generator
SPLIT_STREAMS: dict[str, int] = {"train": 1, "val": 2, "test": 3}


def _rooms(rng: Rng) -> np.ndarray:
    g = np.zeros((S, S), dtype=bool)
    size = int(rng.integers(6, 13))
    off_r, off_c = (int(v) for v in rng.integers(0, size, size=2))
    rows = list(range(off_r, S, size))
    cols = list(range(off_c, S, size))
    for r in rows:
        g[r, :] = True
    for c in cols:
        g[:, c] = True
    # doors: every wall segment between two crossings gets a gap or disappears
    edges_r = [0, *rows, S]
    edges_c = [0, *cols, S]
    for r in rows:
        for c0, c1 in zip(edges_c[:-1], edges_c[1:], strict=True):
            _door(g, rng, r, c0, c1, horizontal=True)
    for c in cols:
        for r0, r1 in zip(edges_r[:-1], edges_r[1:], strict=True):
            _door(g, rng, c, r0, r1, horizontal=False)
    return g


def _door(g: np.ndarray, rng: Rng, line: int, a: int, b: int, horizontal: bool) -> None:
    lo, hi = a + 1, b  # cells strictly between the crossings
    if hi - lo < 1:
        return
    if rng.random() < 0.12:  # the wall segment is missing
        if horizontal:
            g[line, lo:hi] = False
        else:
            g[lo:hi, line] = False
        return
    if rng.random() < 0.15:  # no door in this segment
        return
    w = int(min(rng.integers(1, 4), hi - lo))
    p = int(rng.integers(lo, hi - w + 1))
    if horizontal:
        g[line, p:p + w] = False
    else:
        g[p:p + w, line] = False


def _maze(rng: Rng) -> np.ndarray:
    cw = int(rng.choice([1, 1, 2, 2, 3]))  # corridor width; walls are 1 cell
    pitch = cw + 1
    n = S // pitch
    g = np.ones((S, S), dtype=bool)
    seen = np.zeros((n, n), dtype=bool)
    stack = [(int(rng.integers(n)), int(rng.integers(n)))]
    seen[stack[0]] = True

    def carve(i: int, j: int) -> None:
        g[i * pitch:i * pitch + cw, j * pitch:j * pitch + cw] = False

    carve(*stack[0])
    while stack:
        i, j = stack[-1]
        nbrs = [(i + di, j + dj) for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1))
                if 0 <= i + di < n and 0 <= j + dj < n and not seen[i + di, j + dj]]
        if not nbrs:
            stack.pop()
            continue
        a, b = nbrs[int(rng.integers(len(nbrs)))]
        seen[a, b] = True
        carve(a, b)
        r0, r1 = min(i, a) * pitch, max(i, a) * pitch + cw
        c0, c1 = min(j, b) * pitch, max(j, b) * pitch + cw
        g[r0:r1, c0:c1] = False
        stack.append((a, b))
    # a few loops: knock out random wall cells between corridors
    for _ in range(int(rng.integers(0, 6))):
        r, c = (int(v) for v in rng.integers(0, S, size=2))
        g[r, c] = False
    # the maze rarely fills 32 exactly: open the leftover border rows/cols at random
    rest = S - n * pitch
    if rest > 0 and rng.random() < 0.5:
        g[S - rest:, :] = False
        g[:, S - rest:] = False
    return g


def _noise(rng: Rng) -> np.ndarray:
    return rng.random((S, S)) < rng.uniform(0.10, 0.35)


def _caves(rng: Rng) -> np.ndarray:
    g = rng.random((S, S)) < rng.uniform(0.40, 0.52)
    for _ in range(int(rng.integers(4, 6))):
        p = np.pad(g, 1, constant_values=True).astype(np.int8)
        n = sum(p[1 + dr:S + 1 + dr, 1 + dc:S + 1 + dc]
                for dr in (-1, 0, 1) for dc in (-1, 0, 1) if dr or dc)
        g = np.where(g, n >= 4, n >= 5)
    return g


def _city(rng: Rng) -> np.ndarray:
    g = np.zeros((S, S), dtype=bool)
    block = int(rng.integers(5, 12))
    street = int(rng.integers(1, 4))
    pitch = block + street
    r0, c0 = (int(v) for v in rng.integers(-block, 1, size=2))
    for r in range(r0, S, pitch):
        for c in range(c0, S, pitch):
            if rng.random() < 0.1:  # a square or park
                continue
            a, b = max(r, 0), max(c, 0)
            e, f = min(r + block, S), min(c + block, S)
            if a >= e or b >= f:
                continue
            g[a:e, b:f] = True
            if e - a >= 5 and f - b >= 5 and rng.random() < 0.3:  # a courtyard
                g[a + 2:e - 2, b + 2:f - 2] = False
            if rng.random() < 0.3:  # an alley through the block
                if rng.random() < 0.5:
                    k = int(rng.integers(a, e))
                    g[k, b:f] = False
                else:
                    k = int(rng.integers(b, f))
                    g[a:e, k] = False
    return g


def _shapes(rng: Rng) -> np.ndarray:
    g = np.zeros((S, S), dtype=bool)
    rr, cc = np.mgrid[0:S, 0:S]
    for _ in range(int(rng.integers(3, 10))):
        kind = rng.random()
        r, c = (int(v) for v in rng.integers(0, S, size=2))
        if kind < 0.4:
            h, w = (int(v) for v in rng.integers(2, 11, size=2))
            g[r:r + h, c:c + w] = True
        elif kind < 0.7:
            rad = rng.uniform(1.5, 6.0)
            g |= (rr - r) ** 2 + (cc - c) ** 2 <= rad ** 2
        else:  # a long thin bar
            length, t = int(rng.integers(8, 25)), int(rng.integers(1, 3))
            if rng.random() < 0.5:
                g[r:r + t, c:c + length] = True
            else:
                g[r:r + length, c:c + t] = True
    return g


def _segment(g: np.ndarray, r0: float, c0: float, r1: float, c1: float, solid: bool) -> None:
    """Block the cells of the segment (r0, c0)-(r1, c1): 4-connected when ``solid``
    (no diagonal step between two of its cells), else an 8-connected chain."""
    n = int(max(abs(r1 - r0), abs(c1 - c0))) + 1
    prev = None
    for k in range(n + 1):
        a = k / n
        r, c = int(round(r0 + a * (r1 - r0))), int(round(c0 + a * (c1 - c0)))
        if prev is not None and solid and r != prev[0] and c != prev[1]:
            rr, cc = prev[0], c  # fill the corner: the wall stays 4-connected
            if 0 <= rr < S and 0 <= cc < S:
                g[rr, cc] = True
        if 0 <= r < S and 0 <= c < S:
            g[r, c] = True
        prev = (r, c)


def _lines(rng: Rng) -> np.ndarray:
    g = np.zeros((S, S), dtype=bool)
    for _ in range(int(rng.integers(2, 7))):
        r0, c0 = rng.uniform(0, S, size=2)
        ang = rng.uniform(0, np.pi)
        length = rng.uniform(8, 30)
        r1, c1 = r0 + length * np.sin(ang), c0 + length * np.cos(ang)
        solid = rng.random() < 0.85
        _segment(g, r0, c0, r1, c1, solid)
        if solid and rng.random() < 0.4:  # a thicker wall: a parallel, touching segment
            _segment(g, r0 + 1, c0, r1 + 1, c1, True)
    return g


_GENERATORS: dict[str, Callable[[Rng], np.ndarray]] = {
    "caves": _caves,
    "city": _city,
    "maze": _maze,
    "noise": _noise,
    "rooms": _rooms,
    "shapes": _shapes,
}
#: Classes that a build includes only when asked (``--classes``).
OPT_IN_CLASSES: tuple[str, ...] = ("lines",)
_GENERATORS["lines"] = _lines
#: Every diverse class, in a fixed order.
ALL_DIVERSE_CLASSES: tuple[str, ...] = tuple(sorted(_GENERATORS))
#: The default diverse classes (what ``--source diverse`` builds), in a fixed order.
DIVERSE_CLASSES: tuple[str, ...] = tuple(c for c in ALL_DIVERSE_CLASSES
                                         if c not in OPT_IN_CLASSES)


def generate_diverse(cls: str, n: int, seed: int = 0, split: str = "train") -> np.ndarray:
    """``n`` maps of class ``cls``: ``(n, 32, 32)`` bool, ``True`` = blocked, (map, row, col)."""
    if cls not in _GENERATORS:
        raise TranspathError(f"unknown map class {cls!r}; expected one of "
                             f"{', '.join(ALL_DIVERSE_CLASSES)}")
    if split not in SPLIT_STREAMS:
        raise TranspathError(f"split: expected one of train, val, test, got {split!r}")
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
        raise TranspathError(f"n: expected a non-negative integer, got {n!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise TranspathError(f"seed: expected a non-negative integer, got {seed!r}")
    rng = np.random.default_rng([int(seed), zlib.crc32(cls.encode("ascii")),
                                 SPLIT_STREAMS[split]])
    out = np.empty((int(n), S, S), dtype=bool)
    for i in range(int(n)):
        out[i] = _GENERATORS[cls](rng)
    return out


def generate_diverse_split(split: str, n_per_class: int, seed: int = 0,
                           classes: Sequence[str] | None = None) -> dict[str, np.ndarray]:
    """Class -> ``(n_per_class, 32, 32)`` bool maps of one split (as ``load_mp`` gives)."""
    return {cls: generate_diverse(cls, n_per_class, seed, split)
            for cls in (DIVERSE_CLASSES if classes is None else classes)}


__all__ = ["ALL_DIVERSE_CLASSES", "DIVERSE_CLASSES", "OPT_IN_CLASSES", "generate_diverse",
           "generate_diverse_split"]
