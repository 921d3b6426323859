"""The names of the search algorithms, in one place (no heavy imports: the CLI reads
them to build its options before any kernel is compiled).

* :data:`SOLVE_ALGORITHMS`: what ``transpath solve`` and :func:`transpath.search.solve` run.
* :data:`ALIASES`: short names :func:`transpath.search.search_batch` also accepts.
* :data:`DEFAULT_WEIGHT`: the weight of weighted A* and Focal Search (the paper's w = 2).

The planners (``astar``, ``wastar-cf``, ``gbfs-ppm`` ...) that join an algorithm to a
learned map are named in :mod:`transpath.planners`.
"""

from __future__ import annotations

#: The algorithms of ``transpath solve``, in the order its help lists them.
SOLVE_ALGORITHMS: tuple[str, ...] = ("astar", "wastar", "focal", "gbfs", "dijkstra", "theta")
#: Short names -> :func:`transpath.search.search_batch` algorithm names.
ALIASES: dict[str, str] = {"wastar": "astar", "hl": "astar_heuristic", "cf": "wastar_cf",
                           "focal": "focal_search", "theta": "theta_star"}
#: Default suboptimality weight of WA* and Focal Search.
DEFAULT_WEIGHT = 2.0
