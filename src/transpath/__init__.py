"""transpath: grid pathfinding with learned heuristics.

Coordinates are ``(row, col)`` everywhere in the API. A grid is a 2-D numpy
``bool`` array where ``True`` means *blocked*.
"""

from transpath.grid import octile, octile_map, validate_grid

__version__ = "0.1.0"

__all__ = ["__version__", "octile", "octile_map", "validate_grid"]
