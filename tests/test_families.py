"""Procedural map families, the families / maps dataset sources and the suite benchmark."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from scipy import ndimage

from transpath.data.build import BuildConfig, build_dataset
from transpath.data.dataset import open_dataset
from transpath.data.families import (
    FAMILIES,
    HELDOUT_FAMILIES,
    TRAIN_FAMILIES,
    family_map,
)
from transpath.data.tmp import transform
from transpath.data.usermaps import expand_map_args, user_map_split
from transpath.errors import TranspathError
from transpath.io import write_map


def _largest_free(g: np.ndarray) -> int:
    lab, n = ndimage.label(~g, structure=np.ones((3, 3), dtype=bool))
    return int(np.bincount(lab.ravel())[1:].max()) if n else 0


@pytest.mark.parametrize("family", list(FAMILIES))
@pytest.mark.parametrize("size", [64, 128])
def test_family_maps_are_deterministic_plannable_and_varied(family: str, size: int) -> None:
    maps = [family_map(family, size, 0, i) for i in range(4)]
    for i, g in enumerate(maps):
        assert g.shape == (size, size) and g.dtype == bool
        assert np.array_equal(g, family_map(family, size, 0, i))  # deterministic
        assert 0.0 < g.mean() < 0.7, (family, size, i, g.mean())
        assert _largest_free(g) >= size * size // 8  # room for hard tasks
    assert len({g.tobytes() for g in maps}) == 4  # varied
    # the benchmark stream never equals the training stream
    assert not np.array_equal(family_map(family, size, 0, 0, "train"), maps[0])


def test_maze_corridor_widths_span_1_to_8() -> None:
    widths = set()
    for i in range(60):
        g = family_map("maze", 64, 1, i)
        free_rows = (~g).astype(int)
        # the narrowest run of free cells along a row is the corridor width
        runs = []
        for row in free_rows:
            d = np.diff(np.concatenate([[0], row, [0]]))
            runs += list(np.flatnonzero(d == -1) - np.flatnonzero(d == 1))
        widths.add(min(runs))
    assert 1 in widths and max(widths) >= 7


def test_family_sets_and_parse() -> None:
    assert not set(TRAIN_FAMILIES) & set(HELDOUT_FAMILIES)
    assert set(TRAIN_FAMILIES) | set(HELDOUT_FAMILIES) == set(FAMILIES)
    from transpath.evaluate.suite import parse_list

    assert parse_list(None, tuple(FAMILIES), TRAIN_FAMILIES, "--families") == TRAIN_FAMILIES
    assert parse_list("maze, rooms", tuple(FAMILIES), TRAIN_FAMILIES, "--families") == (
        "maze", "rooms")
    assert parse_list("all", tuple(FAMILIES), TRAIN_FAMILIES, "--families") == tuple(FAMILIES)
    assert parse_list("none", tuple(FAMILIES), TRAIN_FAMILIES, "--families") == ()
    with pytest.raises(TranspathError, match="unknown nope"):
        parse_list("maze,nope", tuple(FAMILIES), TRAIN_FAMILIES, "--families")
    with pytest.raises(TranspathError, match="family"):
        family_map("nope", 64, 0, 0)


def test_families_source_builds_whole_maps(tmp_path: Path) -> None:
    cfg = BuildConfig(source="families", base_maps=3, tasks_per_map=2,
                      classes=("maze", "rooms"))
    build_dataset(tmp_path / "fam", cfg, progress=False)
    ds = open_dataset(tmp_path / "fam", "train")
    maps = ds.maps
    base = family_map("maze", 64, 0, 0, "train")
    assert np.array_equal(maps[0], base)  # variant 0: the whole map itself
    for v in range(1, 8):  # variants 1-7: its symmetries, stored as -v
        assert np.array_equal(maps[v], transform(base, v))
        assert (ds.variants[0, v] == -v).all()
    t = ds[0]
    assert not t.grid[t.start] and not t.grid[t.goal] and np.isfinite(t.hstar[t.start])
    with pytest.raises(TranspathError, match="--classes"):
        BuildConfig(source="families", base_maps=3, classes=("warehouse",)).validate()


def test_maps_source_from_user_files(tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    folder = tmp_path / "maps"
    folder.mkdir()
    for i, shape in enumerate([(100, 150), (48, 40)]):  # one larger, one smaller than 64
        write_map(folder / f"m{i}.map", rng.random(shape) < 0.2)
    files = expand_map_args([str(folder)])
    assert [f.name for f in files] == ["m0.map", "m1.map"]
    maps, src = user_map_split(files, "train", 6, 0, "both")
    assert maps.shape == (6, 64, 64) and list(src) == [0, 1, 0, 1, 0, 1]
    again, _ = user_map_split(files, "train", 6, 0, "both")
    assert np.array_equal(maps, again)
    cfg = BuildConfig(source="maps", base_maps=3, tasks_per_map=2,
                      map_files=tuple(str(f) for f in files))
    manifest = build_dataset(tmp_path / "ds", cfg, progress=False)
    assert json.loads(manifest.read_text())["config"]["map_files"] == [str(f) for f in files]
    with pytest.raises(TranspathError, match="--maps"):
        expand_map_args([str(tmp_path / "missing.map")])
    with pytest.raises(TranspathError, match="--maps"):
        BuildConfig(source="maps", base_maps=3).validate()


def test_suite_tables_count_tasks_worse_than_astar(tmp_path: Path) -> None:
    from transpath.evaluate.suite import run_evaluation_suite

    # classic planners only: no network needed
    ev, files = run_evaluation_suite(
        tmp_path / "suite", families=("maze", "traps"), movingai=(), sizes=(32,),
        maps_per_family=2, tasks_per_map=3, planners=["astar", "wastar"], progress=False)
    summary = json.loads(files["summary.json"].read_text())
    assert set(summary) >= {"overall", "train-families", "heldout-families", "maze@32",
                            "traps@32"}
    worse = int((ev.expansions["wastar"] > ev.astar_expansions).sum())
    assert summary["overall"]["wastar"]["worse_than_astar"] == worse
    assert summary["overall"]["astar"]["worse_than_astar"] == 0
    table = files["table.md"].read_text()
    assert "### maze@32" in table and "worse than A* (tasks)" in table


def test_whole_map_sources_build_at_128(tmp_path: Path) -> None:
    cfg = BuildConfig(source="families", base_maps=3, tasks_per_map=2, classes=("maze",),
                      map_size=128)
    manifest = json.loads(build_dataset(tmp_path / "f128", cfg, progress=False).read_text())
    assert manifest["map_size"] == 128 and manifest["config"]["map_size"] == 128
    ds = open_dataset(tmp_path / "f128", "train")
    base = family_map("maze", 128, 0, 0, "train")
    assert ds.maps.shape[1:] == (128, 128) and np.array_equal(ds.maps[0], base)
    assert np.array_equal(ds.maps[3], transform(base, 3))
    for t in (ds[i] for i in range(len(ds))):  # the stored PPM lies on free cells of its map
        assert t.grid.shape == (128, 128) and not t.grid[t.start] and not t.grid[t.goal]
        assert np.isclose(t.hstar[t.start], t.optimal_cost)
        on = t.ppm > 0
        assert on[t.start] and on[t.goal] and not (on & t.grid).any()
    # a 64x64 build keeps its manifest as before (no map_size in the config)
    assert "map_size" not in BuildConfig(source="families").manifest_config()
    rng = np.random.default_rng(1)
    write_map(tmp_path / "big.map", rng.random((300, 200)) < 0.2)
    maps, _ = user_map_split([tmp_path / "big.map"], "train", 4, 0, "both", 128)
    assert maps.shape == (4, 128, 128)
    for bad, match in ((BuildConfig(source="mp", map_size=128), "--map-size: only"),
                       (BuildConfig(source="families", map_size=100), "--map-size")):
        with pytest.raises(TranspathError, match=match):
            bad.validate()
