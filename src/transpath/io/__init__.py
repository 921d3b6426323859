"""File input/output: MovingAI ``.map`` / ``.scen`` files and atomic writes.

Coordinates are ``(row, col)``; MovingAI's ``(x, y)`` = ``(col, row)`` is
converted in :mod:`transpath.io.movingai` and nowhere else.
"""

from transpath.io.atomic import atomic_path, atomic_write_bytes, atomic_write_text
from transpath.io.movingai import (
    ScenEntry,
    format_map,
    format_scen,
    parse_map,
    parse_scen,
    read_map,
    read_scen,
    write_map,
    write_scen,
)

__all__ = [
    "ScenEntry",
    "atomic_path",
    "atomic_write_bytes",
    "atomic_write_text",
    "format_map",
    "format_scen",
    "parse_map",
    "parse_scen",
    "read_map",
    "read_scen",
    "write_map",
    "write_scen",
]
