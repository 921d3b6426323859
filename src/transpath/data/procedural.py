"""A procedural generator of MP-like 32x32 maps (no download needed).

Each of the eight MP classes (see :data:`transpath.data.mp.MP_CLASSES`) gets a
generator that draws the same structures as the real maps, with parameters
measured on the real MP train split (``benchmarks/procedural_vs_mp.py`` compares
them; ``docs/procedural.md`` has the numbers):

* ``alternating_gaps`` / ``shifting_gaps``: one 6-cell-thick vertical wall (columns
  13-18) with a single 3-row gap, near the top or bottom (alternating) or
  anywhere (shifting).
* ``gaps_and_forest``: two 5-cell-thick walls (columns 7-11 and 20-24), the left
  one with a gap near the top, the right one near the bottom, plus square
  "trees" (3-4 cells a side) anywhere, which may narrow or close a gap.
* ``forest``: two fixed bars and four clusters of trees around fixed centres.
* ``bugtrap_forest``: one tall U-shaped trap open to the left, plus trees.
* ``single_bugtrap``: one 12-14 cell U trap on a coarse lattice, open to the
  left or the bottom.
* ``multiple_bugtraps``: a left trap, a tall "]"-shaped middle trap and a right
  trap, openings drawn at random.
* ``mazes``: two 1-cell vertical walls (columns 10 and 21), each with one door,
  and horizontal wings next to the doors that turn the map into a winding
  corridor with dead-end pockets.

Arrays are ``bool`` indexed ``(map, row, col)``, ``True`` = blocked, exactly as
:func:`transpath.data.mp.load_mp` returns the real maps. Generation is
deterministic per ``(class, seed)`` (numpy ``default_rng`` seeded with the seed
and a fixed per-class key) and the first ``k`` maps do not depend on ``n``.
"""

from __future__ import annotations

import zlib
from collections.abc import Callable, Sequence

import numpy as np

from transpath.data.mp import MP_CLASSES, MP_SIZE
from transpath.errors import TranspathError

S = MP_SIZE  # 32
Rng = np.random.Generator

#: Stream index of each split, so that the splits draw from independent streams.
SPLIT_STREAMS: dict[str, int] = {"train": 1, "val": 2, "test": 3}


def _class_key(cls: str) -> int:
    """A stable integer per class name (part of the random seed)."""
    return zlib.crc32(cls.encode("ascii"))


# --- drawing primitives (clip to the 32x32 map) ----------------------------------


def _fill(g: np.ndarray, r0: int, r1: int, c0: int, c1: int) -> None:
    """Block rows [r0, r1) x cols [c0, c1), clipped to the map."""
    r0, r1 = max(r0, 0), min(r1, S)
    c0, c1 = max(c0, 0), min(c1, S)
    if r0 < r1 and c0 < c1:
        g[r0:r1, c0:c1] = True


def _pick(rng: Rng, cum: np.ndarray) -> int:
    """Index drawn with cumulative probabilities ``cum`` (faster than ``rng.choice``)."""
    return min(int(np.searchsorted(cum, rng.random() * cum[-1], side="right")), len(cum) - 1)


def _thick(rng: Rng, p2: float) -> int:
    """Wall thickness: 2 with probability ``p2``, else 1."""
    return 2 if rng.random() < p2 else 1


def _trap(g: np.ndarray, r0: int, c0: int, h: int, w: int, open_side: str,
          t: Sequence[int]) -> None:
    """Draw a U-shaped trap: the outline of box (r0, c0, h, w) minus ``open_side``.

    ``t`` = thickness of the top, bottom, left and right walls.
    """
    tt, tb, tl, tr = t
    if open_side != "top":
        _fill(g, r0, r0 + tt, c0, c0 + w)
    if open_side != "bottom":
        _fill(g, r0 + h - tb, r0 + h, c0, c0 + w)
    if open_side != "left":
        _fill(g, r0, r0 + h, c0, c0 + tl)
    if open_side != "right":
        _fill(g, r0, r0 + h, c0 + w - tr, c0 + w)


def _tree(g: np.ndarray, rng: Rng, r: int, c: int) -> None:
    """A square-ish tree of 3-4 x 3-4 cells with top-left (r, c)."""
    h, w = rng.integers(3, 5, size=2)
    _fill(g, r, r + int(h), c, c + int(w))


def _gap_width(rng: Rng) -> int:
    """Gap height in the walls of ``gaps_and_forest``: 3 rows, sometimes 4."""
    return 4 if rng.random() < 0.045 else 3


# Gap rows of the single-wall gap classes: start row, and the starts where the real
# maps (rasterised from finer positions) sometimes show a 4-row gap instead of 3.
_SHIFT_STARTS = np.arange(2, 28)
_ALT_STARTS = np.r_[np.arange(2, 9), np.arange(21, 28)]
_ALT_CUM = np.cumsum(np.r_[np.full(7, 0.29 / 7), np.full(7, 0.71 / 7)])
_WIDE_STARTS = frozenset((3, 7, 10, 14, 18, 21, 25))


def _wall_with_gap(rng: Rng, start: int) -> np.ndarray:
    g = np.zeros((S, S), dtype=bool)
    g[:, 13:19] = True
    w = 4 if start in _WIDE_STARTS and rng.random() < 0.17 else 3
    g[start:start + w, 13:19] = False
    return g


def _gen_alternating_gaps(rng: Rng) -> np.ndarray:
    return _wall_with_gap(rng, int(_ALT_STARTS[_pick(rng, _ALT_CUM)]))


def _gen_shifting_gaps(rng: Rng) -> np.ndarray:
    return _wall_with_gap(rng, int(_SHIFT_STARTS[rng.integers(len(_SHIFT_STARTS))]))


def _gen_gaps_and_forest(rng: Rng) -> np.ndarray:
    g = np.zeros((S, S), dtype=bool)
    g[:, 7:12] = True
    g[:, 20:25] = True
    s = int(rng.integers(2, 9))
    g[s:s + _gap_width(rng), 7:12] = False
    s = int(rng.integers(21, 28))
    g[s:s + _gap_width(rng), 20:25] = False
    for _ in range(int(rng.integers(7, 12))):
        _tree(g, rng, int(rng.integers(-1, S - 2)), int(rng.integers(-1, S - 2)))
    return g


_FOREST_CENTRES = ((9, 23), (15, 4), (15, 28), (21, 10))


def _gen_forest(rng: Rng) -> np.ndarray:
    g = np.zeros((S, S), dtype=bool)
    g[6:8, 0:11] = True
    g[22:24, 21:32] = True
    for r, c in _FOREST_CENTRES:
        for _ in range(int(rng.integers(3, 5))):
            dr, dc = rng.normal(0.0, 2.0, size=2)
            _tree(g, rng, int(round(r + dr)) - 2, int(round(c + dc)) - 2)
    return g


def _gen_bugtrap_forest(rng: Rng) -> np.ndarray:
    g = np.zeros((S, S), dtype=bool)
    top = int(rng.integers(-2, 17))
    _fill(g, top, top + 2, 10, 22)            # top wall
    _fill(g, top + 18, top + 20, 10, 22)      # bottom wall
    _fill(g, top, top + 20, 20, 22)           # right wall; open to the left
    n = int(rng.integers(4, 14))
    placed = 0
    for _ in range(4 * n):
        if placed == n:
            break
        r, c = int(rng.integers(2, 28)), int(rng.integers(2, 28))
        # keep the trap's inside around the map centre clear, as in the real maps
        if r + 4 > 12 and r < 18 and c + 4 > 11 and c < 20:
            continue
        _tree(g, rng, r, c)
        placed += 1
    return g


_SIDES = ("top", "bottom", "left", "right")
_SIDE_CUM = np.cumsum((0.1, 0.5, 0.1, 0.3))  # opening side of the multiple_bugtraps traps
_ROW_CUM = np.cumsum((0.11, 0.39, 0.39, 0.11))  # lattice row of the single trap


def _gen_single_bugtrap(rng: Rng) -> np.ndarray:
    g = np.zeros((S, S), dtype=bool)
    r0 = (0, 6, 12, 18)[_pick(rng, _ROW_CUM)]
    c0 = (0, 6, 12, 19)[int(rng.integers(4))]
    r0 = int(np.clip(r0 + rng.integers(-1, 2), 0, 18))
    c0 = int(np.clip(c0 + rng.integers(-1, 2), 0, 19))
    h, w = int(rng.integers(12, 15)), int(rng.integers(12, 14))
    side = "left" if rng.random() < 0.5 else "bottom"
    _trap(g, r0, c0, h, w, side, [_thick(rng, 0.8) for _ in range(4)])
    return g


def _gen_multiple_bugtraps(rng: Rng) -> np.ndarray:
    g = np.zeros((S, S), dtype=bool)
    # left trap
    _trap(g, int(rng.integers(3, 9)), int(rng.integers(0, 3)), int(rng.integers(12, 14)),
          int(rng.integers(10, 13)), _SIDES[_pick(rng, _SIDE_CUM)],
          [_thick(rng, 0.1) for _ in range(4)])
    # tall middle trap, "]"-shaped (open to the left)
    h = int(rng.integers(17, 20))
    _trap(g, int(rng.integers(0, S - h + 1)), 12, h, 8, "left",
          [_thick(rng, 0.1), _thick(rng, 0.1), 1, 1])
    # right trap
    _trap(g, int(rng.integers(3, 9)), int(rng.integers(19, 25)), int(rng.integers(12, 14)),
          int(rng.integers(8, 13)), _SIDES[_pick(rng, _SIDE_CUM)],
          [_thick(rng, 0.1) for _ in range(4)])
    return g


_DOOR_LEN = (1, 2, 3, 4)
_DOOR_CUM = np.cumsum((0.005, 0.15, 0.81, 0.035))


def _gen_mazes(rng: Rng) -> np.ndarray:
    g = np.zeros((S, S), dtype=bool)
    g[:, 10] = True
    g[:, 21] = True
    lower = rng.random() < 0.4  # right door lower than the left one (40% in MP)
    while True:
        s10, s21 = int(rng.integers(5, 30)), int(rng.integers(1, 25))
        if (s21 - s10 > 2) if lower else (s10 - s21 > 2):
            break
    e10 = s10 + _DOOR_LEN[_pick(rng, _DOOR_CUM)]
    e21 = s21 + _DOOR_LEN[_pick(rng, _DOOR_CUM)]
    g[s10:e10, 10] = False
    g[s21:e21, 21] = False
    t = [_thick(rng, 0.25) for _ in range(4)]
    if not lower:
        # right door higher: four short wings, each door has one above it on its
        # left and one below it on its right (middle wings stop short of the walls)
        _fill(g, s10 - t[0], s10, 0, 11)
        _fill(g, e10, e10 + t[1], 11, 21)
        _fill(g, s21 - t[2], s21, 11, 21)
        _fill(g, e21, e21 + t[3], 21, 32)
    else:
        # right door lower: one long wing above the left door, one below the right
        _fill(g, s10 - t[0], s10, 0, 22)
        _fill(g, e21, e21 + t[3], 10, 32)
    return g


_GENERATORS: dict[str, Callable[[Rng], np.ndarray]] = {
    "alternating_gaps": _gen_alternating_gaps,
    "bugtrap_forest": _gen_bugtrap_forest,
    "forest": _gen_forest,
    "gaps_and_forest": _gen_gaps_and_forest,
    "mazes": _gen_mazes,
    "multiple_bugtraps": _gen_multiple_bugtraps,
    "shifting_gaps": _gen_shifting_gaps,
    "single_bugtrap": _gen_single_bugtrap,
}
assert tuple(sorted(_GENERATORS)) == tuple(sorted(MP_CLASSES))


# --- public API --------------------------------------------------------------------


def _generate(cls: str, n: int, entropy: list[int]) -> np.ndarray:
    if cls not in _GENERATORS:
        raise TranspathError(f"unknown map class {cls!r}; expected one of {', '.join(MP_CLASSES)}")
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
        raise TranspathError(f"n: expected a non-negative integer, got {n!r}")
    rng = np.random.default_rng(entropy)
    gen = _GENERATORS[cls]
    out = np.empty((int(n), S, S), dtype=bool)
    for i in range(int(n)):
        out[i] = gen(rng)
    return out


def _check_seed(seed: int) -> int:
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise TranspathError(f"seed: expected a non-negative integer, got {seed!r}")
    return int(seed)


def generate_mp_like(cls: str, n: int, seed: int) -> np.ndarray:
    """``n`` procedural maps of MP class ``cls``: ``(n, 32, 32)`` bool, ``True`` = blocked.

    Indexed ``(map, row, col)``. Deterministic per ``(cls, seed)``; the first ``k``
    maps are the same for any ``n >= k``.
    """
    return _generate(cls, n, [_check_seed(seed), _class_key(cls)])


def generate_split(split: str, n_per_class: int, seed: int = 0,
                   classes: Sequence[str] | None = None) -> dict[str, np.ndarray]:
    """Procedural stand-in for :func:`transpath.data.mp.load_mp`: class -> ``(N, 32, 32)`` bool.

    ``True`` = blocked, indexed ``(map, row, col)``. ``split`` is ``train``, ``val``
    or ``test``; each split (and each class) draws from its own random stream, so
    the splits are independent draws (classes with few possible layouts, e.g. the
    gap classes, repeat layouts across splits, as the real MP data does).
    """
    if split not in SPLIT_STREAMS:
        raise TranspathError(f"split: expected one of train, val, test, got {split!r}")
    s = _check_seed(seed)
    return {
        cls: _generate(cls, n_per_class, [s, _class_key(cls), SPLIT_STREAMS[split]])
        for cls in (MP_CLASSES if classes is None else classes)
    }


__all__ = ["SPLIT_STREAMS", "generate_mp_like", "generate_split"]
