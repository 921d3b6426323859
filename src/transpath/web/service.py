"""The playground's work, free of any web framework: maps, tasks, planning, exports.

:class:`Playground` is what ``transpath serve`` exposes over HTTP (see
:mod:`transpath.web.app`); it can be used on its own. Grids travel as lists of
strings, one per row, ``'0'`` = free and ``'1'`` = blocked (``'.'`` and ``'@'`` are
accepted on input too); cells are ``[row, col]``. Per-cell bit masks (expanded
cells) travel as base64 of :func:`numpy.packbits` over the row-major cells, and
per-cell maps (PPM / cf / h*) as base64 of ``uint8`` levels 0..255 over
``[lo, hi]`` (``value = lo + level / 255 * (hi - lo)``).

Planner work is serialised by one lock: the compiled search keeps one workspace
per process, and one planner at a time bounds the memory a burst of requests can
take. The web app calls these methods from worker threads, never on its event loop.
"""

from __future__ import annotations

import base64
import io
import math
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from transpath.errors import TranspathError

#: Largest grid the playground plans on (cells); the learned planners also refuse a
#: grid whose network pass would not fit in memory.
MAX_CELLS = 1024 * 1024
#: Largest side of a grid (rows or columns).
MAX_SIDE = 2048
#: Hardness of the tasks offered as "TMP test tasks" (the evaluation's threshold).
MIN_HARDNESS = 1.05

#: Display names of the planners.
LABELS: dict[str, str] = {
    "astar": "A*", "wastar": "WA* (w=2)", "wastar-cf": "WA*+CF", "focal-ppm": "FS+PPM",
    "gbfs-ppm": "GBFS+PPM", "astar-hl": "A*+HL", "neural-astar": "Neural A*",
}
#: What each learned map is called in the overlay's colour bar.
OVERLAY_LABELS: dict[str, str] = {"ppm": "path probability (PPM)",
                                  "cf": "correction factor cf = h / h*",
                                  "h": "cost-to-go h*",
                                  "cost": "Neural A* guidance cost"}


def planner_label(name: str) -> str:
    """Human-readable name of a planner (``official-gbfs-ppm`` -> ``GBFS+PPM (official)``)."""
    official = name.startswith("official-")
    base = name.removeprefix("official-")
    oracle = base.startswith("oracle-")
    base = base.removeprefix("oracle-")
    label = LABELS.get(base, base)
    if oracle:
        label += " (oracle)"
    if official:
        label += " (official)"
    return label


# --------------------------------------------------------------------------- encoding
def grid_from_rows(rows: Sequence[str], name: str = "grid") -> np.ndarray:
    """(H, W) bool grid (True = blocked) from row strings of ``0``/``1`` (or ``.``/``@``).

    Raises :class:`TranspathError` naming the first bad row or cell.
    """
    if not isinstance(rows, (list, tuple)) or not rows:
        raise TranspathError(f"{name}: expected a non-empty list of row strings")
    h = len(rows)
    w = len(rows[0]) if isinstance(rows[0], str) else 0
    if w == 0:
        raise TranspathError(f"{name}: row 0 is empty or not a string")
    if h > MAX_SIDE or w > MAX_SIDE or h * w > MAX_CELLS:
        raise TranspathError(f"{name}: {h} x {w} is larger than the playground's limit "
                             f"({MAX_CELLS} cells, {MAX_SIDE} per side)")
    out = np.empty((h, w), dtype=bool)
    for r, row in enumerate(rows):
        if not isinstance(row, str) or len(row) != w:
            got = len(row) if isinstance(row, str) else type(row).__name__
            raise TranspathError(f"{name}: row {r} has {got} cells, row 0 has {w}")
        if not row.isascii():
            raise TranspathError(f"{name}: row {r} has a non-ASCII cell")
        a = np.frombuffer(row.encode("ascii"), dtype=np.uint8)
        free = (a == ord("0")) | (a == ord("."))
        blocked = (a == ord("1")) | (a == ord("@"))
        bad = ~(free | blocked)
        if bad.any():
            c = int(np.argmax(bad))
            raise TranspathError(f"{name}: cell (row {r}, col {c}) is {row[c]!r}; expected "
                                 "'0' or '.' (free), '1' or '@' (blocked)")
        out[r] = blocked
    return out


def grid_to_rows(grid: np.ndarray) -> list[str]:
    """Row strings (``'0'`` free, ``'1'`` blocked) of an (H, W) bool grid."""
    chars = np.where(np.asarray(grid, dtype=bool), ord("1"), ord("0")).astype(np.uint8)
    return [bytes(row).decode("ascii") for row in chars]


def pack_mask(mask: np.ndarray) -> str:
    """base64 of ``numpy.packbits`` over the row-major cells of a bool mask."""
    return base64.b64encode(np.packbits(np.asarray(mask, dtype=bool).reshape(-1))).decode()


def unpack_mask(text: str, shape: tuple[int, int]) -> np.ndarray:
    """Inverse of :func:`pack_mask`."""
    n = int(shape[0]) * int(shape[1])
    bits = np.unpackbits(np.frombuffer(base64.b64decode(text), dtype=np.uint8))[:n]
    return bits.astype(bool).reshape(shape)


def encode_map(values: np.ndarray, mask: np.ndarray | None = None) -> dict[str, Any]:
    """A per-cell float map as ``{"lo", "hi", "data"}`` (base64 ``uint8`` levels).

    Cells outside ``mask`` (e.g. blocked ones) and non-finite cells get level 0 and
    do not widen ``[lo, hi]``.
    """
    a = np.asarray(values, dtype=np.float64)
    ok = np.isfinite(a) if mask is None else (np.isfinite(a) & mask)
    lo = float(a[ok].min()) if ok.any() else 0.0
    hi = float(a[ok].max()) if ok.any() else 1.0
    span = hi - lo if hi > lo else 1.0
    levels = np.where(ok, np.round((np.where(ok, a, lo) - lo) / span * 255.0), 0)
    data = base64.b64encode(levels.astype(np.uint8).reshape(-1).tobytes()).decode()
    return {"lo": lo, "hi": hi, "data": data}


def decode_map(enc: dict[str, Any], shape: tuple[int, int]) -> np.ndarray:
    """Inverse of :func:`encode_map` (to within one level)."""
    lv = np.frombuffer(base64.b64decode(enc["data"]), dtype=np.uint8).astype(np.float64)
    return (enc["lo"] + lv / 255.0 * (enc["hi"] - enc["lo"])).reshape(shape)


def check_cell(grid: np.ndarray, cell: Sequence[int], name: str) -> tuple[int, int]:
    """``cell`` as a (row, col) tuple inside ``grid`` and free, else a :class:`TranspathError`
    (:func:`transpath.grid.validate_cell`'s message)."""
    from transpath.grid import validate_cell

    try:
        return validate_cell(grid, cell, name)
    except ValueError as e:
        raise TranspathError(str(e)) from None


# --------------------------------------------------------------------------- playground
@dataclass
class PlaygroundConfig:
    """What ``transpath serve`` configures.

    ``weights``: network mode (``ppm``/``cf``/``h``) -> weights file used instead of
    the shipped one. ``data``: a built TMP dataset folder whose test split gives the
    "TMP test task" maps (None: generated TMP-style maps). ``precision``: ``fp32``,
    ``bf16`` or ``auto``. ``device``: torch device (None: CUDA if present, else CPU).
    """

    weights: dict[str, str] = field(default_factory=dict)
    data: str | None = None
    precision: str = "auto"
    device: str | None = None
    max_cells: int = MAX_CELLS


class Playground:
    """Maps, tasks and side-by-side planning for the web playground (thread-safe)."""

    def __init__(self, config: PlaygroundConfig | None = None):
        self.config = config or PlaygroundConfig()
        for mode, path in self.config.weights.items():
            if mode not in ("ppm", "cf", "h"):
                raise TranspathError(f"--weights: mode must be ppm, cf or h, got {mode!r}")
            if not Path(path).is_file():
                raise TranspathError(f"--weights {mode}={path}: no such file")
        if self.config.data is not None:
            from transpath.data import open_dataset

            open_dataset(self.config.data, "test")  # fail at start, not at first request
        self._lock = threading.Lock()
        self._planners: dict[tuple[str, bool], Any] = {}

    # ------------------------------------------------------------------ catalogue
    def planners(self) -> list[dict[str, Any]]:
        """Every planner the playground can run: name, label, kind, and why not if not."""
        from transpath.planners import OFFICIAL_PLANNERS, PLANNER_NAMES, planner_spec

        out = []
        for name in PLANNER_NAMES:
            spec = planner_spec(name)
            reason = None
            if spec.learned:
                reason = self._missing_weights(spec.mode)
            out.append({"name": name, "label": planner_label(name),
                        "kind": "oracle" if spec.oracle else
                        ("learned" if spec.learned else "classic"),
                        "map": spec.mode, "available": reason is None, "reason": reason})
        for base in OFFICIAL_PLANNERS:
            name = f"official-{base}"
            spec = planner_spec(base)
            reason = self._missing_official(spec.mode)
            out.append({"name": name, "label": planner_label(name), "kind": "official",
                        "map": spec.mode, "available": reason is None, "reason": reason})
        return out

    def _missing_weights(self, mode: str | None) -> str | None:
        from transpath.planners import shipped_weights_path

        if mode in self.config.weights:
            return None
        if not shipped_weights_path(mode).is_file():  # type: ignore[arg-type]
            return f"no shipped {mode} weights in this installation"
        return None

    def _missing_official(self, mode: str | None) -> str | None:
        from transpath.official import official_weights_path

        if not official_weights_path(mode).is_file():  # type: ignore[arg-type]
            return "run `transpath weights fetch-official` first"
        return None

    def map_classes(self) -> dict[str, list[str]]:
        """Procedural map classes: ``{"mp": [...], "diverse": [...]}``."""
        from transpath.data.diverse import DIVERSE_CLASSES
        from transpath.data.mp import MP_CLASSES

        return {"mp": list(MP_CLASSES), "diverse": list(DIVERSE_CLASSES)}

    # ------------------------------------------------------------------ maps
    def example(self, name: str) -> dict[str, Any]:
        """A built-in example: ``{"name", "grid", "tasks"}`` (tasks from its ``.scen``)."""
        from transpath.assets import example_map, example_names, example_scen
        from transpath.io import read_map, read_scen

        if name not in example_names():
            raise TranspathError(f"example: unknown name {name!r}; choose from "
                                 f"{', '.join(example_names())}")
        grid = read_map(example_map(name))
        tasks = [_task(e.start, e.goal, e.optimal_length) for e in read_scen(example_scen(name))]
        return {"name": name, "grid": grid_to_rows(grid), "tasks": tasks}

    def procedural(self, cls: str, seed: int = 0, size: int = 64) -> dict[str, Any]:
        """A procedural map of class ``cls`` (an MP or a diverse class).

        ``size`` 32 gives one 32 x 32 map; 64 tiles four maps of the class, as the TMP
        maps are tiled. Deterministic per ``(cls, seed, size)``.
        """
        from transpath.data.diverse import DIVERSE_CLASSES, generate_diverse
        from transpath.data.mp import MP_CLASSES
        from transpath.data.procedural import generate_mp_like
        from transpath.data.tmp import tile

        if size not in (32, 64):
            raise TranspathError(f"size: expected 32 or 64, got {size!r}")
        if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2 ** 32:
            raise TranspathError(f"seed: expected an integer in [0, 2**32), got {seed!r}")
        n = 1 if size == 32 else 4
        if cls in MP_CLASSES:
            maps = generate_mp_like(cls, n, seed)
        elif cls in DIVERSE_CLASSES:
            maps = generate_diverse(cls, n, seed, "test")
        else:
            raise TranspathError(f"class: unknown map class {cls!r}; choose from "
                                 f"{', '.join(MP_CLASSES + DIVERSE_CLASSES)}")
        grid = maps[0] if n == 1 else tile(maps)
        return {"name": f"{cls}-{seed}", "grid": grid_to_rows(grid),
                "tasks": self._sample(grid, seed, 4)}

    def tmp_task(self, index: int = 0) -> dict[str, Any]:
        """A TMP test task (hardness >= 1.05): from ``config.data``'s test split when set,
        else a generated TMP-style map (four MP-like quadrants of random classes)."""
        if isinstance(index, bool) or not isinstance(index, int) or index < 0:
            raise TranspathError(f"index: expected a non-negative integer, got {index!r}")
        if self.config.data is not None:
            from transpath.data import open_dataset

            ds = open_dataset(self.config.data, "test")
            for k in range(len(ds)):
                t = ds[(index + k) % len(ds)]
                if t.hardness >= MIN_HARDNESS:
                    return {"name": f"test task {(index + k) % len(ds)}",
                            "grid": grid_to_rows(t.grid),
                            "tasks": [_task(t.start, t.goal, t.optimal_cost)]}
            raise TranspathError(f"{self.config.data}: no test task with hardness >= 1.05")
        from transpath.data.mp import MP_CLASSES
        from transpath.data.procedural import generate_mp_like
        from transpath.data.tmp import tile

        rng = np.random.default_rng([index, 0x7A5C])
        classes = rng.choice(len(MP_CLASSES), size=4)
        quads = np.stack([generate_mp_like(MP_CLASSES[int(c)], 1, int(rng.integers(2 ** 31)))[0]
                          for c in classes])
        grid = tile(quads)
        return {"name": f"generated TMP task {index}", "grid": grid_to_rows(grid),
                "tasks": self._sample(grid, index, 1, min_hardness=MIN_HARDNESS)}

    @staticmethod
    def _sample(grid: np.ndarray, seed: int, n: int, min_hardness: float = 1.0
                ) -> list[dict[str, Any]]:
        from transpath.data.groundtruth import sample_tasks
        from transpath.grid import octile

        rng = np.random.default_rng([seed, 0x5CE2])
        out: list[dict[str, Any]] = []
        best: tuple[float, dict[str, Any]] | None = None
        try:
            draws = sample_tasks(grid, 40 * n, rng)
        except TranspathError:
            return []
        for start, goal, hstar in draws:
            cost = float(hstar[start[0] * grid.shape[1] + start[1]])
            hard = cost / max(octile(start, goal), 1e-12)
            task = _task(start, goal, cost)
            if hard >= min_hardness:
                out.append(task)
                if len(out) == n:
                    break
            elif best is None or hard > best[0]:
                best = (hard, task)
        return out if out or best is None else [best[1]]

    def parse_upload(self, map_text: str, scen_text: str | None = None,
                     map_name: str = "uploaded.map", scen_name: str = "uploaded.scen"
                     ) -> dict[str, Any]:
        """A MovingAI ``.map`` (and optionally ``.scen``) upload as ``{"grid", "tasks"}``.

        Errors name the upload and line. Scen tasks must fit the map and sit on free
        cells (the map's size is checked against each line's width/height).
        """
        from transpath.io import parse_map, parse_scen

        grid = parse_map(map_text, map_name)
        h, w = grid.shape
        if h > MAX_SIDE or w > MAX_SIDE or h * w > self.config.max_cells:
            raise TranspathError(f"{map_name}: {h} x {w} is larger than the playground's limit "
                                 f"({self.config.max_cells} cells, {MAX_SIDE} per side)")
        tasks: list[dict[str, Any]] = []
        if scen_text:
            for i, e in enumerate(parse_scen(scen_text, scen_name)):
                if (e.height, e.width) != (h, w):
                    raise TranspathError(f"{scen_name}: task {i} is for a {e.width} x "
                                         f"{e.height} map, the map is {w} x {h}")
                for cell, what in ((e.start, "start"), (e.goal, "goal")):
                    if grid[cell]:
                        raise TranspathError(f"{scen_name}: task {i}'s {what} (row {cell[0]}, "
                                             f"col {cell[1]}) is blocked on {map_name}")
                tasks.append(_task(e.start, e.goal, e.optimal_length))
        return {"name": map_name, "grid": grid_to_rows(grid), "tasks": tasks}

    # ------------------------------------------------------------------ planning
    def _planner(self, name: str, corner_cutting: bool) -> Any:
        from transpath.planners import planner_spec, resolve_planner

        key = (name, corner_cutting)
        if key not in self._planners:
            weights = None
            base = name.removeprefix("official-")
            spec = planner_spec(base)
            if name.startswith("official-"):
                weights = "official"
            elif spec.learned and spec.mode in self.config.weights:
                weights = self.config.weights[spec.mode]
            self._planners[key] = resolve_planner(
                name, weights, corner_cutting=corner_cutting, device=self.config.device,
                precision=self.config.precision)
        return self._planners[key]

    def plan(self, grid: np.ndarray, start: Sequence[int], goal: Sequence[int],
             planners: Sequence[str], *, corner_cutting: bool = True) -> dict[str, Any]:
        """Run ``planners`` on one task, side by side with A*.

        Returns ``{"shape", "start", "goal", "corner_cutting", "astar", "results"}``;
        each result has ``planner``, ``label``, ``weights``, ``found``, ``cost``,
        ``expansions``, ``cost_ratio`` and ``expansions_ratio`` (to A*), ``optimal``,
        ``path`` ([[row, col], ...]), ``expanded`` (packed mask), ``overlay``
        (the per-cell map the search used, or None), ``network_ms``, ``search_ms``.
        """
        from transpath.planners import REL_TOL, check_network_memory, planner_spec

        names = list(dict.fromkeys(planners))
        if not names:
            raise TranspathError("planners: choose at least one planner")
        known = {p["name"]: p for p in self.planners()}
        for n in names:
            if n not in known:
                raise TranspathError(f"planners: unknown planner {n!r}; choose from "
                                     f"{', '.join(known)}")
            if not known[n]["available"]:
                raise TranspathError(f"planner {n}: not available ({known[n]['reason']})")
        h, w = grid.shape
        if h * w > self.config.max_cells:
            raise TranspathError(f"grid: {h} x {w} is larger than the playground's limit "
                                 f"({self.config.max_cells} cells)")
        s = check_cell(grid, start, "start")
        t = check_cell(grid, goal, "goal")
        with self._lock:
            astar = self._planner("astar", corner_cutting).plan(grid, s, t)
            results = []
            for n in names:
                p = self._planner(n, corner_cutting)
                if p.model is not None:
                    check_network_memory(p.model.config, h, w)
                t0 = time.perf_counter()
                r = p.plan(grid, s, t, return_expanded=True)
                wall = 1000.0 * (time.perf_counter() - t0)
                mode = planner_spec(n.removeprefix("official-")).mode
                results.append({
                    "planner": n, "label": planner_label(n), "weights": p.weights_source,
                    "found": bool(r.found), "cost": _num(r.cost),
                    "expansions": int(r.expansions),
                    "cost_ratio": _ratio(r.cost, astar.cost),
                    "expansions_ratio": _ratio(r.expansions, astar.expansions),
                    "optimal": bool(r.found and astar.found and
                                    r.cost <= astar.cost * (1 + REL_TOL) + 1e-9),
                    "path": np.asarray(r.path).reshape(-1, 2).tolist(),
                    "expanded": pack_mask(r.expanded) if r.expanded is not None else None,
                    "overlay": None if r.predicted is None or mode is None else {
                        "kind": mode, "label": OVERLAY_LABELS[mode],
                        **encode_map(r.predicted, ~grid)},
                    "network_ms": round(float(r.network_ms), 3),
                    "search_ms": round(float(r.search_ms), 3),
                    "wall_ms": round(wall, 3),
                })
        return {"shape": [h, w], "start": list(s), "goal": list(t),
                "corner_cutting": bool(corner_cutting),
                "astar": {"found": bool(astar.found), "cost": _num(astar.cost),
                          "expansions": int(astar.expansions)},
                "results": results}

    # ------------------------------------------------------------------ exports
    @staticmethod
    def export_map(grid: np.ndarray) -> str:
        """MovingAI ``.map`` text of ``grid``."""
        from transpath.io import format_map

        return format_map(grid)

    def export_scen(self, grid: np.ndarray, tasks: Sequence[dict[str, Any]],
                    map_name: str = "playground.map") -> str:
        """MovingAI ``.scen`` text; optimal lengths by A* without corner cutting (the
        MovingAI rule). A task with no path under that rule is an error naming it."""
        from transpath.io import ScenEntry, format_scen
        from transpath.search import astar

        if not tasks:
            raise TranspathError("tasks: no tasks to export")
        h, w = grid.shape
        entries = []
        with self._lock:
            for i, task in enumerate(tasks):
                s = check_cell(grid, task.get("start"), f"tasks[{i}].start")
                t = check_cell(grid, task.get("goal"), f"tasks[{i}].goal")
                r = astar(grid, s, t, corner_cutting=False)
                if not r.found:
                    raise TranspathError(f"tasks[{i}]: no path from {list(s)} to {list(t)} "
                                         "without corner cutting (the .scen rule)")
                entries.append(ScenEntry(bucket=int(r.cost // 4), map=map_name, width=w,
                                         height=h, start=s, goal=t, optimal_length=r.cost))
        return format_scen(entries)

    def comparison_png(self, grid: np.ndarray, start: Sequence[int], goal: Sequence[int],
                       planners: Sequence[str], *, corner_cutting: bool = True) -> bytes:
        """A PNG of the side-by-side comparison (one panel per planner)."""
        from transpath.plot import plot_comparison

        out = self.plan(grid, start, goal, planners, corner_cutting=corner_cutting)
        panels = []
        for r in out["results"]:
            expanded = unpack_mask(r["expanded"], grid.shape) if r["expanded"] else None
            ov = r["overlay"]
            overlay = decode_map(ov, grid.shape) if ov else None
            ratio = r["expansions_ratio"]
            title = (f"{r['label']}\ncost {r['cost']:.2f} ({_pct(r['cost_ratio'])} of A*), "
                     f"{r['expansions']} exp ({_pct(ratio)})" if r["found"]
                     else f"{r['label']}\nno path, {r['expansions']} exp")
            panels.append((title, np.asarray(r["path"], dtype=np.int64).reshape(-1, 2),
                           expanded, overlay, ov["label"] if ov else None))
        fig = plot_comparison(grid, panels, start=out["start"], goal=out["goal"],
                              suptitle=f"{grid.shape[0]} x {grid.shape[1]}, corner cutting "
                                       f"{'allowed' if corner_cutting else 'forbidden'}; "
                                       f"A*: cost {_fmt(out['astar']['cost'])}, "
                                       f"{out['astar']['expansions']} expansions")
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=110)
        return buf.getvalue()


def _task(start: Sequence[int], goal: Sequence[int], optimal: float | None = None
          ) -> dict[str, Any]:
    return {"start": [int(start[0]), int(start[1])], "goal": [int(goal[0]), int(goal[1])],
            "optimal_length": None if optimal is None else _num(optimal)}


def _num(x: float) -> float | None:
    """JSON has no inf: an unreachable cost is null."""
    x = float(x)
    return x if math.isfinite(x) else None


def _ratio(a: float, b: float) -> float | None:
    a, b = float(a), float(b)
    if not (math.isfinite(a) and math.isfinite(b)) or b <= 0:
        return None
    return a / b


def _pct(x: float | None) -> str:
    return "n/a" if x is None else f"{100.0 * x:.1f}%"


def _fmt(x: float | None) -> str:
    return "none" if x is None else f"{x:.2f}"
