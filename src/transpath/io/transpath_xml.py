"""Reader for the official TransPath example files (``maps/heatmap_<i>_<f|h|k>.xml``).

Format: ``<root><map>`` with ``<startx>``, ``<starty>``, ``<goalx>``, ``<goaly>``,
``<width>``, ``<height>`` and ``<grid>`` (one ``<row>`` of space-separated 0/1 per
grid row, 1 = blocked), then ``<heatmap><grid>`` with one ``<row>`` of values per
grid row. x is the column, y the row; they are converted to (row, col) here.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from transpath.errors import TranspathError


def _int_field(parent: ET.Element, tag: str, path: Path) -> int:
    el = parent.find(tag)
    if el is None or el.text is None:
        raise TranspathError(f"{path}: missing <{tag}> in <{parent.tag}>")
    try:
        return int(el.text.strip())
    except ValueError:
        raise TranspathError(f"{path}: <{tag}> is not an integer: {el.text.strip()!r}") from None


def _rows(grid_el: ET.Element | None, where: str, path: Path, shape: tuple[int, int]) -> np.ndarray:
    if grid_el is None:
        raise TranspathError(f"{path}: missing <grid> in <{where}>")
    rows = grid_el.findall("row")
    if len(rows) != shape[0]:
        raise TranspathError(f"{path}: <{where}> has {len(rows)} rows, expected {shape[0]}")
    out = np.empty(shape, dtype=np.float64)
    for i, r in enumerate(rows):
        try:
            vals = [float(v) for v in (r.text or "").split()]
        except ValueError:
            raise TranspathError(f"{path}: <{where}> row {i} holds a non-number") from None
        if len(vals) != shape[1]:
            raise TranspathError(
                f"{path}: <{where}> row {i} has {len(vals)} values, expected {shape[1]}"
            )
        out[i] = vals
    return out


def read_transpath_xml(
    path: str | os.PathLike[str],
) -> tuple[np.ndarray, tuple[int, int], tuple[int, int], np.ndarray]:
    """Read one example file.

    Returns ``(grid, start, goal, heatmap)``: ``grid`` bool (H, W), True = blocked;
    ``start`` and ``goal`` as (row, col); ``heatmap`` float64 (H, W) indexed (row, col)
    (PPM for ``_f`` files, h* for ``_h``, cf for ``_k``). Raises
    :class:`TranspathError` naming the file for malformed content.
    """
    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"{p}: no such file")
    try:
        root = ET.parse(p).getroot()
    except ET.ParseError as e:
        raise TranspathError(f"{p}: not valid XML ({e})") from None
    m = root.find("map")
    if m is None:
        raise TranspathError(f"{p}: missing <map> element")
    width, height = _int_field(m, "width", p), _int_field(m, "height", p)
    if width <= 0 or height <= 0:
        raise TranspathError(f"{p}: bad size {width}x{height}")
    start = (_int_field(m, "starty", p), _int_field(m, "startx", p))
    goal = (_int_field(m, "goaly", p), _int_field(m, "goalx", p))
    raw = _rows(m.find("grid"), "map", p, (height, width))
    if not np.all((raw == 0) | (raw == 1)):
        raise TranspathError(f"{p}: <map><grid> must hold only 0 and 1")
    grid = raw.astype(np.bool_)
    hm = root.find("heatmap")
    if hm is None:
        raise TranspathError(f"{p}: missing <heatmap> element")
    heatmap = _rows(hm.find("grid"), "heatmap", p, (height, width))
    for name, (r, c) in (("start", start), ("goal", goal)):
        if not (0 <= r < height and 0 <= c < width):
            raise TranspathError(f"{p}: {name} (row {r}, col {c}) is outside the grid")
    return grid, start, goal, heatmap
