"""transpath: grid pathfinding with learned heuristics.

Coordinates are ``(row, col)`` everywhere in the API. A grid is a 2-D numpy
``bool`` array where ``True`` means *blocked*.

The front door (imported on first use, so ``import transpath`` stays fast)::

    import transpath
    grid = transpath.read_map(transpath.example_map())
    r = transpath.plan(grid, (42, 12), (56, 60), planner="gbfs-ppm")   # a PlanResult
    a = transpath.astar(grid, (42, 12), (56, 60))                      # a SearchResult

=================  =====================================================================
``plan``           one task with a named planner (:func:`transpath.planning.planners.plan`)
``Planner``        a planner holding its network, for batches (:mod:`transpath.planning.planners`)
``astar``          A* and the other classic searches: ``jps``, ``solve``, ``search_batch`` ...
``read_map``       MovingAI files: ``read_scen``, ``write_map``, ``write_scen``
``example_map``    the built-in example map (``example_scen``: its tasks)
=================  =====================================================================
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

from transpath.grid import octile, octile_map, validate_grid

__version__ = "0.1.0"

#: name -> module that defines it (loaded lazily by ``__getattr__``)
_LAZY: dict[str, str] = {
    "plan": "transpath.planning.planners", "Planner": "transpath.planning.planners",
    "PlanResult": "transpath.planning.planners", "PLANNER_NAMES": "transpath.planning.planners",
    "astar": "transpath.search", "jps": "transpath.search", "solve": "transpath.search",
    "search_batch": "transpath.search", "SearchResult": "transpath.search",
    "read_map": "transpath.io", "read_scen": "transpath.io", "write_map": "transpath.io",
    "write_scen": "transpath.io", "ScenEntry": "transpath.io",
    "example_map": "transpath.assets", "example_scen": "transpath.assets",
}

__all__ = ["__version__", "octile", "octile_map", "validate_grid", *_LAZY]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = getattr(import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'transpath' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(__all__)
