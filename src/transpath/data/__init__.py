"""Datasets: map sources, TMP maps, ground truth, the builder and readers.

Grids are 2-D ``bool`` arrays indexed (row, col), True = blocked.

* :func:`open_dataset` / :class:`TorchTaskDataset` read a built dataset;
  :func:`build_dataset` / :class:`BuildConfig` build one (``transpath data build``).
* :mod:`transpath.data.groundtruth`: h*, cf, PPM, task sampling.
* :mod:`transpath.data.tmp`: 64x64 tiling and x16 augmentation.
* :mod:`transpath.data.mp` / :mod:`transpath.data.procedural`: the 32x32 map sources.
"""

from transpath.data.build import BuildConfig, build_dataset
from transpath.data.dataset import (
    Task,
    TaskDataset,
    TorchTaskDataset,
    manifest_sha256,
    open_dataset,
    read_manifest,
)
from transpath.data.groundtruth import (
    DEFAULT_PPM_COSTS,
    PPM_COSTS,
    PPM_THRESHOLD,
    TaskGroundTruth,
    anyangle_distance,
    cf_map,
    hstar_map,
    ppm_map,
    sample_tasks,
    task_ground_truth,
    theta_path_mask,
)

__all__ = [
    "DEFAULT_PPM_COSTS",
    "PPM_COSTS",
    "PPM_THRESHOLD",
    "BuildConfig",
    "Task",
    "TaskDataset",
    "TaskGroundTruth",
    "TorchTaskDataset",
    "anyangle_distance",
    "build_dataset",
    "cf_map",
    "hstar_map",
    "manifest_sha256",
    "open_dataset",
    "ppm_map",
    "read_manifest",
    "sample_tasks",
    "task_ground_truth",
    "theta_path_mask",
]


def fetch_mp(*args, **kwargs):
    """Download (or copy) the MP maps; see :func:`transpath.data.mp.fetch_mp`."""
    from transpath.data.mp import fetch_mp as _fetch

    return _fetch(*args, **kwargs)
