"""MovingAI grid benchmark files (Sturtevant 2012): ``.map`` and ``.scen``.

``.map``: four header lines ``type octile``, ``height H``, ``width W``, ``map``,
then H rows of W characters, row 0 at the top. ``.`` ``G`` ``S`` are passable,
every other character (``@`` ``O`` ``T`` ``W`` ...) is blocked. LF or CRLF line
endings; trailing blank lines are ignored.

``.scen``: a ``version 1`` (or ``version 1.0``) line, then one task per line with
9 fields: bucket, map, width, height, start_x, start_y, goal_x, goal_y,
optimal_length. MovingAI's x is the column and y the row; this module converts
them to ``(row, col)`` and is the only place in transpath that does so.
``optimal_length`` assumes 8-connected moves, diagonal cost sqrt(2) and NO corner
cutting (the MovingAI rule, ``corner_cutting=False``).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from transpath.errors import TranspathError
from transpath.grid import validate_grid
from transpath.io.atomic import atomic_write_text

#: Characters of a ``.map`` body that are passable; all others are blocked.
PASSABLE = frozenset(".GS")

_BLOCKED_LUT = np.ones(256, dtype=np.bool_)
for _ch in PASSABLE:
    _BLOCKED_LUT[ord(_ch)] = False


@dataclass(frozen=True)
class ScenEntry:
    """One task of a ``.scen`` file, in (row, col) order.

    ``width`` is the map's number of columns, ``height`` its number of rows;
    ``start`` and ``goal`` are ``(row, col)``. ``optimal_length`` is the file's
    optimal path cost (8-connected, no corner cutting). ``optimal_decimals`` is the
    precision of the file's optimal lengths: the most decimals any of its lines
    printed (``None`` when unknown). Some files round to 2 decimals (``6.41`` for
    6.41421...), so compare costs with :meth:`matches`, not ``==``.
    """

    bucket: int
    map: str
    width: int
    height: int
    start: tuple[int, int]
    goal: tuple[int, int]
    optimal_length: float
    optimal_decimals: int | None = None

    def tolerance(self, rel: float = 1e-4) -> float:
        """Largest ``|cost - optimal_length|`` still counted as a match.

        ``rel * optimal_length``, widened to half a unit of the last printed
        decimal when the file rounded more coarsely than that.
        """
        tol = rel * abs(self.optimal_length)
        if self.optimal_decimals is not None:
            tol = max(tol, 0.5 * 10.0 ** (-self.optimal_decimals) + 1e-9)
        return tol

    def matches(self, cost: float, rel: float = 1e-4) -> bool:
        """Whether a path cost equals ``optimal_length`` within :meth:`tolerance`."""
        return bool(math.isfinite(cost) and abs(cost - self.optimal_length) <= self.tolerance(rel))


def _lines(data: bytes) -> list[bytes]:
    """``data``'s lines as bytes, without line endings (LF or CRLF)."""
    lines = data.split(b"\n")
    if lines and lines[-1] == b"":
        lines.pop()
    return [ln[:-1] if ln.endswith(b"\r") else ln for ln in lines]


def _show(line: bytes, limit: int = 40) -> str:
    text = line.decode("latin-1")
    return repr(text if len(text) <= limit else text[:limit] + "...")


def read_map(path: str | os.PathLike[str]) -> np.ndarray:
    """Read a MovingAI ``.map`` file.

    Returns an (H, W) ``bool`` array indexed ``(row, col)``, ``True`` = blocked
    (every character except ``.`` ``G`` ``S``); row 0 is the file's first map row.
    Raises :class:`~transpath.errors.TranspathError` naming the file and line on a
    wrong or missing header, a non-integer size, or a row count / width mismatch.
    """
    p = Path(path)
    return parse_map(p.read_bytes(), str(p))


def parse_map(data: bytes | str, name: str = "<map>") -> np.ndarray:
    """Parse MovingAI ``.map`` text (bytes or str) as :func:`read_map` reads a file.

    ``name`` stands for the file in error messages (``name:line: ...``). Returns an
    (H, W) ``bool`` array indexed ``(row, col)``, ``True`` = blocked.
    """
    lines = _lines(data.encode("utf-8") if isinstance(data, str) else bytes(data))
    source = name  # the loops below reuse short names; errors name the source

    def fail(lineno: int, msg: str) -> TranspathError:
        return TranspathError(f"{source}:{lineno}: {msg}")

    def header(i: int, key: str) -> str:
        if i >= len(lines):
            raise fail(i + 1, f"missing header line {key!r} (file ends after {len(lines)} lines)")
        parts = lines[i].decode("latin-1").split()
        if not parts or parts[0].lower() != key:
            raise fail(i + 1, f"expected header {key!r}, got {_show(lines[i])}")
        return " ".join(parts[1:])

    kind = header(0, "type")
    if kind.lower() != "octile":
        raise fail(1, f"unsupported map type {kind!r} (expected 'type octile')")
    size: dict[str, int] = {}
    for i in (1, 2):
        parts = lines[i].decode("latin-1").split() if i < len(lines) else []
        key = parts[0].lower() if parts else ""
        if key not in ("height", "width") or key in size:
            missing = "height" if "height" not in size else "width"
            if i >= len(lines):
                raise fail(i + 1, f"missing header line {missing!r}")
            raise fail(i + 1, f"expected header {missing!r}, got {_show(lines[i])}")
        if len(parts) != 2:
            raise fail(i + 1, f"expected '{key} <integer>', got {_show(lines[i])}")
        try:
            value = int(parts[1])
        except ValueError:
            raise fail(i + 1, f"{key} is not an integer: {parts[1]!r}") from None
        if value <= 0:
            raise fail(i + 1, f"{key} must be positive, got {value}")
        size[key] = value
    if header(3, "map") != "":
        raise fail(4, f"expected a bare 'map' line, got {_show(lines[3])}")
    height, width = size["height"], size["width"]

    body = lines[4:]
    while body and body[-1].strip() == b"":
        body.pop()
    if len(body) != height:
        where = 4 + len(body) if len(body) < height else 4 + height + 1
        raise fail(where, f"row count mismatch: header says height {height}, "
                          f"found {len(body)} map rows")
    for r, row in enumerate(body):
        if not row.isascii():
            col = next(i for i, b in enumerate(row) if b >= 0x80)
            ch = _describe_non_ascii(row, col)
            raise fail(5 + r, f"non-ASCII character {ch} in column {col + 1} (map cells are "
                              "ASCII: '.', 'G', 'S' free; '@', 'O', 'T', 'W' ... blocked)")
        if len(row) != width:
            raise fail(5 + r, f"row width mismatch: header says width {width}, "
                              f"row {r} has {len(row)} characters")
    raw = np.frombuffer(b"".join(body), dtype=np.uint8).reshape(height, width)
    return np.ascontiguousarray(_BLOCKED_LUT[raw])


def _describe_non_ascii(row: bytes, col: int) -> str:
    """The non-ASCII character at byte ``col``: its UTF-8 reading if it has one, else the byte."""
    for n in (2, 3, 4):
        try:
            ch = row[col:col + n].decode("utf-8")
        except UnicodeDecodeError:
            continue
        return f"{ch!r} (U+{ord(ch):04X})"
    return f"byte 0x{row[col]:02X}"


def format_map(grid: np.ndarray) -> str:
    """MovingAI ``.map`` text of ``grid`` ((H, W), True/1 = blocked): ``.`` free, ``@`` blocked."""
    g = validate_grid(grid)
    h, w = g.shape
    chars = np.where(g, ord("@"), ord(".")).astype(np.uint8)
    rows = [bytes(row).decode("ascii") for row in chars]
    return f"type octile\nheight {h}\nwidth {w}\nmap\n" + "\n".join(rows) + "\n"


def write_map(path: str | os.PathLike[str], grid: np.ndarray) -> None:
    """Write ``grid`` ((H, W) bool, True = blocked) as a MovingAI ``.map`` file.

    Free cells become ``.``, blocked ones ``@``; LF line endings. The write is
    atomic (temporary file + rename): an existing file is replaced only on success.
    """
    atomic_write_text(path, format_map(grid))


def _split_scen_line(line: str) -> list[str]:
    """Split a task line into 9 fields.

    Tab-separated lines are split on tabs, so a map field with spaces survives
    intact. Otherwise the line is split on whitespace, and any fields beyond 9
    are taken as part of the map name (re-joined with single spaces).
    """
    if "\t" in line:
        fields = [f.strip() for f in line.strip().split("\t")]
        if len(fields) == 9 and all(fields):
            return fields
    fields = line.split()
    if len(fields) > 9:
        fields = [fields[0], " ".join(fields[1:-7]), *fields[-7:]]
    return fields


def _decimals(text: str) -> int | None:
    """Number of decimals printed in ``text`` (``None`` for exponent notation)."""
    if "e" in text.lower():
        return None
    return len(text.split(".", 1)[1]) if "." in text else 0


def read_scen(path: str | os.PathLike[str]) -> list[ScenEntry]:
    """Read a MovingAI ``.scen`` file into a list of :class:`ScenEntry`.

    The first line must be ``version 1`` or ``version 1.0``. Each task line has 9
    whitespace-separated fields (bucket, map, width, height, start_x, start_y,
    goal_x, goal_y, optimal_length); x (column) / y (row) are converted so that
    ``start`` and ``goal`` are ``(row, col)``. Blank lines are skipped. Every
    entry's ``optimal_decimals`` is the most decimals any line printed. The map
    field is kept as written (bare name or path; on tab-separated lines it may
    contain spaces). Raises :class:`~transpath.errors.TranspathError` naming the
    file and line for a bad version line or a malformed task line (wrong field
    count, non-numeric value, coordinate outside width x height).
    """
    p = Path(path)
    return parse_scen(p.read_bytes(), str(p))


def parse_scen(data: bytes | str, name: str = "<scen>") -> list[ScenEntry]:
    """Parse MovingAI ``.scen`` text (bytes or str) as :func:`read_scen` reads a file.

    ``name`` stands for the file in error messages (``name:line: ...``).
    """
    lines = _lines(data.encode("utf-8") if isinstance(data, str) else bytes(data))
    source = name  # the loops below reuse short names; errors name the source

    def fail(lineno: int, msg: str) -> TranspathError:
        return TranspathError(f"{source}:{lineno}: {msg}")

    first = lines[0].decode("latin-1").split() if lines else []
    ok = len(first) == 2 and first[0].lower() == "version"
    if ok:
        try:
            ok = float(first[1]) == 1.0
        except ValueError:
            ok = False
    if not ok:
        got = _show(lines[0]) if lines else "an empty file"
        raise fail(1, f"expected 'version 1' (or 'version 1.0'), got {got}")

    entries: list[ScenEntry] = []
    decimals: int | None = None
    for lineno, raw in enumerate(lines[1:], start=2):
        line = raw.decode("utf-8", errors="replace")
        if not line.strip():
            continue
        fields = _split_scen_line(line)
        if len(fields) != 9:
            raise fail(lineno, f"expected 9 fields (bucket map width height start_x start_y "
                               f"goal_x goal_y optimal_length), got {len(fields)}")
        names = ("bucket", "width", "height", "start_x", "start_y", "goal_x", "goal_y")
        ints: dict[str, int] = {}
        for name, text in zip(names, [fields[0], *fields[2:8]], strict=True):
            try:
                ints[name] = int(text)
            except ValueError:
                raise fail(lineno, f"{name} is not an integer: {text!r}") from None
        opt_text = fields[8]
        try:
            optimal = float(opt_text)
        except ValueError:
            raise fail(lineno, f"optimal_length is not a number: {opt_text!r}") from None
        if not math.isfinite(optimal) or optimal < 0:
            raise fail(lineno, f"optimal_length must be finite and >= 0, got {opt_text!r}")
        width, height = ints["width"], ints["height"]
        if width <= 0 or height <= 0:
            raise fail(lineno, f"width and height must be positive, got {width} x {height}")
        for tag in ("start", "goal"):
            x, y = ints[f"{tag}_x"], ints[f"{tag}_y"]
            if not (0 <= x < width and 0 <= y < height):
                raise fail(lineno, f"{tag} (x={x}, y={y}) is outside the {width} x {height} map")
        places = _decimals(opt_text)
        if places is not None:
            decimals = places if decimals is None else max(decimals, places)
        entries.append(ScenEntry(
            bucket=ints["bucket"], map=fields[1], width=width, height=height,
            start=(ints["start_y"], ints["start_x"]), goal=(ints["goal_y"], ints["goal_x"]),
            optimal_length=optimal,
        ))
    return [replace(e, optimal_decimals=decimals) for e in entries]


def format_scen(entries: list[ScenEntry]) -> str:
    """``.scen`` text (``version 1``, tab-separated, optimal length with 8 decimals)."""
    out = ["version 1"]
    for e in entries:
        if any(ch in e.map for ch in "\t\n\r"):
            raise TranspathError(f"scen entry map name {e.map!r} contains a tab or newline")
        (sr, sc), (gr, gc) = e.start, e.goal
        out.append(f"{e.bucket}\t{e.map}\t{e.width}\t{e.height}\t{sc}\t{sr}\t{gc}\t{gr}\t"
                   f"{e.optimal_length:.8f}")
    return "\n".join(out) + "\n"


def write_scen(path: str | os.PathLike[str], entries: list[ScenEntry]) -> None:
    """Write tasks as a MovingAI ``.scen`` file (atomic: temporary file + rename).

    ``start``/``goal`` (row, col) are written as MovingAI x (column), y (row).
    """
    atomic_write_text(path, format_scen(list(entries)))
