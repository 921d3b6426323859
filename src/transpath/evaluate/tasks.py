"""The one task type of every evaluation: :class:`Task`.

Every task source (the dataset's split, rescaled maps, MovingAI ``.scen`` files, the
suite's families, the playground) yields tasks that :func:`transpath.evaluate.
evaluate_planners` reads the same way: ``grid``, ``start``, ``goal`` and ``hardness``; the
oracle rows read the ground truth (``hstar``, ``cf``, ``ppm``), computed on first access.
(:class:`transpath.data.dataset.Task` is the dataset's stored record: it has the same
fields, and its PPM target is the stored one.)
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np


@dataclass(frozen=True, eq=False)
class Task:
    """One planning task. ``grid`` (H, W) bool, True = blocked; ``start``/``goal``
    (row, col); ``optimal_cost`` the optimal 8-connected cost under ``corner_cutting``
    (None when the source does not know it); ``hardness`` = optimal cost / octile
    distance; ``group`` the label it is reported under (a map or family name, "" for
    none); ``bucket`` and ``entry``: the ``.scen`` bucket and line of a MovingAI task
    (None otherwise). ``hstar`` (float64, inf on blocked/unreachable cells), ``cf`` and
    ``ppm`` (float32) are (H, W) maps computed on first access
    (:func:`transpath.data.groundtruth.task_ground_truth`)."""

    grid: np.ndarray
    start: tuple[int, int]
    goal: tuple[int, int]
    optimal_cost: float | None
    hardness: float
    corner_cutting: bool = True
    group: str = ""
    bucket: int | None = None
    entry: Any = None

    @cached_property
    def _gt(self) -> Any:
        from transpath.data.groundtruth import task_ground_truth

        return task_ground_truth(self.grid, self.start, self.goal,
                                 corner_cutting=self.corner_cutting)

    @property
    def hstar(self) -> np.ndarray:
        """Cost-to-go to the goal, float64 (H, W), inf on blocked/unreachable cells."""
        return self._gt.hstar

    @property
    def cf(self) -> np.ndarray:
        """Correction factor octile / h*, float32 (H, W)."""
        return self._gt.cf

    @property
    def ppm(self) -> np.ndarray:
        """PPM training target (>= 0.95 kept), float32 (H, W)."""
        return self._gt.ppm
