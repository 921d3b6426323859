"""Read a built TMP dataset: :func:`open_dataset` (tasks) and :class:`TorchTaskDataset`.

Grids are (64, 64) ``bool`` with True = blocked; cells are (row, col). The
stored PPM target is read from the sparse arrays; h* and cf are computed on the
fly (one 8-connected Dijkstra from the goal, about half a millisecond).
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any, overload

import numpy as np

from transpath.data import groundtruth as G
from transpath.data.build import FORMAT_VERSION, MANIFEST, SPLITS, TASK_DTYPE
from transpath.data.tmp import N_VARIANTS
from transpath.errors import TranspathError
from transpath.grid import octile_map
from transpath.search import fields as F

#: The heads (target channels) of each mode; the same table as transpath.nn.model.MODE_HEADS
#: (a test asserts they agree).
MODE_HEADS: dict[str, tuple[str, ...]] = {
    "ppm": ("ppm",), "cf": ("cf",), "h": ("h",), "field": ("cf", "h"), "cost": ("cost",),
}
MODES = tuple(MODE_HEADS)
#: What :class:`TorchTaskDataset` returns as ``y``: the heads' targets, or the search
#: targets of training through differentiable A* (see there).
TARGETS = ("heads", "path")
_FILES = ("maps", "tasks", "ppm_index", "ppm_value", "variants", "base_sources")


def read_manifest(folder: Path | str) -> dict[str, Any]:
    """The manifest of a complete dataset folder; raises ``TranspathError`` otherwise."""
    d = Path(folder)
    if d.is_file():
        raise TranspathError(f"{d}: is a file, not a dataset folder (a folder built by "
                             "`transpath data build`)")
    if not d.is_dir():
        raise TranspathError(f"{d}: no such dataset folder (build one with `transpath data build`)")
    p = d / MANIFEST
    if not p.is_file():
        partial = " (an unfinished build: rerun the same `transpath data build` to finish it)" \
            if (d / ".parts").exists() else ""
        raise TranspathError(f"{d}: not a complete dataset, {MANIFEST} is missing{partial}")
    try:
        man = json.loads(p.read_text())
    except ValueError as e:
        raise TranspathError(f"{p}: unreadable manifest ({e})") from None
    if man.get("format") != "transpath-tmp-dataset":
        raise TranspathError(f"{p}: not a transpath dataset manifest")
    if man.get("format_version") != FORMAT_VERSION:
        raise TranspathError(f"{p}: dataset format version {man.get('format_version')}, "
                             f"this transpath reads version {FORMAT_VERSION}; rebuild it")
    for rel, info in man["files"].items():
        f = d / rel
        if not f.is_file() or f.stat().st_size != info["bytes"]:
            raise TranspathError(f"{f}: missing or of the wrong size (manifest says {info['bytes']} bytes)")
    return man


def manifest_sha256(folder: Path | str) -> str:
    """sha256 of the dataset's manifest.json (identifies the data; it lists every file's hash)."""
    import hashlib

    return hashlib.sha256((Path(folder) / MANIFEST).read_bytes()).hexdigest()


@dataclass(frozen=True, eq=False)
class Task:
    """One task. ``grid`` (64, 64) bool True = blocked; ``start``/``goal`` (row, col).

    ``hstar`` (float64, inf on blocked/unreachable), ``cf`` and ``ppm`` (float32,
    [0, 1]) are (H, W) maps computed on first access; ``ppm`` is the stored training
    target (values >= 0.95, 1 on the Theta* path, else 0).
    """

    grid: np.ndarray
    start: tuple[int, int]
    goal: tuple[int, int]
    optimal_cost: float
    hardness: float
    theta_cost: float
    map_index: int
    corner_cutting: bool
    _ppm_index: np.ndarray
    _ppm_value: np.ndarray

    @cached_property
    def hstar(self) -> np.ndarray:
        h, w = self.grid.shape
        g = self.goal[0] * w + self.goal[1]
        return F.distance_field(G.flat_grid(self.grid), h, w, g, self.corner_cutting).reshape(h, w)

    @cached_property
    def cf(self) -> np.ndarray:
        h, w = self.grid.shape
        return G.cf_flat(self.hstar.reshape(-1), h, w, self.goal[0] * w + self.goal[1]).reshape(h, w)

    @cached_property
    def ppm(self) -> np.ndarray:
        out = np.zeros(self.grid.size, dtype=np.float32)
        out[self._ppm_index.astype(np.int64)] = self._ppm_value
        return out.reshape(self.grid.shape)


class TaskDataset(Sequence[Task]):
    """The tasks of one split of a dataset folder (memory-mapped; see :func:`open_dataset`)."""

    def __init__(self, folder: Path | str, split: str):
        if split not in SPLITS:
            raise TranspathError(f"split: expected one of {', '.join(SPLITS)}, got {split!r}")
        self.folder = Path(folder)
        self.split = split
        self.manifest = read_manifest(self.folder)
        self.config = self.manifest["config"]
        self.corner_cutting = bool(self.config["corner_cutting"])
        self.tasks_per_map = int(self.config["tasks_per_map"])
        d = self.folder / split
        arr = {n: np.load(d / f"{n}.npy", mmap_mode="r", allow_pickle=False) for n in _FILES}
        if arr["tasks"].dtype != TASK_DTYPE:
            raise TranspathError(f"{d / 'tasks.npy'}: unexpected dtype {arr['tasks'].dtype}")
        self.maps: np.ndarray = arr["maps"]
        self.tasks: np.ndarray = arr["tasks"]
        self.ppm_index: np.ndarray = arr["ppm_index"]
        self.ppm_value: np.ndarray = arr["ppm_value"]
        self.variants: np.ndarray = arr["variants"]
        self.base_sources: np.ndarray = arr["base_sources"]

    def __len__(self) -> int:
        return len(self.tasks)

    @overload
    def __getitem__(self, i: int) -> Task: ...
    @overload
    def __getitem__(self, i: slice) -> list[Task]: ...

    def __getitem__(self, i):
        if isinstance(i, slice):
            return [self[j] for j in range(*i.indices(len(self)))]
        n = len(self.tasks)
        i = int(i)
        if i < -n or i >= n:
            raise IndexError(f"task index {i} out of range for {n} tasks")
        t = self.tasks[i % n]
        off, cnt = int(t["ppm_offset"]), int(t["ppm_count"])
        return Task(
            grid=np.array(self.maps[int(t["map"])]),
            start=(int(t["start"][0]), int(t["start"][1])),
            goal=(int(t["goal"][0]), int(t["goal"][1])),
            optimal_cost=float(t["optimal_cost"]),
            hardness=float(t["hardness"]),
            theta_cost=float(t["theta_cost"]),
            map_index=int(t["map"]),
            corner_cutting=self.corner_cutting,
            _ppm_index=np.array(self.ppm_index[off:off + cnt]),
            _ppm_value=np.array(self.ppm_value[off:off + cnt]),
        )

    def base_map_of(self, i: int) -> int:
        """Index of the base map task ``i`` was drawn on."""
        return int(self.tasks[i]["map"]) // N_VARIANTS


def open_dataset(folder: Path | str, split: str = "train") -> TaskDataset:
    """Open split ``train``/``val``/``test`` of a built dataset as a sequence of :class:`Task`.

    Refuses (``TranspathError``) a folder without a complete manifest, e.g. a killed build.
    """
    return TaskDataset(folder, split)


class TorchTaskDataset:
    """A ``torch.utils.data.Dataset`` of (x, y) training pairs, worker-safe.

    ``x`` float32 (2, H, W): channel 0 = 1.0 where blocked; channel 1 = 1.0 at start
    and goal (modes with a start: ``ppm``, ``cost``) or at the goal only (``cf``,
    ``h``, ``field``). ``y``
    float32 (1, H, W): the PPM target (values >= 0.95, else 0), cf, or h*/h_scale(H, W)
    clipped to [0, 1] (1 on unreachable free cells, 0 on blocked ones); for ``field``
    (2, H, W): cf and the residual (h* - octile)/residual_scale(H, W) clipped to
    [0, 1] (1 on unreachable free cells, 0 on blocked ones), see :mod:`transpath.nn.model`.
    ``source`` is a dataset folder or an open :class:`TaskDataset`; memory maps are
    (re)opened lazily in each worker process. ``min_hardness`` keeps only tasks
    with hardness >= it. ``ppm_floor`` (in [0.95, 1)) rescales the stored PPM values
    ``v`` in [0.95, 1] to ``max(0, (v - ppm_floor) / (1 - ppm_floor))``: the same
    order of cells (the search sees the same ranking in the ground truth), but a
    sharper ridge to learn (the cells on an optimal path at 1, the band around it
    falling to 0 at its edge).

    ``target='path'`` (training through differentiable A*, :mod:`transpath.nn.neural_astar`)
    makes ``y`` float32 (3, H, W) for any mode: an optimal 8-connected path's cells (1.0,
    start and goal included; one optimal path, read off h* from the start), the start
    (one-hot) and the goal (one-hot). Mode ``cost`` (Neural A*'s cost map, no ground
    truth) needs it.
    """

    def __init__(self, source: Path | str | TaskDataset, split: str = "train", mode: str = "ppm",
                 *, min_hardness: float | None = None, ppm_floor: float | None = None,
                 target: str = "heads"):
        if target not in TARGETS:
            raise TranspathError(f"target: expected one of {TARGETS}, got {target!r}")
        if mode == "cost" and target != "path":
            raise TranspathError("mode 'cost' has no ground truth: use target='path' "
                                 "(training through differentiable A*)")
        self.target = target
        if ppm_floor is not None and not 0.0 <= float(ppm_floor) < 1.0:
            raise TranspathError(f"ppm_floor: expected a value in [0, 1), got {ppm_floor!r}")
        self.ppm_floor = None if ppm_floor is None else float(ppm_floor)
        if mode not in MODES:
            raise TranspathError(f"mode: expected one of {', '.join(MODES)}, got {mode!r}")
        ds = source if isinstance(source, TaskDataset) else open_dataset(source, split)
        self.folder = ds.folder
        self.split = ds.split
        self.mode = mode
        self.corner_cutting = ds.corner_cutting
        self.min_hardness = min_hardness
        if min_hardness is not None:
            self.indices = np.flatnonzero(np.asarray(ds.tasks["hardness"]) >= float(min_hardness))
        else:
            self.indices = None
        self._n = len(ds) if self.indices is None else len(self.indices)
        self._ds: TaskDataset | None = None
        self._pid = -1
        from transpath.grid import h_scale, residual_scale

        h, w = ds.maps.shape[1:]
        #: (H, W) of every map (batches never mix sizes: transpath.train.data.size_groups)
        self.map_shape = (int(h), int(w))
        self._scale = float(h_scale(int(h), int(w)))
        self._rscale = float(residual_scale(int(h), int(w)))

    def __len__(self) -> int:
        return self._n

    def __getstate__(self) -> dict:
        st = self.__dict__.copy()
        st["_ds"] = None  # memmaps are reopened in the worker
        st["_pid"] = -1
        return st

    def _dataset(self) -> TaskDataset:
        if self._ds is None or self._pid != os.getpid():
            self._ds = TaskDataset(self.folder, self.split)
            self._pid = os.getpid()
        return self._ds

    def arrays(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        """(x, y) of sample ``i`` as numpy float32 arrays."""
        if not -self._n <= i < self._n:
            raise IndexError(f"sample index {i} out of range for {self._n} samples")
        i %= self._n
        ds = self._dataset()
        ti = int(self.indices[i]) if self.indices is not None else i
        t = ds.tasks[ti]
        grid = ds.maps[int(t["map"])]
        h, w = grid.shape
        x = np.zeros((2, h, w), dtype=np.float32)
        x[0] = grid
        gr, gc = int(t["goal"][0]), int(t["goal"][1])
        x[1, gr, gc] = 1.0
        names = MODE_HEADS[self.mode]
        if self.target == "path":
            return self._path_arrays(x, grid, t)
        residual = "h" in names and self.mode != "h"  # the h head of a two-head network
        y = np.zeros((len(names), h, w), dtype=np.float32)
        if "ppm" in names:
            x[1, int(t["start"][0]), int(t["start"][1])] = 1.0
            off, cnt = int(t["ppm_offset"]), int(t["ppm_count"])
            v = np.asarray(ds.ppm_value[off:off + cnt], dtype=np.float32)
            if self.ppm_floor is not None:
                v = np.clip((v - self.ppm_floor) / (1.0 - self.ppm_floor), 0.0, 1.0)
            y[names.index("ppm")].reshape(-1)[ds.ppm_index[off:off + cnt].astype(np.int64)] = v
        if "cf" in names or "h" in names:
            flat = np.ascontiguousarray(grid, dtype=bool).reshape(-1)
            dist = F.distance_field(flat, h, w, gr * w + gc, self.corner_cutting)
            if "cf" in names:
                y[names.index("cf")] = G.cf_flat(dist, h, w, gr * w + gc).reshape(h, w)
            if "h" in names:
                base = octile_map((h, w), (gr, gc)).reshape(-1) if residual else 0.0
                scale = self._rscale if residual else self._scale
                v = np.where(np.isfinite(dist), (dist - base) / scale, 1.0)
                v[flat.astype(bool)] = 0.0
                y[names.index("h")] = np.clip(v, 0.0, 1.0).reshape(h, w)
        return x, y

    def _path_arrays(self, x: np.ndarray, grid: np.ndarray, t: Any
                     ) -> tuple[np.ndarray, np.ndarray]:
        from transpath.search import path_from_distances

        h, w = grid.shape
        (sr, sc), (gr, gc) = (int(v) for v in t["start"]), (int(v) for v in t["goal"])
        if "cost" in MODE_HEADS[self.mode] or "ppm" in MODE_HEADS[self.mode]:
            x[1, sr, sc] = 1.0
        flat = np.ascontiguousarray(grid, dtype=bool).reshape(-1)
        dist = F.distance_field(flat, h, w, gr * w + gc, self.corner_cutting).reshape(h, w)
        cells = path_from_distances(grid.astype(bool), dist, (gr, gc), (sr, sc),
                                    self.corner_cutting)
        y = np.zeros((3, h, w), dtype=np.float32)
        y[0, cells[:, 0], cells[:, 1]] = 1.0
        y[1, sr, sc] = 1.0
        y[2, gr, gc] = 1.0
        return x, y

    def __getitem__(self, i: int):
        import torch

        x, y = self.arrays(int(i))
        return torch.from_numpy(x), torch.from_numpy(y)


def dataset_stats(folder: Path | str) -> dict:
    """Counts and distributions of a built dataset, per split (``transpath data stats``
    prints them): base maps, maps, tasks, hardness (array) and the share >= 1.05, optimal
    costs and PPM cell counts (arrays), obstacle density."""
    man = read_manifest(folder)
    out = {"config": man["config"], "splits": {}}
    for split in ("train", "val", "test"):
        ds = open_dataset(folder, split)
        t = ds.tasks
        hard = np.asarray(t["hardness"])
        out["splits"][split] = {
            "base_maps": int(len(ds.base_sources)),
            "maps": int(len(ds.maps)),
            "tasks": int(len(t)),
            "hardness": hard,
            "share_hard": float((hard >= 1.05).mean()) if len(hard) else 0.0,
            "optimal_cost": np.asarray(t["optimal_cost"]),
            "ppm_cells": np.asarray(t["ppm_count"]).astype(np.float64),
            "obstacle_density": float(np.asarray(ds.maps).mean()),
        }
    return out
