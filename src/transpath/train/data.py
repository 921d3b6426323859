"""Training, data order and loading: :class:`EpochSampler`, :class:`ResumableLoader`, :class:`TaskDataModule`."""

from __future__ import annotations

import contextlib
import os
from collections.abc import Callable, Iterator, Sequence
from itertools import pairwise
from pathlib import Path
from typing import Any

import lightning.pytorch as pl
import numpy as np
import torch
from torch.utils.data import DataLoader, Dataset, Sampler, Subset

from transpath.errors import TranspathError
from transpath.train.config import TrainConfig

# Data order


def mix_seed(*parts: int) -> int:
    """A 63-bit seed derived from integers (numpy SeedSequence)."""
    return int(np.random.SeedSequence([int(p) & 0xFFFFFFFFFFFF for p in parts])
               .generate_state(2, dtype=np.uint32).view(np.uint64)[0] >> np.uint64(1))


class EpochSampler(Sampler[int]):
    """Deterministic, resumable order of training items.

    Epoch ``e`` visits ``samples_per_epoch`` items (rounded down to whole batches
    over all ranks): chained permutations of ``range(n_items)`` drawn from
    ``(seed, e)``; rank ``r`` of ``world_size`` takes every ``world_size``-th item.

    ``groups``: contiguous item ranges ``(lo, hi)`` whose items share a map size (a
    :class:`~torch.utils.data.ConcatDataset` of 64x64 and 128x128 datasets). With two
    or more, every batch (of every rank) is drawn from one group: each group gets its
    share of the epoch's batches in proportion to its items (chained permutations of
    its items, cut into batches), and the batches are shuffled together. With one group
    or none the order is the plain chained permutation above.

    Resuming mid-epoch: ``position_fn()`` returns the number of optimiser steps done
    so far (Lightning's ``global_step``, restored from the checkpoint); the sampler
    skips the batches of the current epoch already trained on. The position is taken
    from the trainer rather than counted here because DataLoader workers and
    Lightning's prefetching draw indices ahead of the batches actually trained on.
    """

    def __init__(
        self,
        n_items: int,
        samples_per_epoch: int,
        batch_size: int,
        seed: int,
        rank: int = 0,
        world_size: int = 1,
        position_fn: Callable[[], int] | None = None,
        groups: Sequence[tuple[int, int]] | None = None,
    ):
        if n_items < 1:
            raise TranspathError("training split is empty")
        self.n_items = int(n_items)
        self.groups = [(int(lo), int(hi)) for lo, hi in groups or ()]
        if self.groups and (self.groups[0][0] != 0 or self.groups[-1][1] != self.n_items
                            or any(a[1] != b[0] for a, b in pairwise(self.groups))
                            or any(hi <= lo for lo, hi in self.groups)):
            raise TranspathError(f"sampler groups {self.groups}: not a partition of "
                                 f"range({self.n_items}) into non-empty ranges")
        self.batch_size = int(batch_size)
        self.seed = int(seed)
        self.rank, self.world_size = int(rank), int(world_size)
        self.batches_per_epoch = int(samples_per_epoch) // (self.batch_size * self.world_size)
        if self.batches_per_epoch < 1:
            raise TranspathError(
                f"samples per epoch ({samples_per_epoch}) is smaller than one batch "
                f"({self.batch_size} x {self.world_size} device(s)); lower --batch-size"
            )
        self.epoch = 0
        self.position_fn = position_fn

    @property
    def total_per_epoch(self) -> int:
        """Items per epoch over all ranks."""
        return self.batches_per_epoch * self.batch_size * self.world_size

    def set_epoch(self, epoch: int) -> None:
        """Select the epoch whose order the next ``iter()`` yields (called by Lightning)."""
        self.epoch = int(epoch)

    def epoch_order(self, epoch: int) -> np.ndarray:
        """All items of ``epoch`` (all ranks), int64 array of length ``total_per_epoch``."""
        rng = np.random.default_rng(mix_seed(self.seed, epoch, 0x5A3E))
        if len(self.groups) > 1:
            return self._grouped_order(rng)
        reps = -(-self.total_per_epoch // self.n_items)
        order = np.concatenate([rng.permutation(self.n_items) for _ in range(reps)])
        return order[: self.total_per_epoch]

    def _grouped_order(self, rng: np.random.Generator) -> np.ndarray:
        """The epoch's order when batches must not mix groups (see the class docstring)."""
        block = self.batch_size * self.world_size  # one batch of every rank
        sizes = np.array([hi - lo for lo, hi in self.groups], dtype=np.float64)
        share = self.batches_per_epoch * sizes / sizes.sum()
        counts = np.floor(share).astype(np.int64)
        left = self.batches_per_epoch - int(counts.sum())
        counts[np.argsort(counts - share, kind="stable")[:left]] += 1  # largest remainders
        blocks = []
        for (lo, hi), k in zip(self.groups, counts, strict=True):
            if k == 0:
                continue
            need = int(k) * block
            reps = -(-need // (hi - lo))
            items = lo + np.concatenate([rng.permutation(hi - lo) for _ in range(reps)])[:need]
            blocks.append(items.reshape(int(k), block))
        order = np.concatenate(blocks)
        return order[rng.permutation(len(order))].reshape(-1)

    def skip_batches(self) -> int:
        """Batches of the current epoch already trained on (0 unless resuming mid-epoch)."""
        if self.position_fn is None:
            return 0
        done = int(self.position_fn()) - self.epoch * self.batches_per_epoch
        return min(max(done, 0), self.batches_per_epoch)

    def __len__(self) -> int:
        return self.batches_per_epoch * self.batch_size

    def __iter__(self) -> Iterator[int]:
        order = self.epoch_order(self.epoch)[self.rank :: self.world_size]
        start = self.skip_batches() * self.batch_size
        return iter(order[start:].tolist())

    def state_dict(self) -> dict[str, int]:
        """What identifies the order (checked on resume) and the current epoch."""
        st = {"n_items": self.n_items, "batch_size": self.batch_size, "seed": self.seed,
              "world_size": self.world_size, "batches_per_epoch": self.batches_per_epoch,
              "epoch": self.epoch}
        if len(self.groups) > 1:
            st["groups"] = len(self.groups)
        return st

    def load_state_dict(self, state: dict[str, int]) -> None:
        """Check that the resumed run has the same data order; restore the epoch."""
        for key in ("n_items", "batch_size", "seed", "world_size", "batches_per_epoch",
                    "groups"):
            mine = len(self.groups) if key == "groups" else getattr(self, key)
            if key == "groups" and mine < 2:
                mine = 0
            if int(state.get(key, 0 if key == "groups" else mine)) != mine:
                raise TranspathError(
                    f"cannot resume: the checkpoint was made with {key}={state.get(key, 0)}, this "
                    f"run has {key}={mine} (same data, batch size and devices needed)"
                )
        self.epoch = int(state.get("epoch", self.epoch))


class ResumableLoader(DataLoader):
    """A DataLoader whose :class:`EpochSampler` state is saved in Lightning checkpoints.

    Lightning stores ``state_dict()`` of a training loader that has one and calls
    ``load_state_dict()`` on resume; the position itself comes from ``global_step``
    (see :class:`EpochSampler`).
    """

    def state_dict(self) -> dict[str, int]:
        return self.sampler.state_dict()  # type: ignore[attr-defined]

    def load_state_dict(self, state: dict[str, int]) -> None:
        self.sampler.load_state_dict(state)  # type: ignore[attr-defined]


def worker_init(_: int) -> None:
    """DataLoader worker: one thread each, so workers + trainer do not oversubscribe."""
    torch.set_num_threads(1)
    with contextlib.suppress(Exception):
        import numba

        numba.set_num_threads(1)


def _fixed_subset(ds: Dataset, n: int | None, seed: int) -> Dataset:
    """At most ``n`` items of ``ds``, a fixed random choice (sorted), for validation."""
    size = len(ds)  # type: ignore[arg-type]
    if n is None or size <= n:
        return ds
    idx = np.sort(np.random.default_rng(mix_seed(seed, 0xA11)).choice(size, n, replace=False))
    return Subset(ds, idx.tolist())


def _open_split(data_dir: Path, split: str, mode: str, min_hardness: float | None = None,
                ppm_floor: float | None = None, target: str = "heads") -> Dataset:
    """``TorchTaskDataset(data_dir, split, mode)`` with a clear error for a bad folder."""
    from transpath.data import TorchTaskDataset

    kw: dict[str, Any] = {"target": target} if target != "heads" else {}
    if min_hardness is not None:
        kw["min_hardness"] = min_hardness
    if ppm_floor is not None:
        kw["ppm_floor"] = ppm_floor
    return TorchTaskDataset(data_dir, split, mode, **kw)


class TaskDataModule(pl.LightningDataModule):
    """Training and validation loaders over a dataset folder, or over given datasets.

    Validation has one or two loaders: all val tasks (a fixed subset of at most
    ``val_samples``) and, when available, the hard ones (hardness >=
    ``hard_min_hardness``), the paper's ablation metric.
    """

    def __init__(
        self,
        config: TrainConfig,
        data_dir: str | os.PathLike[str] | None = None,
        *,
        train_dataset: Dataset | None = None,
        val_dataset: Dataset | None = None,
        val_hard_dataset: Dataset | None = None,
    ):
        super().__init__()
        self.config = config
        self.data_dir = Path(data_dir) if data_dir is not None else None
        self.train_ds = train_dataset
        self.val_ds = val_dataset
        self.val_hard_ds = val_hard_dataset
        if self.data_dir is None and self.train_ds is None:
            raise TranspathError("training needs a dataset folder (--data) or a train_dataset")
        if self.data_dir is not None:
            check_data_dir(self.data_dir)
            pf = config.ppm_floor
            tg = "path" if config.objective == "diff-astar" else "heads"
            self.train_ds = _open_split(self.data_dir, "train", config.mode,
                                        min_hardness=config.train_min_hardness, ppm_floor=pf,
                                        target=tg)
            if config.extra_train_data:
                from torch.utils.data import ConcatDataset

                parts = [self.train_ds]
                for extra in config.extra_train_data:
                    check_data_dir(Path(extra))
                    parts.append(_open_split(Path(extra), "train", config.mode,
                                             min_hardness=config.train_min_hardness,
                                             ppm_floor=pf, target=tg))
                self.train_ds = ConcatDataset(parts)
            self.val_ds = _open_split(self.data_dir, "val", config.mode, ppm_floor=pf, target=tg)
            try:
                self.val_hard_ds = _open_split(
                    self.data_dir, "val", config.mode, min_hardness=config.hard_min_hardness,
                    ppm_floor=pf, target=tg)
            except TypeError:  # a TorchTaskDataset without a min_hardness filter
                self.val_hard_ds = None
            if self.val_hard_ds is not None and len(self.val_hard_ds) == 0:  # type: ignore[arg-type]
                self.val_hard_ds = None
        assert self.train_ds is not None
        if self.val_ds is None or len(self.val_ds) == 0:  # type: ignore[arg-type]
            raise TranspathError("training needs a non-empty validation split")
        self.n_train = len(self.train_ds)  # type: ignore[arg-type]
        if self.n_train == 0:
            raise TranspathError("the training split has no tasks")
        self.sampler: EpochSampler | None = None

    @property
    def corner_cutting(self) -> bool:
        """The move rule of the training data (True when the datasets do not say)."""
        ds = self.train_ds
        while not hasattr(ds, "corner_cutting"):
            if hasattr(ds, "datasets"):  # ConcatDataset
                ds = ds.datasets[0]
            elif hasattr(ds, "dataset"):  # Subset
                ds = ds.dataset
            else:
                return True
        return bool(ds.corner_cutting)

    @property
    def workers(self) -> int:
        """DataLoader workers: the configured number, else automatic.

        Automatic: on a GPU, ``min(8, cores - 1)``; on a CPU, 0 up to 4 cores (the
        ground truth costs 0.05 ms (ppm) to 0.35 ms (cf, h: one Dijkstra) per sample,
        a few percent of a CPU training step, and a worker would compete with the
        trainer's threads), else ``min(4, cores // 4)``.
        """
        cuda = self.trainer is not None and self.trainer.strategy.root_device.type == "cuda"
        return self.auto_workers(self.config.workers, cuda)

    @staticmethod
    def auto_workers(workers: int | None, cuda: bool) -> int:
        """``workers`` if given, else the automatic choice (see :attr:`workers`)."""
        if workers is not None:
            return workers
        cores = os.cpu_count() or 1
        if cuda:
            return max(0, min(8, cores - 1))
        return 0 if cores <= 4 else min(4, cores // 4)

    def _loader_kwargs(self) -> dict[str, Any]:
        k = self.workers
        cuda = self.trainer is not None and self.trainer.strategy.root_device.type == "cuda"
        kw: dict[str, Any] = dict(num_workers=k, pin_memory=cuda)
        if k > 0:
            kw.update(worker_init_fn=worker_init, persistent_workers=True, prefetch_factor=4)
        return kw

    def batches_per_epoch(self, world_size: int = 1) -> int:
        """Optimiser steps per epoch with ``world_size`` devices."""
        spe = self.config.samples_per_epoch or self.n_train
        return max(spe // (self.config.batch_size * world_size), 0)

    def train_dataloader(self) -> DataLoader:
        cfg, tr = self.config, self.trainer
        rank = tr.global_rank if tr is not None else 0
        world = tr.world_size if tr is not None else 1
        spe = cfg.samples_per_epoch or self.n_train
        self.sampler = EpochSampler(
            self.n_train, spe, cfg.batch_size, cfg.seed, rank, world,
            position_fn=(lambda: tr.global_step) if tr is not None else None,
            groups=size_groups(self.train_ds),
        )
        if tr is not None:  # iter() may run before Lightning's set_epoch (workers prefetch)
            self.sampler.set_epoch(tr.fit_loop.epoch_progress.current.processed)
        return ResumableLoader(
            self.train_ds, batch_size=cfg.batch_size, sampler=self.sampler, drop_last=True,
            generator=torch.Generator().manual_seed(cfg.seed), **self._loader_kwargs(),
        )

    def val_dataloader(self) -> list[DataLoader]:
        cfg = self.config
        out = []
        for ds in (self.val_ds, self.val_hard_ds):
            if ds is None or len(ds) == 0:  # type: ignore[arg-type]
                continue
            ds = _fixed_subset(ds, cfg.val_samples, cfg.seed)
            kw = self._loader_kwargs()
            kw.pop("persistent_workers", None)
            kw.pop("prefetch_factor", None)
            kw.pop("worker_init_fn", None)
            kw["num_workers"] = 0
            out.append(DataLoader(ds, batch_size=cfg.batch_size, shuffle=False, **kw))
        return out

    @property
    def val_names(self) -> list[str]:
        """Metric prefixes of the validation loaders, in order."""
        names = []
        if self.val_ds is not None and len(self.val_ds) > 0:  # type: ignore[arg-type]
            names.append("val")
        if self.val_hard_ds is not None and len(self.val_hard_ds) > 0:  # type: ignore[arg-type]
            names.append("val_hard")
        return names


def size_groups(ds: Dataset) -> list[tuple[int, int]]:
    """Contiguous item ranges of ``ds`` whose maps share a size: the parts of a
    :class:`~torch.utils.data.ConcatDataset` (runs of parts with the same
    ``map_shape``, merged); one range for any other dataset."""
    n = len(ds)  # type: ignore[arg-type]
    parts = getattr(ds, "datasets", None)
    if not parts:
        return [(0, n)]
    groups: list[tuple[int, int]] = []
    shapes: list[Any] = []
    lo = 0
    for part in parts:
        hi = lo + len(part)
        shape = getattr(part, "map_shape", None)
        if groups and shape == shapes[-1]:
            groups[-1] = (groups[-1][0], hi)
        elif hi > lo:
            groups.append((lo, hi))
            shapes.append(shape)
        lo = hi
    return groups


def check_data_dir(data_dir: Path) -> None:
    """Raise a clear error unless ``data_dir`` looks like a built dataset folder."""
    if not data_dir.exists():
        raise FileNotFoundError(f"--data {data_dir}: no such folder (build one with "
                                "`transpath data build`)")
    if not data_dir.is_dir():
        raise TranspathError(f"--data {data_dir}: not a folder")
    if not (data_dir / "manifest.json").is_file():
        raise TranspathError(f"--data {data_dir}: no manifest.json (not a complete dataset; "
                             "build it with `transpath data build`)")


# -----------------------------------------------------------------------------
