"""The one place an :class:`~transpath.algorithms.Algorithm` row becomes the arguments of
the best-first kernel (``_kernels.best_first`` and its batch form): queue and heuristic
modes, the heuristic and focal weights, which argument the per-cell map fills, and the
heaps of the queue mode. Single searches and batches both take them from here."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from transpath.algorithms import Algorithm
from transpath.search import _kernels as K
from transpath.search.workspace import NO_HEAP, NO_HEAP4, WORKSPACE

#: Queue and heuristic names of :data:`transpath.algorithms.ALGORITHMS` -> kernel modes.
QUEUE_MODES: dict[str, int] = {"astar": K.Q_ASTAR, "focal": K.Q_FOCAL, "focal_f": K.Q_FOCAL_F,
                               "gbfs": K.Q_GBFS}
HEURISTIC_MODES: dict[str, int] = {"octile": K.H_OCTILE, "map": K.H_MAP, "cf": K.H_CF,
                                   "cost": K.H_COST}
#: The maps that fill the kernel's heuristic-map argument (``score`` fills the other).
HEURISTIC_MAPS: tuple[str, ...] = ("h", "cf", "cost")


@dataclass(frozen=True)
class KernelArgs:
    """The mode arguments of one best-first call: ``qmode``, ``hmode``, ``hweight`` (the
    weight on octile: weighted A*), ``fweight`` (Focal's bound), ``hmap`` / ``score``
    (the per-cell map in its slot, a dummy in the other), ``heaps`` (OPEN, FOCAL's two)."""

    qmode: int
    hmode: int
    hweight: float
    fweight: float
    hmap: np.ndarray
    score: np.ndarray
    heaps: tuple[np.ndarray, np.ndarray, np.ndarray]


def kernel_args(row: Algorithm, weight: float, cells: int, cell_map: np.ndarray,
                dummy: np.ndarray) -> KernelArgs:
    """The best-first kernel's arguments for ``row`` run with ``weight`` on grids of
    ``cells`` cells; ``cell_map``: the validated map(s) (flat, or (N, cells)), ``dummy``
    the stand-in of the same rank for the slot it does not fill."""
    focal = row.queue in ("focal", "focal_f")
    heaps = (WORKSPACE.heap(cells, 4 if row.queue == "gbfs" else 3),
             WORKSPACE.heap(cells, 3, 1) if focal else NO_HEAP,
             WORKSPACE.heap(cells, 4, 2) if focal else NO_HEAP4)
    return KernelArgs(QUEUE_MODES[row.queue], HEURISTIC_MODES[row.heuristic],  # type: ignore[index]
                      weight if row.queue == "astar" and row.heuristic == "octile" else 1.0,
                      weight if focal else 1.0,
                      cell_map if row.map in HEURISTIC_MAPS else dummy,
                      cell_map if row.map == "score" else dummy, heaps)
