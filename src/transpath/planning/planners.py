"""Planners: a search algorithm plus (optionally) a learned or ground-truth per-cell map.

A :class:`Planner` is named like the ``transpath`` CLI names it:

=====================  =======================================  ===========  ========
name                   search                                   per-cell map bound
=====================  =======================================  ===========  ========
``astar``              A*, f = g + octile                       --           1x
``jps``                Jump Point Search (expansions: jump      --           1x
                       points; the cost of A*)
``wastar``             weighted A*, f = g + 2 * octile          --           2x
``wastar-cf``          WA*+CF, f = g + 1.3 octile / cf; on the  cf (network) --
                       shipped field network f = g + 1.3 x the
                       mean of octile / cf and the h head
                       (:func:`cf_h_map`), and where the cf says
                       the path winds more than 2x the octile
                       distance A*+HL's search on the h head
                       (:func:`cf_hard`); ``wastar-cf-w1``:
                       unweighted
``wastar-ppm``         WA*+PPM, f = g + octile * (2 - PPM):     PPM          2x
                       A*'s heuristic on the predicted path,
                       WA*'s (w = 2) off it (:func:`ppm_cf`)
``focal-ppm``          Focal Search w = 2, FOCAL in the order   PPM          2x
                       of WA*+PPM's f (:func:`focal_fhat_map`;
                       ``focal-ppm-paper``: max PPM first)
``gbfs-ppm``           GBFS: max PPM first, smaller f on ties   PPM          --
``astar-hl``           A*+HL, f = g + 1.02 h (learned h*;       h*           --
                       ``astar-hl-w1``: f = g + h)
``neural-astar``       Neural A*: A*, g summing move + cost     cost         --
                       map per cell, f = g + octile
``oracle-<learned>``   the same search on the **ground-truth** map (cf, PPM, h*)
``focal``, ``gbfs``    Focal Search (w = 2), GBFS on the goal   goal         2x, --
                       closeness (the negated octile distance;  closeness
                       no network)
``dijkstra``           a full single-source Dijkstra            --           1x
``theta``              Theta* (any-angle; turning points)       --           1x
``jps_plus``           JPS on a jump table built once per map   --           1x
=====================  =======================================  ===========  ========

The last four rows are the other classic algorithms of ``transpath solve`` (not among
:data:`PLANNER_NAMES`, the planners evaluated by default). ``wastar``, ``wastar-cf``, ``wastar-ppm``, ``focal-ppm``,
``astar-hl``, their ``oracle-`` rows and ``focal`` take a ``-w<weight>`` suffix (``focal-ppm-w4`` is
Focal Search with w = 4, the paper's ablation); the bound is then that weight. Names,
weights and the ``official-`` / ``@FILE`` forms are parsed by
:mod:`transpath.algorithms` (:func:`planner_spec`, :class:`PlannerName`). Grids are 2-D
``bool`` arrays indexed (row, col), True = blocked; start and goal are (row, col) cells.

Networks (:class:`transpath.nn.model.TransPathNet`) run once per batch of tasks (on
CUDA when available, else the CPU), the compiled search once per task through
:func:`transpath.search.search_batch`. Grids whose size the network cannot take
(height/width not a multiple of ``2 ** n_downsample``) are padded at the bottom and
right with blocked cells for the network only; the padding cannot change a path,
and the prediction is cropped back. Oracle planners compute the ground truth with
:func:`transpath.data.groundtruth.task_ground_truth` unless it is passed in ``maps``;
their PPM is the training target (values below 0.95 set to 0).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from transpath.algorithms import (  # noqa: F401 - the names' vocabulary, re-exported
    CF_HARD,
    CF_WEIGHT,
    FOCAL_DETOUR,
    FOCAL_PPM,
    FOCAL_PPM_SURE,
    FOCAL_SURE_AMBIGUITY,
    HL_WEIGHT,
    OFFICIAL_PLANNERS,
    ORACLE_MAPS,
    PLANNER_NAMES,
    PLANNERS,
    PlannerName,
    PlannerSpec,
    planner_spec,
)
from transpath.errors import TranspathError, UnreachableGoalError
from transpath.grid import SQRT2, octile
from transpath.planning.network import (
    DEFAULT_PRECISION,
    INFERENCE_PRECISIONS,
    NetworkRunner,
    check_device,
    default_device,
    load_planner_model,
    resolve_precision,
    serves_mode,
)
from transpath.search import SearchResult

#: Relative tolerance of "optimal found" and bound checks.
REL_TOL = 1e-6


@dataclass(frozen=True)
class PlanResult(SearchResult):
    """Outcome of one planned task: a :class:`~transpath.search.SearchResult` (``found``,
    ``path`` (K, 2) int64 (row, col), ``cost`` (inf if not found), ``expansions``,
    ``expanded`` (H, W) bool or None) plus the per-cell map the search used and the
    time it took.

    ``predicted``: (H, W) float32 map (PPM, cf or h* in cost units; ground truth for
    oracle planners) or None; ``network_ms``: this task's share of the network time
    of its batch (0 without a network; on maps larger than one network tile it is the
    whole guidance time of :mod:`transpath.planning.pyramid`: network, pooling, stitching and
    coarse routes); ``search_ms``: its share of the compiled batch search's CPU time.
    ``guide_expansions``: the expansions of the pyramid's coarse-level route searches
    (0 otherwise); they are included in ``expansions``. ``fallback``: the learned search
    ran out of its safeguard budget (:mod:`transpath.planning.safeguard`) and A* planned the task;
    ``expansions`` then counts both searches.
    """

    predicted: np.ndarray | None = None
    network_ms: float = 0.0
    search_ms: float = 0.0
    guide_expansions: int = 0
    fallback: bool = False


def _as_cells(a: Any, n: int, name: str) -> np.ndarray:
    arr = np.asarray(a)
    if arr.ndim == 1 and n == 1:
        arr = arr[None]
    if arr.shape != (n, 2) or not np.issubdtype(arr.dtype, np.integer):
        raise TranspathError(f"{name}: expected ({n}, 2) integer (row, col) cells, got shape "
                             f"{arr.shape} dtype {arr.dtype}")
    return arr.astype(np.int64)


def _expanded_flags(return_expanded: bool | Sequence[bool], n: int) -> np.ndarray:
    """``return_expanded`` as one flag per task."""
    if isinstance(return_expanded, (bool, np.bool_)):
        return np.full(n, bool(return_expanded))
    flags = np.asarray(return_expanded, dtype=bool)
    if flags.shape != (n,):
        raise TranspathError(f"return_expanded: expected a flag or {n} flags, got shape "
                             f"{flags.shape}")
    return flags


def _as_grids(grids: Any) -> list[np.ndarray]:
    from transpath.grid import validate_grid

    if isinstance(grids, np.ndarray) and grids.ndim == 3:
        return [validate_grid(g, f"grids[{i}]") for i, g in enumerate(grids)]
    if isinstance(grids, np.ndarray) and grids.ndim == 2:
        raise TranspathError("grids: expected (N, H, W) or a list of grids; use plan() for one")
    return [validate_grid(g, f"grids[{i}]") for i, g in enumerate(grids)]


def ppm_cf(ppm: np.ndarray, weight: float) -> np.ndarray:
    """WA*+PPM's search map: the cf of :func:`transpath.search.search_batch`'s ``wastar_cf``
    (f = g + octile / cf) that makes f = g + octile * (w - (w - 1) * PPM), i.e.
    cf = 1 / (w - (w - 1) * PPM), PPM clipped to [0, 1]. A cell the network puts on the
    path (PPM 1) keeps A*'s heuristic, one it rules out (PPM 0) gets weighted A*'s
    ``weight`` x octile, so the heuristic is at most ``weight`` x octile and the cost at
    most ``weight`` x optimal. ``ppm``: (H, W) float; returns float32 (H, W) in
    [1 / weight, 1]."""
    p = np.clip(np.asarray(ppm, dtype=np.float64), 0.0, 1.0)
    return (1.0 / (float(weight) - (float(weight) - 1.0) * p)).astype(np.float32)


def octile_to(shape: tuple[int, int], cell: Sequence[int]) -> np.ndarray:
    """The octile distance of every cell of a ``shape`` grid to ``cell`` (row, col),
    obstacles ignored; float32 (H, W)."""
    dr = np.abs(np.arange(shape[0], dtype=np.float32)[:, None] - np.float32(cell[0]))
    dc = np.abs(np.arange(shape[1], dtype=np.float32)[None, :] - np.float32(cell[1]))
    return np.maximum(dr, dc) + np.float32(SQRT2 - 1.0) * np.minimum(dr, dc)


def detour(shape: tuple[int, int], start: Sequence[int], goal: Sequence[int]) -> np.ndarray:
    """How far each cell of a ``shape`` grid lies off the straight route from ``start`` to
    ``goal`` (row, col), obstacles ignored: (octile(start, c) + octile(c, goal) -
    octile(start, goal)) / max(octile(start, goal), 1). 0 on the cells of an octile-shortest
    route between them, 2 on a cell as far again behind the start; float32 (H, W)."""
    base = np.float32(max(octile(start, goal), 1.0))
    out = octile_to(shape, start)
    out += octile_to(shape, goal)
    out -= np.float32(octile(start, goal))
    out /= base
    return out


def detour_score(ppm: np.ndarray, start: Sequence[int], goal: Sequence[int],
                 weight: float = FOCAL_DETOUR) -> np.ndarray:
    """``ppm - weight * detour(ppm.shape, start, goal)``, the near-tie term of FS+PPM's order
    (:data:`~transpath.algorithms.FOCAL_DETOUR`): the PPM decides, and among cells of nearly
    the same PPM the one nearer the straight route goes first. ``ppm``: (H, W) float;
    returns float32 (H, W)."""
    out = detour(np.shape(ppm), start, goal)
    out *= np.float32(-weight)
    out += np.asarray(ppm, dtype=np.float32)
    return out


def ppm_ambiguity(ppm: np.ndarray, grid: np.ndarray | None = None) -> float:
    """The share of ``grid``'s free cells (all cells when None) whose PPM is neither near 0
    nor near 1 (0.1 < PPM < 0.9): small where the network is sure of its path. ``ppm``:
    (H, W) float; ``grid``: (H, W) bool, True = blocked."""
    p = np.asarray(ppm, dtype=np.float32)
    if grid is not None:
        p = p[~np.asarray(grid, dtype=bool)]
    if p.size == 0:
        return 0.0
    return float(((p > 0.1) & (p < 0.9)).mean())


def focal_ppm_weight(ppm: np.ndarray, grid: np.ndarray | None = None) -> float:
    """The near-tie weight c of FS+PPM's order for one task
    (:data:`~transpath.algorithms.FOCAL_PPM_SURE` where :func:`ppm_ambiguity` is at most
    :data:`~transpath.algorithms.FOCAL_SURE_AMBIGUITY`, else
    :data:`~transpath.algorithms.FOCAL_PPM`)."""
    return FOCAL_PPM_SURE if ppm_ambiguity(ppm, grid) <= FOCAL_SURE_AMBIGUITY else FOCAL_PPM


def focal_fhat_map(ppm: np.ndarray, start: Sequence[int], goal: Sequence[int],
                   weight: float, ppm_weight: float = FOCAL_PPM) -> np.ndarray:
    """FS+PPM's FOCAL order as the ``score`` of the ``focal_fhat`` search (FOCAL in the order
    of f - score, f = g + octile): f - score = g + octile x (w - (w - 1) x PPM) -
    ``ppm_weight`` x L x :func:`detour_score`, L = octile(start, goal)
    (:func:`focal_ppm_weight` picks it per task). So FOCAL takes WA*+PPM's choice
    (:func:`ppm_cf`: A*'s heuristic on the cells the network puts on the path, weighted A*'s
    off them), the PPM and the straight route breaking near-ties; Focal Search's bound
    (``weight``) holds whatever the order. ``ppm``: (H, W) float, clipped to [0, 1];
    ``start`` / ``goal`` (row, col); returns float32 (H, W)."""
    p = np.clip(np.asarray(ppm, dtype=np.float32), 0.0, 1.0)
    out = detour_score(p, start, goal)
    out *= np.float32(ppm_weight * max(octile(start, goal), 1.0))
    out -= np.float32(float(weight) - 1.0) * (np.float32(1.0) - p) * octile_to(p.shape, goal)
    return out


def cf_hard(cf: np.ndarray, start: Sequence[int]) -> bool:
    """WA*+CF's hard-task rule (:data:`transpath.algorithms.CF_HARD`): whether the ``cf``
    map ((H, W) float, h / h* in (0, 1]) says the path from ``start`` (row, col) is more
    than ``CF_HARD`` times the octile distance (1 / cf[start] > CF_HARD). There the cf is
    least precise and WA*+CF searches on the network's h head instead."""
    return float(cf[int(start[0]), int(start[1])]) * CF_HARD < 1.0


def cf_h_map(cf: np.ndarray, h: np.ndarray, goal: Sequence[int], weight: float) -> np.ndarray:
    """WA*+CF's heuristic from both heads of the field network, for the ``astar_heuristic``
    search: ``weight`` x the mean of the cf head's estimate of h*, octile / cf (``cf``
    floored at :data:`transpath.search.CF_FLOOR`), and the h head's ``h`` (cells); float32,
    the shape of ``cf``. The two heads' errors partly cancel (measured, session 18: TMP
    validation 20.5% -> 20.0% of A*'s expansions at 100.86% -> 100.67% cost)."""
    from transpath.grid import octile_map
    from transpath.search import CF_FLOOR

    oc = octile_map(cf.shape, goal)
    est = oc / np.maximum(np.asarray(cf, np.float64), CF_FLOOR)
    return (float(weight) * 0.5 * (est + np.asarray(h, np.float64))).astype(np.float32)


def search_maps(spec: PlannerSpec, maps: Sequence[np.ndarray], starts: np.ndarray,
                goals: np.ndarray, pyramid: Sequence[bool] | None = None,
                grids: Sequence[np.ndarray] | None = None) -> list[np.ndarray]:
    """The maps the search of planner ``spec`` runs on, from its per-cell maps (the
    network's or the ground truth's) for the tasks ``starts`` / ``goals`` ((N, 2) row, col):
    :func:`ppm_cf` for WA*+PPM, the maps times the weight for A*+HL (divided by it for
    WA*+CF's cf), :func:`focal_fhat_map`
    for FS+PPM (``PlannerKind.transform``; its weight c per task from the PPM on ``grids``'
    free cells, :func:`focal_ppm_weight`), else the maps themselves. ``pyramid``: per task,
    whether its PPM came from :mod:`~transpath.planning.pyramid`; a planner with a
    ``pyramid_algorithm`` (FS+PPM) searches that one as it is (:func:`search_algorithms`)."""
    kind = PLANNERS[spec.base]
    if kind.transform == "ppm-cf":
        return [ppm_cf(m, spec.weight) for m in maps]
    if kind.transform == "fhat":
        plain = _pyramid_flags(spec, pyramid, len(maps))
        gl = [None] * len(maps) if grids is None else list(grids)
        return [m if p else focal_fhat_map(m, s, t, spec.weight, focal_ppm_weight(m, g))
                for m, s, t, p, g in zip(maps, starts, goals, plain, gl, strict=True)]
    if kind.transform == "scale" and spec.weight != 1.0:
        return [(np.asarray(m, dtype=np.float32) * np.float32(spec.weight)) for m in maps]
    if kind.transform == "cf-scale" and spec.weight != 1.0:
        return [(np.asarray(m, dtype=np.float32) / np.float32(spec.weight)) for m in maps]
    return list(maps)


def _pyramid_flags(spec: PlannerSpec, pyramid: Sequence[bool] | None, n: int) -> list[bool]:
    """Per task, whether it searches with the planner's ``pyramid_algorithm``."""
    if PLANNERS[spec.base].pyramid_algorithm is None or pyramid is None:
        return [False] * n
    return [bool(p) for p in pyramid]


def search_algorithms(spec: PlannerSpec, pyramid: Sequence[bool] | None, n: int) -> list[str]:
    """The algorithm each of ``n`` tasks of planner ``spec`` searches with: its own, or on a
    PPM from the pyramid (``pyramid``: per task) its ``PlannerKind.pyramid_algorithm``. FS+PPM
    searches the pyramid's PPM in the paper's order (the PPM first, then f): that PPM has
    plateaus (its tube, whole windows) along the coarse route, which A*'s order inside FOCAL
    follows and WA*+PPM's f would not (measured, session 17: on the suite's 128x128 classes,
    the paper's order 77.2% of A*'s expansions on maze@128, WA*+PPM's f 119%; session 15, the
    detour: 147%)."""
    other = PLANNERS[spec.base].pyramid_algorithm
    return [other if p else spec.algorithm  # type: ignore[misc]
            for p in _pyramid_flags(spec, pyramid, n)]


def ground_truth_map(mode: str, *, ppm: np.ndarray | None = None, cf: np.ndarray | None = None,
                     hstar: np.ndarray | None = None, threshold: float = 0.95) -> np.ndarray:
    """The oracle map of ``mode`` from ground truth, as the search gets it; float32 (H, W).

    ``ppm``: values below ``threshold`` set to 0 (the training target); ``cf`` as is;
    ``hstar``: cost-to-go, infinite values (blocked/unreachable cells, never reached
    by a search that can reach the goal) set to 0.
    """
    if mode == "ppm":
        if ppm is None:
            raise TranspathError("ground truth: ppm map required")
        a = np.asarray(ppm, dtype=np.float32).copy()
        a[a < threshold] = 0.0
        return a
    if mode == "cf":
        if cf is None:
            raise TranspathError("ground truth: cf map required")
        return np.asarray(cf, dtype=np.float32)
    if mode == "h":
        if hstar is None:
            raise TranspathError("ground truth: hstar map required")
        a = np.asarray(hstar, dtype=np.float64)
        return np.where(np.isfinite(a), a, 0.0).astype(np.float32)
    raise TranspathError(f"mode: expected ppm, cf or h, got {mode!r}")


class Planner:
    """A named planner (see the module docstring); optionally holding a network.

    ``Planner(name, model=None, weight=None, corner_cutting=True, device=None,
    precision='fp32', batch_size=64)``: ``model`` is a
    :class:`~transpath.nn.model.TransPathNet` of the planner's mode (required for the
    learned planners ``wastar-cf``, ``wastar-ppm``, ``focal-ppm``, ``gbfs-ppm``, ``astar-hl``,
    ``neural-astar``; use
    :meth:`from_pretrained` to load one). ``weight`` overrides the weight of a weighted
    planner (``wastar``, ``wastar-ppm``, ``focal-ppm``, ``astar-hl``, ``focal``). ``corner_cutting``: the move rule (True: the paper's,
    only a diagonal move's target must be free). ``device``: torch device (None:
    CUDA if available, else CPU). ``precision``: ``'fp32'`` or ``'bf16'`` (autocast;
    ``'auto'`` = bf16 where supported, see :func:`resolve_precision`).
    ``batch_size``: tasks per network call (fewer on grids larger than 64x64, so that
    one call never holds more cells than ``batch_size`` 64x64 grids).
    ``channels_last``: run the network in channels-last memory format (None: on the
    CPU only, where it is ~1.4x faster; benchmarks/planner_inference.py).
    PPM planners (wastar-ppm, focal-ppm, gbfs-ppm) guide grids larger than
    :attr:`native_side` on a side (64; for the planners of ``pyramid.native_planners``,
    gbfs-ppm, wastar-ppm and focal-ppm, the largest map side the weights were trained on, at most 256)
    through :mod:`transpath.planning.pyramid` (every network input 64x64, bounded memory);
    ``pyramid``: a :class:`~transpath.planning.pyramid.PyramidConfig` (None: the defaults).
    ``engine``: ``'torch'`` (default), ``'openvino'``, ``'onnxruntime'`` or ``'auto'`` (the
    fastest installed; :mod:`transpath.nn.engines`, which says why torch is the default;
    CPU only, the network exported to ONNX on first use).
    ``safeguard``: learned planners stop after an expansion budget and fall back to A*
    (:mod:`transpath.planning.safeguard`; default on; ``PlanResult.fallback`` says when).
    """

    def __init__(self, name: str, model: Any = None, *, weight: float | None = None,
                 corner_cutting: bool = True, device: str | None = None,
                 precision: str = DEFAULT_PRECISION, batch_size: int = 64,
                 channels_last: bool | None = None,
                 weights_source: str | None = None,
                 weights_metadata: dict[str, Any] | None = None,
                 pyramid: Any = None, engine: str = "torch", safeguard: bool = True):
        from transpath.nn.engines import check_engine, resolve_engine

        self.spec = planner_spec(name, weight)
        self.safeguard = bool(safeguard)
        self.engine = check_engine(engine)
        self.net: NetworkRunner | None = None  # the network side (learned planners only)
        from transpath.planning.pyramid import PyramidConfig

        self.pyramid = pyramid if pyramid is not None else PyramidConfig()
        self._pyramid_cache: Any = None  # pyramid.PyramidCache, made on first use
        if int(batch_size) < 1:
            raise TranspathError(f"batch_size: must be >= 1, got {batch_size}")
        self.corner_cutting = bool(corner_cutting)
        # a planner without a network keeps the precision it was given (reported only)
        self._precision = resolve_precision(precision) if precision == "auto" else precision
        if self._precision not in ("fp32", "bf16"):
            raise TranspathError(f"precision: expected one of {', '.join(INFERENCE_PRECISIONS)}, "
                                 f"got {precision!r}")
        self.batch_size = int(batch_size)
        self.weights_source = weights_source
        self.weights_metadata = dict(weights_metadata or {})
        if self.spec.learned:
            if model is None:
                raise TranspathError(
                    f"planner {self.spec.name!r} needs a {self.spec.mode!r} network: pass "
                    f"model=... or use Planner.from_pretrained({self.spec.name!r}, weights=...)")
            got = getattr(getattr(model, "config", None), "mode", None)
            if not serves_mode(got, self.spec.mode):
                raise TranspathError(f"planner {self.spec.name!r} needs a {self.spec.mode!r} "
                                     f"network, got one for {got!r}")
            device = device or default_device()
            check_device(device)
            self.engine = resolve_engine(self.engine, str(device))
            if self.engine != "torch" and str(device) != "cpu":
                raise TranspathError(f"engine {self.engine}: runs on the CPU only "
                                     f"(device {device!r}); use engine='torch'")
            self.net = NetworkRunner(
                model, device=device, precision=resolve_precision(precision, device),
                batch_size=self.batch_size, engine=self.engine,
                channels_last=(not str(device).startswith("cuda")
                               if channels_last is None else bool(channels_last)))
        elif model is not None:
            raise TranspathError(f"planner {self.spec.name!r} uses no network; drop the model")
        else:
            self.engine = "torch" if self.engine == "auto" else self.engine

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_pretrained(cls, name: str, weights: str | Path | None = None,
                        device: str | None = None, **kwargs: Any) -> Planner:
        """Build planner ``name`` with its network loaded.

        ``weights``: None = the weights shipped with the package
        (``transpath/pretrained/``: the PPM planners use ppm.safetensors, or
        ppm_nocc.safetensors without corner cutting; wastar-cf and astar-hl field.safetensors;
        neural-astar neural_astar.safetensors), ``"official"`` = the official TransPath
        weights (ppm and cf only), or a path to a ``.safetensors`` file. Planners
        without a network ignore ``weights=None`` and reject anything else.
        ``kwargs`` go to :class:`Planner`.
        """
        spec = planner_spec(name, kwargs.get("weight"))
        if not spec.learned:
            if weights is not None:
                raise TranspathError(f"planner {spec.name!r} uses no network; drop --weights")
            return cls(name, device=device, **kwargs)
        model, meta, source = load_planner_model(  # type: ignore[arg-type]
            spec.mode, weights, corner_cutting=bool(kwargs.get("corner_cutting", True)))
        return cls(name, model, device=device, weights_source=source, weights_metadata=meta,
                   **kwargs)

    # ------------------------------------------------------------------ properties
    @property
    def name(self) -> str:
        """The canonical planner name."""
        return self.spec.name

    @property
    def mode(self) -> str | None:
        """Per-cell map kind the search uses ('ppm', 'cf', 'h') or None."""
        return self.spec.mode

    @property
    def model(self) -> Any:
        """The network (a :class:`~transpath.nn.model.TransPathNet`), None without one."""
        return None if self.net is None else self.net.model

    @property
    def device(self) -> str | None:
        """The network's torch device, None without a network."""
        return None if self.net is None else self.net.device

    @property
    def precision(self) -> str:
        """The network's precision, 'fp32' or 'bf16' (resolved from 'auto')."""
        return self._precision if self.net is None else self.net.precision

    @property
    def channels_last(self) -> bool:
        """Whether the network runs in channels-last memory format."""
        return False if self.net is None else self.net.channels_last

    def __repr__(self) -> str:
        src = f", weights={self.weights_source!r}" if self.weights_source else ""
        return f"Planner({self.name!r}{src}, corner_cutting={self.corner_cutting})"

    # ------------------------------------------------------------------ network
    def _predict_same_shape(self, grids: np.ndarray, starts: np.ndarray, goals: np.ndarray
                            ) -> tuple[np.ndarray, float]:
        """Predict for (N, H, W) grids of one shape; returns (maps, seconds)."""
        assert self.net is not None and self.mode is not None
        return self.net.predict(self.mode, grids, starts, goals)

    def clear_cache(self) -> None:
        """Drop what this planner keeps for planning on a map again (the pyramid's block
        graphs, pooled levels and level arrays) and this thread's search buffers."""
        from transpath.search import release_buffers

        self._pyramid_cache = None
        release_buffers()

    @property
    def native_side(self) -> int:
        """The largest map side the PPM network guides whole (larger maps go through
        :mod:`transpath.planning.pyramid`): ``pyramid.native`` if set, else, for the
        planners of ``pyramid.native_planners`` (GBFS+PPM, WA*+PPM, FS+PPM), the largest map side the weights
        were trained on (their ``train_map_sizes`` metadata; 64 when they do not say),
        never less than ``pyramid.tile``."""
        from transpath.planning.pyramid import native_side

        return native_side(self.pyramid, self.weights_metadata, self.spec.base)

    def uses_pyramid(self, shape: tuple[int, int]) -> bool:
        """Whether this planner guides a grid of ``shape`` with :mod:`transpath.planning.pyramid`."""
        from transpath.planning.pyramid import needs_pyramid

        return self.mode == "ppm" and needs_pyramid(shape, self.native_side)

    def predict_timed(self, glist: list[np.ndarray], starts: np.ndarray, goals: np.ndarray
                      ) -> tuple[list[np.ndarray], float, np.ndarray]:
        """(maps, network seconds, guide expansions per task) for N tasks: ``glist`` a list
        of validated grids, ``starts``/``goals`` (N, 2) int64 (see :meth:`predict`)."""
        from transpath.planning.pyramid import PyramidCache, pyramid_ppm

        groups: dict[tuple[int, int], list[int]] = {}
        large: list[int] = []
        for i, g in enumerate(glist):
            if self.uses_pyramid(g.shape):
                large.append(i)
            else:
                groups.setdefault(g.shape, []).append(i)
        maps: list[np.ndarray | None] = [None] * len(glist)
        guide = np.zeros(len(glist), dtype=np.int64)
        seconds = 0.0
        for idx in groups.values():
            sub = np.stack([glist[i] for i in idx])
            m, s = self._predict_same_shape(sub, starts[idx], goals[idx])
            seconds += s
            for j, i in enumerate(idx):
                maps[i] = m[j]
        if large:
            t0 = time.perf_counter()

            def predict(g: np.ndarray, s: np.ndarray, t: np.ndarray) -> np.ndarray:
                return self._predict_same_shape(g, s, t)[0]

            if self._pyramid_cache is None:
                self._pyramid_cache = PyramidCache(tile=self.pyramid.tile)
            m, exps = pyramid_ppm([glist[i] for i in large], starts[large], goals[large],
                                  predict, self.pyramid, map_corner_cutting=self.corner_cutting,
                                  cache=self._pyramid_cache)
            seconds += time.perf_counter() - t0
            for j, i in enumerate(large):
                maps[i] = m[j]
                guide[i] = exps[j]
        return maps, seconds, guide  # type: ignore[return-value]

    def predict(self, grids: np.ndarray | Sequence[np.ndarray], starts: np.ndarray,
                goals: np.ndarray) -> np.ndarray | list[np.ndarray]:
        """Run the network: the per-cell maps of N tasks.

        ``grids``: (N, H, W) bool (True = blocked) or a list of 2-D grids;
        ``starts``/``goals``: (N, 2) int (row, col). Returns float32 maps aligned with
        the grids -- PPM in [0, 1] (focal-ppm, gbfs-ppm), cf in [0, 1] (wastar-cf) or
        h* in cost units (astar-hl: prediction times ``h_scale``) -- as an (N, H, W)
        array for an array input, else a list. Learned planners only.
        """
        if not self.spec.learned:
            raise TranspathError(f"planner {self.name!r} has no network to predict with")
        glist = _as_grids(grids)
        n = len(glist)
        s = _as_cells(starts, n, "starts")
        t = _as_cells(goals, n, "goals")
        maps, _, _ = self.predict_timed(glist, s, t)
        if isinstance(grids, np.ndarray):
            return np.stack(maps) if maps else np.zeros((0, *grids.shape[1:]), np.float32)
        return maps

    def ground_truth(self, grids: np.ndarray | Sequence[np.ndarray], starts: np.ndarray,
                     goals: np.ndarray, *, unreachable_ok: bool = False) -> list[np.ndarray]:
        """Ground-truth maps of N tasks for this planner's mode (see :func:`ground_truth_map`).

        Uses the planner's corner-cutting rule. A goal unreachable from its start raises
        :class:`~transpath.errors.UnreachableGoalError`, or with ``unreachable_ok`` gets
        an all-zero map (a search on it then reports no path, as every planner does).
        """
        from transpath.data.groundtruth import task_ground_truth

        if self.mode not in ORACLE_MAPS:
            raise TranspathError(f"planner {self.name!r} uses no map with a ground truth")
        glist = _as_grids(grids)
        n = len(glist)
        s = _as_cells(starts, n, "starts")
        t = _as_cells(goals, n, "goals")
        out = []
        for i in range(n):
            try:
                gt = task_ground_truth(glist[i], s[i], t[i], corner_cutting=self.corner_cutting)
            except UnreachableGoalError:
                if not unreachable_ok:
                    raise
                out.append(np.zeros(glist[i].shape, dtype=np.float32))
                continue
            out.append(ground_truth_map(self.mode, ppm=gt.ppm, cf=gt.cf, hstar=gt.hstar))
        return out

    # ------------------------------------------------------------------ planning
    def plan_batch(self, grids: np.ndarray | Sequence[np.ndarray], starts: np.ndarray,
                   goals: np.ndarray, maps: np.ndarray | Sequence[np.ndarray] | None = None, *,
                   return_expanded: bool | Sequence[bool] = False,
                   guide_expansions: Sequence[int] | None = None) -> list[PlanResult]:
        """Plan N tasks: the network once per batch, then the compiled search per task.

        ``grids``: (N, H, W) bool (True = blocked) or a list of 2-D grids (sizes may
        differ); ``starts``/``goals``: (N, 2) int (row, col). ``maps``: optional
        per-task maps in the planner's domain (PPM, cf, or h* in cost units) used
        instead of the network's prediction (learned planners) or of the computed
        ground truth (oracle planners; WA*+CF's hard tasks, :func:`cf_hard` on the cf maps,
        still take the network's h head); ``guide_expansions``: the coarse-route expansions
        that produced those maps (added to each result's expansions). ``return_expanded``:
        fill each result's expanded mask, or, given one flag per task, only those
        tasks'. Returns one :class:`PlanResult` per task (``predicted``: None for the
        goal-closeness planners ``focal`` and ``gbfs``, whose map is not learned).
        """
        from transpath.search import WEIGHTED, chunk_ranges, goal_closeness

        glist = _as_grids(grids)
        n = len(glist)
        if n == 0:
            return []
        s = _as_cells(starts, n, "starts")
        t = _as_cells(goals, n, "goals")
        want = _expanded_flags(return_expanded, n)
        net_s = 0.0
        guide = np.zeros(n, dtype=np.int64)
        if guide_expansions is not None:
            if len(guide_expansions) != n:
                raise TranspathError(f"guide_expansions: expected {n} counts, got "
                                     f"{len(guide_expansions)}")
            guide = np.asarray(guide_expansions, dtype=np.int64)
        shown = self.mode != "goal"  # a computed map is not returned as a prediction
        hlist: list[np.ndarray] = []  # WA*+CF on a field network: the h head's maps
        if self.mode is None:
            mlist = None
        elif maps is not None:
            if len(maps) != n:
                raise TranspathError(f"maps: expected {n} maps, got {len(maps)}")
            mlist = [np.asarray(m, dtype=np.float32) for m in maps]
        elif self.mode == "goal":
            mlist = [goal_closeness(g.shape, t[i]) for i, g in enumerate(glist)]
        elif self.two_heads:  # WA*+CF on a field network: cf and h from one pass
            mlist, hlist, net_s = self._cf_and_h(glist, s, t)
        elif self.spec.learned:
            mlist, net_s, guide = self.predict_timed(glist, s, t)
        else:  # an unreachable goal: no path found, as with the other planners
            mlist = self.ground_truth(glist, s, t, unreachable_ok=True)
        if self.two_heads and maps is not None:  # given cf maps: the h head still runs
            hlist, sec = self._cf_and_h(glist, s, t, heads=("h",))[1:]
            net_s += sec
        # WA*+CF on a field network: its hard tasks (cf_hard) search on the h head alone
        hard = ({i for i in range(n) if cf_hard(mlist[i], s[i])}  # type: ignore[index]
                if self.two_heads else set())
        t0 = time.process_time()
        budgets = None
        resume = False
        if self.safeguard and self.spec.learned and mlist is not None:
            from transpath.planning.safeguard import RESUMES
            from transpath.planning.safeguard import budgets as safeguard_budgets

            budgets = safeguard_budgets(self.spec.base, self.spec.mode, glist, s, t, mlist)
            resume = self.spec.base in RESUMES
            for i in hard:  # A*+HL's rule (it resumes as well)
                budgets[i] = safeguard_budgets("astar-hl", "h", [glist[i]], s[i:i + 1],
                                               t[i:i + 1], [hlist[i]])[0]
        pyr = [self.spec.learned and self.uses_pyramid(g.shape) for g in glist]
        if self.two_heads:  # every task: A*'s queue on an h map, the hard ones A*+HL's
            algs = ["astar_heuristic"] * n
            smaps = [hlist[i] * np.float32(HL_WEIGHT) if i in hard else
                     cf_h_map(mlist[i], hlist[i], t[i], self.spec.weight)  # type: ignore[index]
                     for i in range(n)]
        else:
            smaps = None if mlist is None else search_maps(self.spec, mlist, s, t, pyr, glist)
            algs = search_algorithms(self.spec, pyr, n)
        weight = self.spec.weight if self.spec.algorithm in WEIGHTED else None
        res = []
        for lo, hi in chunk_ranges([g.size for g in glist], SEARCH_CHUNK_CELLS):
            res += self._search(algs[lo:hi], glist[lo:hi], s[lo:hi], t[lo:hi],
                                None if smaps is None else smaps[lo:hi], want[lo:hi],
                                weight, None if budgets is None else budgets[lo:hi], resume)
        fallback = np.zeros(n, dtype=bool)
        if budgets is not None and resume:  # went on as A* past the budget: counted
            fallback = np.array([r.expansions > b for r, b in zip(res, budgets, strict=True)])
        elif budgets is not None:  # over budget (or no path): A* from scratch, both counted
            fallback = np.array([not r.found for r in res])
            if fallback.any():
                idx = np.flatnonzero(fallback)
                redo = self._search(["astar"] * len(idx), [glist[i] for i in idx], s[idx],
                                    t[idx], None, want[idx])
                for i, a in zip(idx, redo, strict=True):
                    b = res[i]
                    exp = (a.expanded | b.expanded) if want[i] else None
                    res[i] = SearchResult(a.found, a.path, a.cost, a.expansions + b.expansions,
                                          exp)
        search_s = time.process_time() - t0
        net_ms = 1000.0 * net_s / n
        search_ms = 1000.0 * search_s / n
        return [PlanResult(r.found, r.path, r.cost, r.expansions + int(guide[i]), r.expanded,
                           scanned=r.scanned,
                           predicted=None if mlist is None or not shown else mlist[i],
                           network_ms=net_ms, search_ms=search_ms,
                           guide_expansions=int(guide[i]), fallback=bool(fallback[i]))
                for i, r in enumerate(res)]

    @property
    def two_heads(self) -> bool:
        """Whether this is WA*+CF on a network that also has the h head (the shipped
        ``field``): it searches on both heads (:func:`cf_h_map`, :func:`cf_hard`) and gets
        both from one forward pass, so evaluations do not share its prediction."""
        return (self.spec.base == "wastar-cf" and self.spec.learned and self.net is not None
                and serves_mode(self.net.model.config.mode, "h"))

    def _cf_and_h(self, glist: list[np.ndarray], s: np.ndarray, t: np.ndarray,
                  heads: tuple[str, ...] = ("cf", "h")
                  ) -> tuple[list[np.ndarray] | None, list[np.ndarray], float]:
        """The field network's cf and h maps of N tasks (one forward pass per grid shape;
        ``heads=('h',)``: h alone, cf None): (cf maps, h maps in cells, network seconds)."""
        assert self.net is not None
        groups: dict[tuple[int, int], list[int]] = {}
        for i, g in enumerate(glist):
            groups.setdefault(g.shape, []).append(i)
        out: dict[str, list[Any]] = {k: [None] * len(glist) for k in heads}
        seconds = 0.0
        for idx in groups.values():
            m, sec = self.net.predict_heads(heads, np.stack([glist[i] for i in idx]), s[idx],
                                            t[idx])
            seconds += sec
            for k in heads:
                for j, i in enumerate(idx):
                    out[k][i] = m[k][j]
        return out.get("cf"), out["h"], seconds

    def _search(self, algs: Sequence[str], glist: list[np.ndarray], s: np.ndarray,
                t: np.ndarray, mlist: list[np.ndarray] | None, want: np.ndarray,
                weight: float | None = None, budgets: np.ndarray | None = None,
                resume: bool = False) -> list[SearchResult]:
        """The compiled search of these tasks (``algs``: each one's algorithm), one call per
        run of tasks of one algorithm that want (or not) their expanded mask; ``budgets``:
        the safeguard's expansion limits or None (``resume``: A* goes on from there, else
        the search stops)."""
        from transpath.search import search_batch

        out: list[SearchResult] = []
        a, n = 0, len(glist)
        while a < n:
            b = a + 1
            while b < n and want[b] == want[a] and algs[b] == algs[a]:
                b += 1
            out += search_batch(algs[a], glist[a:b], s[a:b], t[a:b],
                                None if mlist is None else mlist[a:b], weight=weight,
                                corner_cutting=self.corner_cutting,
                                return_expanded=bool(want[a]),
                                budgets=None if budgets is None else budgets[a:b],
                                on_budget="astar" if resume else "stop")
            a = b
        return out

    def plan(self, grid: np.ndarray, start: Sequence[int], goal: Sequence[int],
             map: np.ndarray | None = None, *, return_expanded: bool = False) -> PlanResult:
        """Plan one task on ``grid`` ((H, W) bool, True = blocked) from ``start`` to
        ``goal`` ((row, col)); ``map`` as in :meth:`plan_batch`."""
        from transpath.grid import validate_cell, validate_grid

        g = validate_grid(grid)
        st = validate_cell(g, start, "start")
        gl = validate_cell(g, goal, "goal")
        return self.plan_batch([g], np.array([st]), np.array([gl]),
                               None if map is None else [map],
                               return_expanded=return_expanded)[0]


#: Cells of the maps searched in one ``search_batch`` call by :meth:`Planner.plan_batch`
#: (their float64 copies: 32 MB): large maps go a few at a time, so memory stays bounded
#: and reused (on a VM, fresh memory can cost more than the search: docs/results, session 7).
SEARCH_CHUNK_CELLS = 1 << 22


def resolve_planner(name: str, weights: str | Path | None = None, *,
                    corner_cutting: bool = True, device: str | None = None,
                    **kwargs: Any) -> Planner:
    """The planner a CLI option names: ``name`` as :meth:`PlannerName.parse` reads it
    (``-w`` suffixes, an ``official-`` prefix meaning ``weights='official'``, a
    ``@FILE`` suffix), ``weights`` None / ``'official'`` / a file path."""
    parsed = PlannerName.parse(name, weight=kwargs.pop("weight", None), weights=weights)
    return Planner.from_pretrained(parsed.spec.name, parsed.weights, device=device,
                                   corner_cutting=corner_cutting, **kwargs)


_PLANNERS: dict[tuple[str, str | None, bool, str], Planner] = {}


def plan(grid: np.ndarray, start: Sequence[int], goal: Sequence[int], planner: str = "astar",
         *, weights: str | Path | None = None, corner_cutting: bool = True,
         precision: str = DEFAULT_PRECISION, return_expanded: bool = False) -> PlanResult:
    """Plan one task with a named planner: the one-line entry of the library.

    ``grid``: (H, W) bool, True = blocked; ``start``/``goal``: (row, col).
    ``planner``: a name of :data:`PLANNER_NAMES` (``official-`` prefix for the official
    weights, ``-w<weight>`` suffixes); ``weights`` as in :func:`resolve_planner`. The
    planner and its network are loaded once per (name, weights, rule, precision) and
    kept for later calls. Returns a :class:`PlanResult`.
    """
    key = (planner, None if weights is None else str(weights), bool(corner_cutting), precision)
    if key not in _PLANNERS:
        _PLANNERS[key] = resolve_planner(planner, weights, corner_cutting=corner_cutting,
                                         precision=precision)
    return _PLANNERS[key].plan(grid, start, goal, return_expanded=return_expanded)


def plan_on_grid(planner: Planner, grid: np.ndarray, tasks: Sequence[tuple[Sequence[int],
                                                                           Sequence[int]]], *,
                 expanded_first: bool = False, chunk: int = 64) -> list[PlanResult]:
    """Plan many (start, goal) tasks on one ``grid`` ((H, W) bool, True = blocked).

    Tasks are (start, goal) pairs of (row, col) cells, planned ``chunk`` at a time
    (memory stays bounded on large maps). Only the first result keeps its per-cell
    map (``predicted``); with ``expanded_first`` it also carries the expanded mask
    (for a plot).
    """
    from dataclasses import replace

    from transpath.grid import validate_grid

    g = validate_grid(grid)
    out: list[PlanResult] = []
    for lo in range(0, len(tasks), chunk):
        part = tasks[lo:lo + chunk]
        starts = np.array([tuple(s) for s, _ in part], dtype=np.int64).reshape(-1, 2)
        goals = np.array([tuple(t) for _, t in part], dtype=np.int64).reshape(-1, 2)
        want = [expanded_first and lo + i == 0 for i in range(len(part))]
        res = planner.plan_batch([g] * len(part), starts, goals, return_expanded=want)
        out += [r if lo + i == 0 else replace(r, predicted=None) for i, r in enumerate(res)]
    return out
