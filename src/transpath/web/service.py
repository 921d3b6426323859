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

Every request's work is bounded before it starts (:meth:`Playground.estimate`):
grids up to :data:`MAX_CELLS` cells; a network that runs on the whole grid (cf, h*,
Neural A*'s cost map, and PPM at most one 64 x 64 tile) up to :data:`MAX_TOKENS`
attention tokens; PPM planners on larger grids go through :mod:`transpath.planning.pyramid`
(every network input 64 x 64); searches for exports and task lengths up to
:data:`MAX_SEARCH_CELLS` cells in all. Over the budget: :class:`OverBudget` (HTTP 413).
A request waits at most ``time_limit_s`` for the lock (:class:`Busy`, HTTP 503),
then plans for at most ``time_limit_s``: the limit is checked before each planner
(a planner already running finishes; the budget bounds how long that takes), and the
planners it skips come back with an ``error``.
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

from transpath.algorithms import OFFICIAL_PLANNERS, PLANNER_NAMES, PlannerName
from transpath.errors import TranspathError
from transpath.grid import validate_cell
from transpath.planning.network import DEFAULT_PRECISION

#: Largest grid the playground plans on (cells); the learned planners also refuse a
#: grid whose network pass would not fit in memory.
MAX_CELLS = 1024 * 1024
#: Largest side of a grid (rows or columns).
MAX_SIDE = 2048
#: Largest network pass over a whole grid, in attention tokens (bottleneck cells:
#: ``ceil(H / 8) * ceil(W / 8)`` for the shipped networks, i.e. 256 x 256 cells). Its
#: time and memory grow with the square of the tokens: about 3 s at 1,024 tokens
#: (256 x 256), 13 s at 2,304 (384 x 384) and 43 s at 4,096 (512 x 512) for WA*+CF on
#: one CPU thread of a shared 2-core machine; 213 s and 9.3 GB at 16,384 (1024 x 1024).
MAX_TOKENS = 1024
#: Most cells one request may search for ``.scen`` lengths (sum over its tasks and
#: move rules): 16 A* searches of a 1024 x 1024 grid.
MAX_SEARCH_CELLS = 16 * 1024 * 1024
#: Seconds a request may wait for the planner lock, then plan (see the module doc).
TIME_LIMIT_S = 30.0
#: Hardness of the tasks offered as "TMP test tasks" (the evaluation's threshold).
MIN_HARDNESS = 1.05

#: Display names of the planners.
LABELS: dict[str, str] = {
    "astar": "A*", "jps": "JPS", "wastar": "WA* (w=2)", "wastar-cf": "WA*+CF",
    "wastar-ppm": "WA*+PPM", "focal-ppm": "FS+PPM",
    "gbfs-ppm": "GBFS+PPM", "astar-hl": "A*+HL", "neural-astar": "Neural A*",
}
#: One line per planner family for the page (keys: base names, without ``oracle-``).
DESCRIPTIONS: dict[str, str] = {
    "astar": "A*: expands cells by f = g + octile distance; always optimal, the baseline "
             "every ratio is measured against.",
    "jps": "Jump Point Search: optimal like A*, but expands only jump points (it jumps "
           "along straight and diagonal lines between them); much faster on open maps.",
    "wastar": "Weighted A*: f = g + 2 x octile; fewer expansions, cost at most 2x optimal.",
    "wastar-cf": "WA*+CF (TransPath): f = g + 1.3 x octile / cf, with the correction factor "
                 "cf = octile / h* predicted by the network, averaged with the same "
                 "network's h* head; where the cf says the path is more than twice the "
                 "straight distance, A*+HL's search on that h*. No cost bound.",
    "wastar-ppm": "WA*+PPM: f = g + octile x (2 - PPM): A*'s heuristic on the cells the "
                  "network puts on the path, weighted A*'s (w = 2) off it; cost at most 2x "
                  "optimal.",
    "focal-ppm": "Focal Search: among the cells with f <= 2 x the best f, expands the one "
                 "WA*+PPM would (g + octile x (2 - PPM)), the PPM breaking near-ties; cost "
                 "at most 2x optimal. Above 128 x 128: the paper's order (highest PPM first) "
                 "on the pyramid's PPM.",
    "focal-ppm-paper": "Focal Search (TransPath): among the cells with f <= 2 x the best f, "
                       "expands the one with the highest predicted path probability (PPM); "
                       "cost at most 2x optimal.",
    "gbfs-ppm": "Greedy best-first on the predicted path probability map (PPM): very few "
                "expansions, no cost bound.",
    "astar-hl": "A*+HL: A* with the network's learned cost-to-go h* as the heuristic, "
                "weighted 1.02 (the deeper of nearly tied cells first).",
    "neural-astar": "Neural A*: A* on g plus a learned per-cell cost map (trained through "
                    "differentiable A*).",
    "oracle": "(oracle): the same search on the true map computed from the goal, the "
              "best the network could do.",
    "official": "(official): the TransPath authors' released weights.",
}
#: What each learned map is called in the overlay's colour bar.
OVERLAY_LABELS: dict[str, str] = {"ppm": "path probability (PPM)",
                                  "cf": "correction factor cf = h / h*",
                                  "h": "cost-to-go h*",
                                  "cost": "Neural A* guidance cost"}


def planner_label(name: str) -> str:
    """Human-readable name of a planner (``official-gbfs-ppm`` -> ``GBFS+PPM (official)``)."""
    parsed = PlannerName.parse(name)
    base = parsed.spec.name.removeprefix("oracle-")
    label = LABELS.get(base, base)
    if parsed.spec.oracle:
        label += " (oracle)"
    if parsed.weights == "official":
        label += " (official)"
    return label


def planner_description(name: str) -> str:
    """The page's one-line explanation of a planner."""
    parsed = PlannerName.parse(name)
    base = parsed.spec.name.removeprefix("oracle-")
    text = DESCRIPTIONS.get(base, base)
    if parsed.spec.oracle:
        text += " " + DESCRIPTIONS["oracle"]
    if parsed.weights == "official":
        text += " " + DESCRIPTIONS["official"]
    return text


class OverBudget(TranspathError):
    """A request whose work is over the playground's budget (HTTP 413)."""


class Busy(TranspathError):
    """The planner lock stayed taken for the whole time limit (HTTP 503)."""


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


# --------------------------------------------------------------------------- playground
@dataclass
class PlaygroundConfig:
    """What ``transpath serve`` configures.

    ``weights``: network mode (``ppm``/``cf``/``h``) -> weights file used instead of
    the shipped one. ``data``: a built TMP dataset folder whose test split gives the
    "TMP test task" maps (None: generated TMP-style maps). ``precision``: ``fp32``,
    ``bf16`` or ``auto``. ``device``: torch device (None: CUDA if present, else CPU).
    ``max_cells``, ``max_tokens``, ``max_search_cells``, ``time_limit_s``: the budget
    (see the module doc).
    """

    weights: dict[str, str] = field(default_factory=dict)
    data: str | None = None
    precision: str = DEFAULT_PRECISION
    device: str | None = None
    max_cells: int = MAX_CELLS
    max_tokens: int = MAX_TOKENS
    max_search_cells: int = MAX_SEARCH_CELLS
    time_limit_s: float = TIME_LIMIT_S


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
        self._lock = threading.Lock()  # the search and the networks: one call at a time
        self._load_lock = threading.Lock()  # the planner cache
        self._planners: dict[tuple[str, bool], Any] = {}

    def _locked(self) -> Any:
        """The planner lock as a context manager, waiting at most ``time_limit_s``."""
        limit = self.config.time_limit_s
        lock = self._lock

        class _Held:
            def __enter__(self) -> None:
                if not lock.acquire(timeout=max(0.0, limit)):
                    raise Busy(f"the server is busy: another request held the planners for "
                               f"the whole time limit ({limit:g} s); try again")

            def __exit__(self, *exc: object) -> None:
                lock.release()

        return _Held()

    # ------------------------------------------------------------------ catalogue
    def planners(self) -> list[dict[str, Any]]:
        """Every planner the playground can run: name, label, kind, and why not if not."""
        out = []
        for name in PLANNER_NAMES:
            spec = PlannerName.parse(name).spec
            reason = None
            if spec.learned:
                reason = self._missing_weights(spec.mode)
            out.append({"name": name, "label": planner_label(name),
                        "kind": "oracle" if spec.oracle else
                        ("learned" if spec.learned else "classic"),
                        "map": spec.mode, "available": reason is None, "reason": reason,
                        "description": planner_description(name)})
        for base in OFFICIAL_PLANNERS:
            name = f"official-{base}"
            spec = PlannerName.parse(name).spec
            reason = self._missing_official(spec.mode)
            out.append({"name": name, "label": planner_label(name), "kind": "official",
                        "map": spec.mode, "available": reason is None, "reason": reason,
                        "description": planner_description(name)})
        return out

    def _missing_weights(self, mode: str | None) -> str | None:
        from transpath.planning.network import shipped_weights_path

        if mode in self.config.weights:
            return None
        if not shipped_weights_path(mode).is_file():  # type: ignore[arg-type]
            return f"no shipped {mode} weights in this installation"
        return None

    def _missing_official(self, mode: str | None) -> str | None:
        from transpath.nn.official import official_weights_path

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
        return {"name": name, "grid": grid_to_rows(grid), "tasks": self._lengths(grid, tasks)}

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
                "tasks": self._lengths(grid, self._sample(grid, seed, 4))}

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
                            "tasks": self._lengths(t.grid, [_task(t.start, t.goal,
                                                                  t.optimal_cost)])}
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
                "tasks": self._lengths(grid, self._sample(grid, index, 1,
                                                          min_hardness=MIN_HARDNESS))}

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
        return {"name": map_name, "grid": grid_to_rows(grid),
                "tasks": self._lengths(grid, tasks)}

    def _lengths(self, grid: np.ndarray, tasks: list[dict[str, Any]]) -> list[dict[str, Any]]:
        """Each task's optimal length under both move rules (A*), as ``task["lengths"] =
        {"corner_cutting", "no_corner_cutting"}`` (null: no path), while the searches fit
        ``max_search_cells``; beyond, ``lengths`` is null and only ``optimal_length`` (the
        source's: a ``.scen``'s is without corner cutting) is known."""
        from transpath.search import astar

        if not tasks or 2 * len(tasks) * grid.size > self.config.max_search_cells:
            return [{**t, "lengths": None} for t in tasks]
        out = []
        with self._locked():
            for t in tasks:
                lengths = {}
                for key, cc in (("corner_cutting", True), ("no_corner_cutting", False)):
                    lengths[key] = _num(astar(grid, tuple(t["start"]), tuple(t["goal"]),
                                              corner_cutting=cc).cost)
                out.append({**t, "lengths": lengths})
        return out

    # ------------------------------------------------------------------ planning
    def _planner(self, name: str, corner_cutting: bool) -> Any:
        from transpath.planning.planners import resolve_planner

        key = (name, corner_cutting)
        with self._load_lock:
            if key not in self._planners:
                parsed = PlannerName.parse(name)
                weights = parsed.weights
                if weights is None and parsed.spec.learned:
                    weights = self.config.weights.get(parsed.spec.mode)  # type: ignore[arg-type]
                self._planners[key] = resolve_planner(
                    name, weights, corner_cutting=corner_cutting, device=self.config.device,
                    precision=self.config.precision)
            return self._planners[key]

    def estimate(self, name: str, shape: tuple[int, int], corner_cutting: bool = True
                 ) -> dict[str, Any]:
        """What planner ``name`` would cost on a grid of ``shape``, before running it.

        Returns ``{"cells", "method", "tokens", "attention_bytes"}``: ``method`` is
        ``"search"`` (no network; oracles add a whole-grid ground truth, linear in the
        cells), ``"pyramid"`` (PPM through :mod:`transpath.planning.pyramid`: 64 x 64 network
        inputs) or ``"network"`` (one pass over the whole grid: ``tokens`` bottleneck
        cells, ``attention_bytes`` = tokens**2 x heads x 4 per attention map).
        """
        h, w = int(shape[0]), int(shape[1])
        out: dict[str, Any] = {"cells": h * w, "method": "search", "tokens": 0,
                               "attention_bytes": 0}
        p = self._planner(name, corner_cutting)
        if p.model is None:
            return out
        if p.uses_pyramid((h, w)):
            out["method"] = "pyramid"
            return out
        cfg = p.model.config
        div = int(cfg.divisor)
        tokens = (-(-h // div)) * (-(-w // div)) if getattr(cfg, "n_transformer_blocks", 0) else 0
        out.update(method="network", tokens=tokens,
                   attention_bytes=tokens * tokens * int(getattr(cfg, "n_heads", 1)) * 4)
        return out

    def check_budget(self, name: str, shape: tuple[int, int], corner_cutting: bool = True
                     ) -> None:
        """Raise :class:`OverBudget` when planner ``name`` on ``shape`` is over the budget."""
        h, w = shape
        if h * w > self.config.max_cells:
            raise OverBudget(f"grid: {h} x {w} is larger than the playground's limit "
                             f"({self.config.max_cells:,} cells)")
        est = self.estimate(name, shape, corner_cutting)
        if est["method"] == "network" and est["tokens"] > self.config.max_tokens:
            div = int(self._planner(name, corner_cutting).model.config.divisor)
            side = int(math.isqrt(self.config.max_tokens)) * div
            raise OverBudget(
                f"planner {name}: its network runs on the whole {h} x {w} grid, "
                f"{est['tokens']:,} attention tokens (about "
                f"{est['attention_bytes'] / 2**20:,.0f} MiB per attention map, time growing "
                f"with the square of the tokens); the playground's budget is "
                f"{self.config.max_tokens:,} tokens (about {side} x {side} cells). Use a "
                "smaller map, a classic planner, or a PPM planner (focal-ppm, gbfs-ppm: "
                "large maps go through the pyramid)")

    def plan(self, grid: np.ndarray, start: Sequence[int], goal: Sequence[int],
             planners: Sequence[str], *, corner_cutting: bool = True) -> dict[str, Any]:
        """Run ``planners`` on one task, side by side with A*.

        Returns ``{"shape", "start", "goal", "corner_cutting", "astar", "results"}``;
        each result has ``planner``, ``label``, ``weights``, ``found``, ``cost``,
        ``expansions``, ``cost_ratio`` and ``expansions_ratio`` (to A*), ``optimal``,
        ``path`` ([[row, col], ...]), ``expanded`` (packed mask), ``overlay``
        (the per-cell map the search used, or None), ``network_ms`` (None for a
        planner without a network), ``search_ms``, ``wall_ms`` and ``error``: None, or
        why this planner gave no result (e.g. an oracle's ground truth on an unreachable
        goal, or the time limit) -- the other planners' results still come back.
        Raises :class:`OverBudget` before any work when a planner is over the budget.
        """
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
        s = validate_cell(grid, start, "start")
        t = validate_cell(grid, goal, "goal")
        for n in names:
            self.check_budget(n, (h, w), corner_cutting)
        with self._locked():
            deadline = time.perf_counter() + self.config.time_limit_s
            astar = self._planner("astar", corner_cutting).plan(grid, s, t)
            results = []
            for n in names:
                if time.perf_counter() > deadline:
                    results.append(_failed(n, f"skipped: the request's time limit "
                                              f"({self.config.time_limit_s:g} s) was reached"))
                    continue
                try:
                    results.append(self._plan_one(n, grid, s, t, astar, corner_cutting))
                except (TranspathError, MemoryError) as e:
                    msg = str(e) if isinstance(e, TranspathError) else "out of memory"
                    results.append(_failed(n, msg))
        return {"shape": [h, w], "start": list(s), "goal": list(t),
                "corner_cutting": bool(corner_cutting),
                "astar": {"found": bool(astar.found), "cost": _num(astar.cost),
                          "expansions": int(astar.expansions)},
                "results": results}

    def _plan_one(self, n: str, grid: np.ndarray, s: tuple[int, int], t: tuple[int, int],
                  astar: Any, corner_cutting: bool) -> dict[str, Any]:
        """One planner's result (see :meth:`plan`); the caller holds the lock."""
        from transpath.planning.network import check_network_memory
        from transpath.planning.planners import REL_TOL

        p = self._planner(n, corner_cutting)
        mode = p.mode
        if p.model is not None:
            check_network_memory(p.model.config, *grid.shape)
        elif mode is not None and not astar.found:
            return _failed(n, "no ground truth: the goal cannot be reached from the start")
        t0 = time.perf_counter()
        r = p.plan(grid, s, t, return_expanded=True)
        wall = 1000.0 * (time.perf_counter() - t0)
        return {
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
            "network_ms": round(float(r.network_ms), 3) if p.model is not None else None,
            "search_ms": round(float(r.search_ms), 3),
            "wall_ms": round(wall, 3),
            "error": None,
        }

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
        if len(tasks) * grid.size > self.config.max_search_cells:
            raise OverBudget(f"tasks: {len(tasks)} A* searches of a {h} x {w} grid are over "
                             f"the playground's budget ({self.config.max_search_cells:,} "
                             "cells searched per request); export fewer tasks at a time")
        entries = []
        with self._locked():
            for i, task in enumerate(tasks):
                s = validate_cell(grid, task.get("start"), f"tasks[{i}].start")
                t = validate_cell(grid, task.get("goal"), f"tasks[{i}].goal")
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
            if r["error"]:
                title = f"{r['label']}\n{_short(r['error'])}"
            elif r["found"]:
                title = (f"{r['label']}\ncost {r['cost']:.2f} ({_pct(r['cost_ratio'])} of A*), "
                         f"{r['expansions']} exp ({_pct(ratio)})")
            else:
                title = f"{r['label']}\nno path, {r['expansions']} exp"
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


def _failed(name: str, error: str) -> dict[str, Any]:
    """The result of a planner that gave none (see :meth:`Playground.plan`)."""
    return {"planner": name, "label": planner_label(name), "weights": None, "found": False,
            "cost": None, "expansions": 0, "cost_ratio": None, "expansions_ratio": None,
            "optimal": False, "path": [], "expanded": None, "overlay": None,
            "network_ms": None, "search_ms": None, "wall_ms": None, "error": error}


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


def _short(text: str, n: int = 48) -> str:
    return text if len(text) <= n else text[: n - 3] + "..."


def _pct(x: float | None) -> str:
    return "n/a" if x is None else f"{100.0 * x:.1f}%"


def _fmt(x: float | None) -> str:
    return "none" if x is None else f"{x:.2f}"
