"""The procedural MP-like generator: determinism, shapes, connectivity, realism bands."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import ndimage

from conftest import require_shared
from transpath.data.mp import MP_CLASSES, load_mp
from transpath.data.procedural import generate_mp_like, generate_split
from transpath.errors import TranspathError

# Obstacle density (share of blocked cells) per class, mean and std over the 800
# train maps of the real MP data (measured with load_mp; checked below when the
# shared data is present). The procedural mean must lie within TOL of the real one.
REAL_DENSITY = {
    "alternating_gaps": (0.170, 0.001),
    "bugtrap_forest": (0.163, 0.031),
    "forest": (0.173, 0.015),
    "gaps_and_forest": (0.359, 0.025),
    "mazes": (0.107, 0.012),
    "multiple_bugtraps": (0.096, 0.018),
    "shifting_gaps": (0.170, 0.001),
    "single_bugtrap": (0.062, 0.007),
}
TOL = 0.015
# Smallest "largest 8-connected free component" over the real train maps is 209 cells
# (gaps_and_forest); every procedural map must keep a sizeable free area too.
MIN_LARGEST_FREE = 150

N = 200


@pytest.fixture(scope="module")
def split() -> dict[str, np.ndarray]:
    return generate_split("train", N, seed=0)


def test_shapes_dtype_and_classes(split: dict[str, np.ndarray]) -> None:
    assert tuple(split) == MP_CLASSES
    for arr in split.values():
        assert arr.shape == (N, 32, 32) and arr.dtype == np.bool_
        assert arr.flags.c_contiguous
    assert generate_mp_like("forest", 0, 1).shape == (0, 32, 32)
    assert list(generate_split("val", 3, 1, classes=["mazes"])) == ["mazes"]


@pytest.mark.parametrize("cls", MP_CLASSES)
def test_determinism(cls: str) -> None:
    a = generate_mp_like(cls, 12, seed=7)
    np.testing.assert_array_equal(a, generate_mp_like(cls, 12, seed=7))
    np.testing.assert_array_equal(a[:5], generate_mp_like(cls, 5, seed=7))  # prefix-stable
    assert not np.array_equal(a, generate_mp_like(cls, 12, seed=8))


def test_splits_and_classes_use_distinct_streams() -> None:
    tr, va, te = (generate_split(s, 20, seed=3, classes=["forest"])["forest"]
                  for s in ("train", "val", "test"))
    assert not np.array_equal(tr, va) and not np.array_equal(va, te)
    # forest maps have enough entropy that independent streams never repeat a map
    flat = {m.tobytes() for m in np.concatenate([tr, va, te])}
    assert len(flat) == 60
    np.testing.assert_array_equal(generate_split("val", 20, seed=3, classes=["forest"])["forest"],
                                  va)
    assert not np.array_equal(generate_mp_like("forest", 20, 3), tr)


@pytest.mark.parametrize("cls", MP_CLASSES)
def test_density_within_band_of_real(cls: str, split: dict[str, np.ndarray]) -> None:
    mean, _ = REAL_DENSITY[cls]
    d = split[cls].mean(axis=(1, 2))
    assert abs(d.mean() - mean) < TOL, f"{cls}: {d.mean():.3f} vs real {mean:.3f}"
    # the spread is similar too: not a single repeated layout, not wildly variable
    assert d.std() < 3 * REAL_DENSITY[cls][1] + 0.005


@pytest.mark.parametrize("cls", MP_CLASSES)
def test_free_connected_area(cls: str, split: dict[str, np.ndarray]) -> None:
    for grid in split[cls]:
        lab, n = ndimage.label(~grid, structure=np.ones((3, 3)))
        assert n >= 1
        assert np.bincount(lab.ravel())[1:].max() >= MIN_LARGEST_FREE


def test_structure_of_wall_classes(split: dict[str, np.ndarray]) -> None:
    for cls in ("alternating_gaps", "shifting_gaps"):
        for g in split[cls]:
            wall = g[:, 13:19]
            free_rows = np.flatnonzero(~wall.any(axis=1))
            assert wall[~np.isin(np.arange(32), free_rows)].all()
            assert len(free_rows) in (3, 4) and np.all(np.diff(free_rows) == 1)
            assert not g[:, :13].any() and not g[:, 19:].any()
            if cls == "alternating_gaps":  # gap near the top or the bottom
                assert free_rows[0] <= 8 or free_rows[0] >= 21
    for g in split["mazes"]:  # exactly one door in each of the two walls
        for col in (10, 21):
            v = np.r_[0, (~g[:, col]).astype(int), 0]
            assert np.count_nonzero(np.diff(v) == 1) == 1


def test_bad_arguments() -> None:
    with pytest.raises(TranspathError, match="unknown map class"):
        generate_mp_like("caves", 3, 0)
    with pytest.raises(TranspathError, match="split"):
        generate_split("training", 3, 0)
    with pytest.raises(TranspathError, match="seed"):
        generate_mp_like("forest", 3, -1)
    with pytest.raises(TranspathError, match="n:"):
        generate_mp_like("forest", -2, 0)


def test_real_density_constants_are_current() -> None:
    real = load_mp(require_shared("mp"), "train")
    for cls, (mean, std) in REAL_DENSITY.items():
        d = real[cls].mean(axis=(1, 2))
        assert abs(d.mean() - mean) < 0.001 and abs(d.std() - std) < 0.001, cls
