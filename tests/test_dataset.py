"""Dataset readers: open_dataset refusal rules, Task maps, TorchTaskDataset."""

from __future__ import annotations

import pickle
import shutil
from pathlib import Path

import numpy as np
import pytest

from transpath.data import groundtruth as G
from transpath.data.build import BuildConfig, build_dataset
from transpath.data.dataset import TorchTaskDataset, manifest_sha256, open_dataset
from transpath.errors import TranspathError

CFG = BuildConfig(source="procedural", base_maps=3, tasks_per_map=2, seed=1)


@pytest.fixture(scope="session")
def ds_dir(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("dsr") / "d"
    build_dataset(out, CFG, progress=False)
    return out


def test_open_refuses_incomplete(ds_dir: Path, tmp_path: Path) -> None:
    with pytest.raises(TranspathError, match="no such dataset"):
        open_dataset(tmp_path / "missing")
    bad = tmp_path / "copy"
    shutil.copytree(ds_dir, bad)
    with pytest.raises(TranspathError, match="split"):
        open_dataset(bad, "dev")
    (bad / "test" / "tasks.npy").write_bytes(b"short")
    with pytest.raises(TranspathError, match="wrong size"):
        open_dataset(bad, "test")
    (bad / "manifest.json").unlink()
    with pytest.raises(TranspathError, match="manifest.json is missing"):
        open_dataset(bad, "test")


def test_task_maps(ds_dir: Path) -> None:
    ds = open_dataset(ds_dir, "train")
    assert len(ds) == 16 * 1 * 2 and len(ds[2:5]) == 3
    t = ds[-1]
    assert t.grid.dtype == bool and t.grid.shape == (64, 64)
    np.testing.assert_array_equal(t.hstar, G.hstar_map(t.grid, t.goal))
    np.testing.assert_array_equal(t.cf, G.cf_map(t.grid, t.goal))
    assert t.ppm[t.start] == 1.0 and t.ppm[t.goal] == 1.0
    with pytest.raises(IndexError):
        ds[len(ds)]
    assert len(manifest_sha256(ds_dir)) == 64


@pytest.mark.parametrize("mode", ["ppm", "cf", "h"])
def test_torch_samples(ds_dir: Path, mode: str) -> None:
    from transpath.nn.model import h_scale

    td = TorchTaskDataset(ds_dir, "val", mode)
    ds = open_dataset(ds_dir, "val")
    assert len(td) == len(ds)
    x, y = td[3]
    t = ds[3]
    assert x.shape == (2, 64, 64) and y.shape == (1, 64, 64)
    assert str(x.dtype) == str(y.dtype) == "torch.float32"
    x, y = x.numpy(), y.numpy()
    np.testing.assert_array_equal(x[0], t.grid.astype(np.float32))
    want = {t.goal} | ({t.start} if mode == "ppm" else set())
    assert {tuple(map(int, c)) for c in np.argwhere(x[1] == 1)} == want and x[1].sum() == len(want)
    if mode == "ppm":
        np.testing.assert_array_equal(y[0], t.ppm)
    elif mode == "cf":
        np.testing.assert_array_equal(y[0], t.cf)
    else:
        hs = t.hstar
        fin = np.isfinite(hs)
        np.testing.assert_allclose(y[0][fin], np.minimum(hs[fin] / h_scale(64, 64), 1), rtol=1e-6)
        assert np.all(y[0][t.grid] == 0) and np.all(y[0][~t.grid & ~fin] == 1)
    assert y.min() >= 0 and y.max() <= 1


def test_min_hardness_and_pickle(ds_dir: Path) -> None:
    td = TorchTaskDataset(ds_dir, "train", "ppm", min_hardness=1.05)
    hard = open_dataset(ds_dir, "train").tasks["hardness"]
    assert len(td) == int((hard >= 1.05).sum()) > 0
    td[0]
    clone = pickle.loads(pickle.dumps(td))
    assert clone._ds is None
    np.testing.assert_array_equal(clone[0][1].numpy(), td[0][1].numpy())
    with pytest.raises(IndexError):
        td[len(td)]
    with pytest.raises(TranspathError, match="mode"):
        TorchTaskDataset(ds_dir, "train", "x")


def test_dataloader_workers(ds_dir: Path) -> None:
    import torch

    td = TorchTaskDataset(open_dataset(ds_dir, "test"), "test", "cf")
    dl = torch.utils.data.DataLoader(td, batch_size=8, num_workers=2, shuffle=False)
    xs = torch.cat([x for x, _ in dl])
    assert xs.shape == (len(td), 2, 64, 64)
    assert torch.equal(xs[5], td[5][0])


def test_ppm_floor_sharpens_the_target_and_keeps_its_ranking(tiny_data):
    from transpath.data import TorchTaskDataset

    plain = TorchTaskDataset(tiny_data, "train", "ppm")
    sharp = TorchTaskDataset(tiny_data, "train", "ppm", ppm_floor=0.95)
    checked = sharper = 0
    for i in range(0, len(plain), 7):
        x0, y0 = plain.arrays(i)
        x1, y1 = sharp.arrays(i)
        assert np.array_equal(x0, x1)
        v0, v1 = y0[0], y1[0]
        assert np.allclose(v1, np.clip((v0 - 0.95) / 0.05, 0, 1) * (v0 > 0), atol=1e-5)
        on = v0 > 0
        order0 = np.argsort(v0[on], kind="stable")
        assert np.all(np.diff(v1[on][order0]) >= -1e-6)  # same ranking of the band's cells
        assert v1.max() == pytest.approx(1.0) and v1[on].mean() <= v0[on].mean()
        sharper += bool(v1[on].mean() < v0[on].mean() - 1e-3)
        checked += 1
    assert checked >= 3 and sharper >= 1
    with pytest.raises(TranspathError, match="ppm_floor"):
        TorchTaskDataset(tiny_data, "train", "ppm", ppm_floor=1.5)
