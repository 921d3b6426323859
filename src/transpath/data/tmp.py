"""TMP maps: 64x64 grids tiled from four 32x32 maps, and their x16 augmentation.

Arrays are ``bool`` with True = blocked, indexed (row, col). Quadrant order is
0 = top-left, 1 = top-right, 2 = bottom-left, 3 = bottom-right.

A *transform* is one of the 8 symmetries of the square (dihedral group),
numbered ``t = 4 * flip + rot``: rotate by ``rot`` quarter turns
(``np.rot90(a, rot)``), then mirror left-right if ``flip``. A variant of a base
map applies one transform to each quadrant independently; variant 0 is the base
map itself.
"""

from __future__ import annotations

import numpy as np

from transpath.errors import TranspathError

#: Number of augmented variants per base map.
N_VARIANTS = 16


def transform(a: np.ndarray, t: int) -> np.ndarray:
    """Apply dihedral transform ``t`` (0..7, see module docstring) to a square array."""
    if not 0 <= t < 8:
        raise TranspathError(f"transform: expected 0..7, got {t}")
    out = np.rot90(a, t % 4)
    if t >= 4:
        out = out[:, ::-1]
    return np.ascontiguousarray(out)


def tile(quadrants: np.ndarray) -> np.ndarray:
    """Tile four (S, S) maps into one (2S, 2S) map (order TL, TR, BL, BR)."""
    q = np.asarray(quadrants)
    if q.ndim != 3 or q.shape[0] != 4 or q.shape[1] != q.shape[2]:
        raise TranspathError(f"quadrants: expected shape (4, S, S), got {q.shape}")
    top = np.concatenate([q[0], q[1]], axis=1)
    bottom = np.concatenate([q[2], q[3]], axis=1)
    return np.ascontiguousarray(np.concatenate([top, bottom], axis=0))


def variant_transforms(quadrants: np.ndarray, rng: np.random.Generator,
                       n: int = N_VARIANTS) -> np.ndarray:
    """Choose ``n`` per-quadrant transform combinations giving distinct maps.

    Returns int8 (n, 4): row ``v`` holds the transform of each quadrant in variant
    ``v``; row 0 is the identity. The 4095 other combinations are visited in an
    order drawn from ``rng`` and kept when they give a map not seen yet; if the
    quadrants are so symmetric that fewer than ``n`` distinct maps exist, the
    remaining rows repeat earlier combinations (deterministically).
    """
    q = np.asarray(quadrants, dtype=bool)
    images = [[transform(q[i], t).tobytes() for t in range(8)] for i in range(4)]
    combos = rng.permutation(np.arange(1, 8 ** 4))
    chosen = [(0, 0, 0, 0)]
    seen = {b"".join(images[i][0] for i in range(4))}
    for code in combos:
        if len(chosen) == n:
            break
        ts = (int(code) // 512 % 8, int(code) // 64 % 8, int(code) // 8 % 8, int(code) % 8)
        key = b"".join(images[i][ts[i]] for i in range(4))
        if key in seen:
            continue
        seen.add(key)
        chosen.append(ts)
    i = 0
    while len(chosen) < n:  # degenerate, fully symmetric quadrants
        chosen.append(chosen[i])
        i += 1
    return np.array(chosen, dtype=np.int8)


def make_variant(quadrants: np.ndarray, transforms: np.ndarray) -> np.ndarray:
    """The (2S, 2S) map whose quadrant ``i`` is ``transform(quadrants[i], transforms[i])``."""
    return tile(np.stack([transform(quadrants[i], int(transforms[i])) for i in range(4)]))
