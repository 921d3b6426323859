"""Dataset builder: determinism, resume after a kill, split hygiene, augmentation, CLI."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from conftest import require_shared
from transpath.data import groundtruth as G
from transpath.data.build import BuildConfig, build_dataset, load_source_pool
from transpath.data.dataset import open_dataset
from transpath.data.tmp import N_VARIANTS, make_variant, transform, variant_transforms
from transpath.errors import TranspathError

SMALL = BuildConfig(source="procedural", base_maps=20, tasks_per_map=2, seed=3)


def _killed_after(out: Path, cfg: BuildConfig, chunks: int) -> str:
    """Python code for a subprocess whose build SIGKILLs itself after ``chunks`` chunks
    (fault injection lives here, through the build's on_chunk hook, not in the library)."""
    return ("import os, signal; from transpath.data.build import BuildConfig, build_dataset; "
            f"build_dataset({str(out)!r}, BuildConfig(**{cfg.__dict__!r}), progress=False, "
            f"on_chunk=lambda k: os.kill(os.getpid(), signal.SIGKILL) if k >= {chunks} else None)")


def _files(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes()
            for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.fixture(scope="session")
def small_build(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("ds") / "small"
    build_dataset(out, SMALL, workers=1, progress=False)
    return out


def test_deterministic_across_workers(small_build: Path, tmp_path: Path) -> None:
    other = tmp_path / "again"
    build_dataset(other, SMALL, workers=2, progress=False)
    assert _files(other) == _files(small_build)
    assert not (other / ".parts").exists()
    # a different seed changes the data
    third = tmp_path / "seed4"
    build_dataset(third, BuildConfig(**{**SMALL.__dict__, "seed": 4, "base_maps": 3}),
                  progress=False)
    assert np.any(open_dataset(third, "train").maps[:16] != open_dataset(small_build, "train").maps[:16])


def test_resume_after_kill(small_build: Path, tmp_path: Path) -> None:
    out = tmp_path / "killed"
    code = _killed_after(out, SMALL, 2)
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    proc = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True)
    assert proc.returncode == -9  # SIGKILL mid-build
    assert not (out / "manifest.json").exists()
    assert len(list((out / ".parts").glob("*.npz"))) == 2
    with pytest.raises(TranspathError, match="unfinished build"):
        open_dataset(out, "train")
    with pytest.raises(TranspathError, match="other settings"):
        build_dataset(out, BuildConfig(**{**SMALL.__dict__, "seed": 9}), progress=False)
    done = []
    build_dataset(out, SMALL, progress=False, on_chunk=done.append)
    assert len(done) == 2  # 4 chunks in all (train 2, val 1, test 1): only the missing 2 rebuilt
    assert _files(out) == _files(small_build)
    # a complete folder is not rebuilt; other settings are refused
    build_dataset(out, SMALL, progress=False, on_chunk=lambda k: pytest.fail("rebuilt"))
    with pytest.raises(TranspathError, match="other settings"):
        build_dataset(out, BuildConfig(**{**SMALL.__dict__, "tasks_per_map": 3}), progress=False)


def test_counts_and_manifest(small_build: Path) -> None:
    man = json.loads((small_build / "manifest.json").read_text())
    assert man["counts"]["train"] == {"base_maps": 16, "maps": 256, "tasks": 512}
    assert man["counts"]["val"]["base_maps"] == man["counts"]["test"]["base_maps"] == 2
    for rel, info in man["files"].items():
        assert (small_build / rel).stat().st_size == info["bytes"]
    assert set(man["source_checksums"]) == {f"procedural-{s}" for s in ("train", "val", "test")}


def test_maps_are_the_source_quadrants(small_build: Path) -> None:
    """Every stored map is its base map's variant, built from its own split's maps only.

    Split disjointness is checked by content: the quadrant content of a map of split s
    (read from the stored map itself, not from its recorded source id) must occur in
    s's source pool. Layouts that a generator draws in several splits (the gap classes
    have few) are allowed; content that exists only in another split's pool is not.
    """
    pools = {split: load_source_pool(SMALL, split, None) for split in ("train", "val", "test")}
    owners: dict[bytes, set[str]] = {}
    for split, (pool, _, _) in pools.items():
        for m in pool:
            owners.setdefault(m.tobytes(), set()).add(split)
    exclusive = 0
    for split in ("train", "val", "test"):
        ds = open_dataset(small_build, split)
        pool, ids, _ = pools[split]
        index = {(int(a), int(b)): k for k, (a, b) in enumerate(ids)}
        for b in range(len(ds.base_sources)):
            quads = np.stack([pool[index[tuple(int(x) for x in ds.base_sources[b, q])]]
                              for q in range(4)])
            variants = [ds.maps[b * N_VARIANTS + v] for v in range(N_VARIANTS)]
            assert len({v.tobytes() for v in variants}) == N_VARIANTS  # 16 distinct
            for v in range(N_VARIANTS):
                np.testing.assert_array_equal(variants[v], make_variant(quads, ds.variants[b, v]))
            base = ds.maps[b * N_VARIANTS]  # variant 0: the quadrants as drawn (transformed)
            for q, (r, c) in enumerate(((0, 0), (0, 32), (32, 0), (32, 32))):
                cell = base[r:r + 32, c:c + 32]
                # undo the quadrant's symmetry: try the 8 (one of them is the original)
                found = [owners.get(transform(cell, k).tobytes(), set()) for k in range(8)]
                splits = set().union(*found)
                assert split in splits, (split, b, q)
                exclusive += splits == {split}
        # tasks of a map belong to that map, and maps are grouped by base map
        assert np.array_equal(ds.tasks["map"], np.repeat(np.arange(len(ds.maps)), 2))
    assert exclusive > 0  # the check has teeth: many quadrants exist in one split only


def test_tasks_follow_the_rule(small_build: Path) -> None:
    ds = open_dataset(small_build, "val")
    for i in range(0, len(ds), 7):
        t = ds[i]
        assert not t.grid[t.start] and not t.grid[t.goal]
        hs = t.hstar
        assert t.optimal_cost == pytest.approx(hs[t.start])
        reach = np.isfinite(hs)
        reach[t.goal] = False
        farther = (hs[reach] > t.optimal_cost + 1e-9).sum()
        assert farther < np.ceil(reach.sum() / 3)
        gt = G.task_ground_truth(t.grid, t.start, t.goal, ppm_costs=SMALL.ppm_costs)
        np.testing.assert_allclose(t.ppm, gt.ppm, atol=1e-3)  # stored float16 target
        assert t.hardness == pytest.approx(gt.hardness)
        assert t.theta_cost == pytest.approx(gt.theta_cost)


def test_variant_transforms() -> None:
    rng = np.random.default_rng(0)
    q = rng.random((4, 8, 8)) < 0.3
    tr = variant_transforms(q, np.random.default_rng(1))
    assert tr.shape == (16, 4) and np.all(tr[0] == 0)
    assert len({make_variant(q, t).tobytes() for t in tr}) == 16
    assert np.array_equal(tr, variant_transforms(q, np.random.default_rng(1)))
    a = rng.random((5, 5)) < 0.5
    assert len({transform(a, t).tobytes() for t in range(8)}) == 8
    # fully symmetric quadrants: fewer distinct maps exist, rows repeat
    same = variant_transforms(np.zeros((4, 4, 4), bool), np.random.default_rng(0))
    assert same.shape == (16, 4)


def test_bad_arguments(tmp_path: Path) -> None:
    with pytest.raises(TranspathError, match="--base-maps"):
        build_dataset(tmp_path / "a", BuildConfig(source="procedural", base_maps=2))
    with pytest.raises(TranspathError, match="--source"):
        build_dataset(tmp_path / "a", BuildConfig(source="nope"))
    with pytest.raises(TranspathError, match="ppm_costs"):
        build_dataset(tmp_path / "a", BuildConfig(source="procedural", ppm_costs="x"))
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(TranspathError, match="not a folder"):
        build_dataset(f, SMALL)


def test_tiny_mp_build(tmp_path: Path) -> None:
    mp = require_shared("mp")
    from transpath.data.mp import MP_SHA256

    cfg = BuildConfig(source="mp", base_maps=3, tasks_per_map=1, corner_cutting=False)
    build_dataset(tmp_path / "mp", cfg, mp_dir=mp, progress=False)
    man = json.loads((tmp_path / "mp" / "manifest.json").read_text())
    assert man["source_checksums"] == MP_SHA256
    ds = open_dataset(tmp_path / "mp", "test")
    assert len(ds) == 16 and ds.maps.shape == (16, 64, 64)
    t = ds[5]
    assert t.corner_cutting is False
    gt = G.task_ground_truth(t.grid, t.start, t.goal, corner_cutting=False)
    assert t.optimal_cost == pytest.approx(gt.optimal_cost)


def test_cli_build_stats_show(tmp_path: Path) -> None:
    from typer.testing import CliRunner

    from transpath.cli import app

    runner = CliRunner()
    out = tmp_path / "cli"
    r = runner.invoke(app, ["data", "build", "--source", "procedural", "--base-maps", "3",
                            "--tasks-per-map", "1", "--out", str(out), "--no-progress"])
    assert r.exit_code == 0, r.output
    assert "test 16 maps / 16 tasks" in r.output
    r = runner.invoke(app, ["data", "stats", str(out)])
    assert r.exit_code == 0 and "hardness >= 1.05" in r.output and "PPM tunnel" in r.output
    png = tmp_path / "show.png"
    r = runner.invoke(app, ["data", "show", str(out), "-n", "2", "--out", str(png)])
    assert r.exit_code == 0, r.output
    assert png.read_bytes()[:4] == b"\x89PNG"
    # user errors: one line, exit 2, no traceback
    p = subprocess.run([sys.executable, "-m", "transpath.cli", "data", "stats", str(tmp_path / "none")],
                       capture_output=True, text=True)
    assert p.returncode == 2 and p.stderr.startswith("error:") and "Traceback" not in p.stderr


def test_failed_builds_leave_nothing_behind(tmp_path: Path) -> None:
    # missing MP files: refused before anything is written
    out = tmp_path / "mp_missing"
    with pytest.raises((TranspathError, FileNotFoundError)):
        build_dataset(out, BuildConfig(source="mp", base_maps=3), mp_dir=tmp_path / "nowhere",
                      progress=False)
    assert not out.exists()
    # absurd sizes: one clear line, nothing written
    for n in (100_000_000, 999999999999999999999):
        with pytest.raises(TranspathError, match="--base-maps"):
            build_dataset(out, BuildConfig(source="procedural", base_maps=n), progress=False)
        assert not out.exists()
    with pytest.raises(TranspathError, match="GiB of disk"):
        build_dataset(out, BuildConfig(source="procedural", base_maps=9_000_000), progress=False)
    assert not out.exists()


def test_a_build_that_never_wrote_a_chunk_does_not_block(tmp_path: Path) -> None:
    out = tmp_path / "b"
    (out / ".parts").mkdir(parents=True)
    (out / ".parts" / "config.json").write_text('{"source": "mp"}')  # debris of a failed start
    build_dataset(out, BuildConfig(source="procedural", base_maps=3, tasks_per_map=1),
                  progress=False)
    assert open_dataset(out, "test").config["source"] == "procedural"


def test_resume_key_holds_the_source_checksums(tmp_path: Path) -> None:
    out = tmp_path / "k"
    cfg = BuildConfig(source="procedural", base_maps=3, tasks_per_map=1)
    code = _killed_after(out, cfg, 1)
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    assert subprocess.run([sys.executable, "-c", code], env=env).returncode == -9
    key = json.loads((out / ".parts" / "config.json").read_text())
    assert set(key["source_checksums"]) == {"procedural-train", "procedural-val",
                                            "procedural-test"}
    key["source_checksums"]["procedural-train"] = "0" * 64  # as if other source files
    (out / ".parts" / "config.json").write_text(json.dumps(key, indent=2, sort_keys=True))
    with pytest.raises(TranspathError, match="source files"):
        build_dataset(out, cfg, progress=False)
