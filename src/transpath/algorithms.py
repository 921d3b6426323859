"""The names of the search algorithms, in one place (no heavy imports: the CLI reads
them to build its options before any kernel is compiled).

* :data:`SOLVE_ALGORITHMS`: what ``transpath solve`` and :func:`transpath.search.solve` run.
* :data:`ALIASES`: short names :func:`transpath.search.search_batch` also accepts.
* :data:`DEFAULT_WEIGHT`: the weight of weighted A* and Focal Search (the paper's w = 2).

* :data:`PLANNERS`: the planners (``astar``, ``wastar-cf``, ``gbfs-ppm`` ...), each an
  algorithm joined to a learned (or ground-truth) map; :mod:`transpath.planners` parses
  their names (``oracle-`` prefix, ``-w`` suffix) and runs them.
"""

from __future__ import annotations

#: The algorithms of ``transpath solve``, in the order its help lists them.
SOLVE_ALGORITHMS: tuple[str, ...] = ("astar", "wastar", "focal", "gbfs", "dijkstra", "theta",
                                     "jps", "jps_plus")
#: Short names -> :func:`transpath.search.search_batch` algorithm names.
ALIASES: dict[str, str] = {"wastar": "astar", "hl": "astar_heuristic", "cf": "wastar_cf",
                           "focal": "focal_search", "theta": "theta_star"}
#: Default suboptimality weight of WA* and Focal Search.
DEFAULT_WEIGHT = 2.0
#: Planner base name -> (search_batch algorithm, map mode, default weight, weighted (its
#: bound is the weight), fixed cost bound or None).
PLANNERS: dict[str, tuple[str, str | None, float, bool, float | None]] = {
    "astar": ("astar", None, 1.0, False, 1.0),
    "jps": ("jps", None, 1.0, False, 1.0),
    "wastar": ("astar", None, DEFAULT_WEIGHT, True, None),
    "wastar-cf": ("wastar_cf", "cf", 1.0, False, None),
    "focal-ppm": ("focal_search", "ppm", DEFAULT_WEIGHT, True, None),
    "gbfs-ppm": ("gbfs", "ppm", 1.0, False, None),
    "astar-hl": ("astar_heuristic", "h", 1.0, False, None),
    "neural-astar": ("astar_costmap", "cost", 1.0, False, None),
}
#: Map modes without a ground truth (no ``oracle-`` planner).
NO_ORACLE_MODES: tuple[str | None, ...] = (None, "cost")
#: Every planner name, in the order of the paper's tables (oracle rows last).
PLANNER_NAMES: tuple[str, ...] = (
    *PLANNERS,
    *(f"oracle-{k}" for k, v in PLANNERS.items() if v[1] not in NO_ORACLE_MODES),
)
