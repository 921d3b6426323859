"""The evaluation harness: every planner on the same tasks, measured against A*.

Metrics (per planner, over the tasks A* solves; as in the paper's Table 1):

* **Optimal Found Ratio (%)**: share of tasks with ``|cost - A* cost| <= 1e-6 * A* cost``.
* **Cost Ratio (%)**: ``100 * cost / A* cost``, mean ± std (population std).
* **Expansions Ratio (%)**: ``100 * expansions / A* expansions``, mean ± std
  (expansions as defined in :mod:`transpath.search`).
* **bound violations**: tasks whose cost exceeds the planner's guaranteed bound
  (A* 1x, weighted A* and Focal Search ``w`` x the A* cost; ``None`` for planners
  without a bound: GBFS, WA*+CF, A*+HL).
* **runtime**: network wall-clock ms per batch of 64 tasks (one forward pass per
  batch, amortized per task x 64; shared by planners using the same network), and
  search CPU ms per batch of 64 (``time.process_time`` around the compiled
  :func:`~transpath.search.search_batch` call), measured in the same run.

:func:`run_evaluation` (``transpath evaluate``) writes into its output folder:
``table.md``, ``summary.json`` (keyed by planner label, each with exactly
:data:`SUMMARY_KEYS`), ``tasks.csv`` (one row per task and planner),
``boxplots.png``, ``examples.png`` and ``meta.json`` (settings, runtimes, weights).

Planner labels (``--planners``): a planner name (:data:`transpath.planning.planners.PLANNER_NAMES`,
``-w<weight>`` suffixes allowed, e.g. ``focal-ppm-w4``), optionally followed by
``@official`` or ``@FILE.safetensors`` to choose its network; the row is then
labelled ``official-<name>`` or ``<name>@<file stem>``. This makes the ablations
one command each: Focal Search with w = 4 (``--planners focal-ppm,focal-ppm-w4``)
and transformer vs CNN (``--min-hardness 1.5 --planners
focal-ppm@paper.safetensors,focal-ppm@cnn.safetensors``).

Scale-out (``--executor ray``, :mod:`transpath.executor`): :func:`evaluate_groups`
cuts the tasks into chunks of whole batches (:data:`CHUNK_TASKS`), each worker
rebuilds the planners from their :class:`PlannerRecipe` and evaluates its chunk, and
the driver joins the chunks in task order: every batch holds the same tasks as in a
run in one process, so the per-task results and ``summary.json`` are the same; the
examples are re-planned here.
"""

from __future__ import annotations

import csv
import io
import json
import math
import platform
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from transpath.errors import TranspathError
from transpath.executor import Executor
from transpath.planning.network import DEFAULT_PRECISION, weights_in_dir
from transpath.planning.planners import (
    OFFICIAL_PLANNERS,
    PLANNER_NAMES,
    REL_TOL,
    Planner,
    PlannerName,
    PlannerSpec,
    PlanResult,
    ground_truth_map,
    planner_spec,
)

#: Keys of each planner's entry in summary.json, in order.
SUMMARY_KEYS: tuple[str, ...] = (
    "n", "optimal_found_pct", "cost_ratio_mean_pct", "cost_ratio_std_pct",
    "expansions_ratio_mean_pct", "expansions_ratio_std_pct", "bound_violations",
    "fallbacks",
)
#: Hardness bucket edges of the box plots.
HARDNESS_BUCKETS: tuple[float, ...] = (1.0, 1.05, 1.25, 1.5, 2.0, math.inf)
#: Rows added by ``--compare official``.
OFFICIAL_LABELS: tuple[str, ...] = tuple(f"official-{n}" for n in OFFICIAL_PLANNERS)
#: The reference planner every ratio is taken against.
REFERENCE = "astar"
#: Tasks per work unit of a distributed evaluation (rounded up to whole batches).
CHUNK_TASKS = 256


# --------------------------------------------------------------------------- results


@dataclass
class Example:
    """One task re-planned with expanded masks, for the examples figure."""

    index: int
    grid: np.ndarray
    start: tuple[int, int]
    goal: tuple[int, int]
    hardness: float
    group: str
    results: dict[str, PlanResult]


@dataclass
class Evaluation:
    """Per-task results of several planners on the same N tasks.

    ``cost`` / ``expansions`` / ``found``: label -> (N,) arrays; ``astar_cost`` and
    ``astar_expansions``: the reference; ``network_s`` / ``search_s``: label -> total
    seconds (network wall clock, search CPU); ``group``: (N,) labels of task groups
    (e.g. a map and size) or empty strings; ``fallback``: label -> (N,) bool, the tasks
    where the safeguard (:mod:`transpath.planning.safeguard`) stopped the learned search and A*
    planned instead (a label without an entry never fell back).
    """

    labels: list[str]
    specs: dict[str, PlannerSpec]
    hardness: np.ndarray
    astar_cost: np.ndarray
    astar_expansions: np.ndarray
    found: dict[str, np.ndarray]
    cost: dict[str, np.ndarray]
    expansions: dict[str, np.ndarray]
    network_s: dict[str, float]
    search_s: dict[str, float]
    group: np.ndarray
    examples: list[Example] = field(default_factory=list)
    sources: dict[str, str] = field(default_factory=dict)
    fallback: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def n(self) -> int:
        """Number of tasks."""
        return int(len(self.hardness))

    @classmethod
    def concat(cls, parts: Sequence[Evaluation]) -> Evaluation:
        """Join evaluations of the same planners on different tasks."""
        if not parts:
            raise TranspathError("no evaluations to join")
        labels = parts[0].labels
        for p in parts[1:]:
            if p.labels != labels:
                raise TranspathError("evaluations to join must have the same planners")

        def cat(get: Callable[[Evaluation], np.ndarray]) -> np.ndarray:
            return np.concatenate([get(p) for p in parts])

        return cls(
            labels=list(labels), specs=dict(parts[0].specs),
            hardness=cat(lambda p: p.hardness), astar_cost=cat(lambda p: p.astar_cost),
            astar_expansions=cat(lambda p: p.astar_expansions),
            found={k: cat(lambda p, k=k: p.found[k]) for k in labels},
            cost={k: cat(lambda p, k=k: p.cost[k]) for k in labels},
            expansions={k: cat(lambda p, k=k: p.expansions[k]) for k in labels},
            network_s={k: sum(p.network_s[k] for p in parts) for k in labels},
            search_s={k: sum(p.search_s[k] for p in parts) for k in labels},
            group=cat(lambda p: p.group),
            examples=[e for p in parts for e in p.examples],
            sources=dict(parts[0].sources),
            fallback={k: cat(lambda p, k=k: p.fallbacks(k)) for k in labels},
        )

    def subset(self, mask: np.ndarray) -> Evaluation:
        """The evaluation restricted to the tasks where ``mask`` (N,) is True."""
        m = np.asarray(mask, dtype=bool)
        frac = float(m.sum()) / max(1, self.n)
        return Evaluation(
            labels=list(self.labels), specs=dict(self.specs), hardness=self.hardness[m],
            astar_cost=self.astar_cost[m], astar_expansions=self.astar_expansions[m],
            found={k: v[m] for k, v in self.found.items()},
            cost={k: v[m] for k, v in self.cost.items()},
            expansions={k: v[m] for k, v in self.expansions.items()},
            network_s={k: v * frac for k, v in self.network_s.items()},
            search_s={k: v * frac for k, v in self.search_s.items()},
            group=self.group[m], examples=[], sources=dict(self.sources),
            fallback={k: v[m] for k, v in self.fallback.items()},
        )

    def fallbacks(self, label: str) -> np.ndarray:
        """(N,) bool: the tasks where ``label``'s safeguard fell back to A*."""
        f = self.fallback.get(label)
        return np.zeros(self.n, dtype=bool) if f is None else f

    # ---------------------------------------------------------------- metrics
    def ratios(self, label: str) -> dict[str, np.ndarray]:
        """Per-task cost ratio and expansions ratio (%), optimal-found and bound flags."""
        a_cost, a_exp = self.astar_cost, self.astar_expansions.astype(np.float64)
        cost = self.cost[label]
        with np.errstate(divide="ignore", invalid="ignore"):
            cost_ratio = np.where(a_cost > 0, 100.0 * cost / a_cost, 100.0)
            exp_ratio = 100.0 * self.expansions[label] / np.maximum(a_exp, 1.0)
        optimal = np.abs(cost - a_cost) <= REL_TOL * np.maximum(a_cost, 1e-12)
        bound = self.specs[label].bound
        if bound is None:
            violation = np.zeros(self.n, dtype=bool)
        else:
            violation = cost > bound * a_cost * (1.0 + REL_TOL) + 1e-9
        return {"cost_ratio": cost_ratio, "expansions_ratio": exp_ratio,
                "optimal": optimal & self.found[label], "violation": violation}

    def summary(self) -> dict[str, dict[str, Any]]:
        """summary.json: label -> the :data:`SUMMARY_KEYS` entries."""
        out: dict[str, dict[str, Any]] = {}
        for label in self.labels:
            r = self.ratios(label)
            ok = self.found[label] & np.isfinite(self.astar_cost)
            n = int(np.isfinite(self.astar_cost).sum())

            def stat(a: np.ndarray, f: Callable[[np.ndarray], Any],
                     ok: np.ndarray = ok) -> float | None:
                return float(f(a[ok])) if ok.any() else None

            bound = self.specs[label].bound
            out[label] = {
                "n": n,
                "optimal_found_pct": 100.0 * float(r["optimal"].sum()) / n if n else None,
                "cost_ratio_mean_pct": stat(r["cost_ratio"], np.mean),
                "cost_ratio_std_pct": stat(r["cost_ratio"], np.std),
                "expansions_ratio_mean_pct": stat(r["expansions_ratio"], np.mean),
                "expansions_ratio_std_pct": stat(r["expansions_ratio"], np.std),
                "bound_violations": None if bound is None else int(r["violation"].sum()),
                "fallbacks": int(self.fallbacks(label).sum()) if self.specs[label].learned
                else None,
            }
        return out

    def runtime(self, per: int = 64) -> dict[str, dict[str, float]]:
        """label -> network ms and search CPU ms per ``per`` tasks."""
        n = max(1, self.n)
        return {k: {"network_ms_per_64": 1000.0 * self.network_s[k] / n * per,
                    "search_cpu_ms_per_64": 1000.0 * self.search_s[k] / n * per}
                for k in self.labels}


# --------------------------------------------------------------------------- running


def _task_gt(task: Any, mode: str) -> np.ndarray | None:
    """The oracle map of ``mode`` stored on a task object, or None if it has none."""
    attr = {"ppm": "ppm", "cf": "cf", "h": "hstar"}.get(mode)
    if attr is None:  # a map without ground truth (Neural A*'s cost)
        return None
    value = getattr(task, attr, None)
    if value is None:
        return None
    return ground_truth_map(mode, **{attr: value})


def _check_planners(planners: Mapping[str, Planner]) -> bool:
    if not planners:
        raise TranspathError("no planners to evaluate")
    rules = {p.corner_cutting for p in planners.values()}
    if len(rules) != 1:
        raise TranspathError("all planners of one evaluation must use the same corner-cutting rule")
    return rules.pop()


def _pick_examples(hardness: np.ndarray, k: int) -> list[int]:
    """``k`` task indices spread over the hardness range (the hardest included)."""
    if k <= 0 or len(hardness) == 0:
        return []
    order = np.argsort(hardness, kind="stable")
    qs = np.linspace(0.4, 1.0, k) if k > 1 else np.array([1.0])
    idx = [int(order[min(len(order) - 1, int(round(q * (len(order) - 1))))]) for q in qs]
    return list(dict.fromkeys(idx))


def _net_key(p: Planner) -> tuple:
    """Planners with the same key share one network pass (the mode too: one 'field'
    network serves two planners with different heads; the pyramid's settings and the
    largest map side guided whole too: they shape the map of a large grid)."""
    return (id(p.model), p.mode, p.precision, str(p.device), p.channels_last, p.engine,
            p.pyramid, p.native_side)


def _warm_networks(planners: Mapping[str, Planner], task: Any) -> None:
    """One untimed forward pass per network (allocations, kernel selection)."""
    warmed: set = set()
    for p in planners.values():
        if p.spec.learned and _net_key(p) not in warmed:
            p.predict(np.asarray(task.grid, bool)[None], np.array([task.start]),
                      np.array([task.goal]))
            warmed.add(_net_key(p))


def _plan_batch_all(batch: Sequence[Any], planners: Mapping[str, Planner], ref: Planner
                    ) -> tuple[list[PlanResult], dict[str, tuple[list[PlanResult], float]]]:
    """A*'s results on a batch of tasks, and each planner's (results, network seconds):
    one network pass per shared network, ground truth computed once per mode."""
    glist = [np.asarray(t.grid, dtype=bool) for t in batch]
    st = np.array([tuple(t.start) for t in batch], dtype=np.int64)
    gl = np.array([tuple(t.goal) for t in batch], dtype=np.int64)
    preds: dict[tuple, tuple[list[np.ndarray], float, np.ndarray]] = {}
    gts: dict[str, list[np.ndarray]] = {}
    ref_res = ref.plan_batch(glist, st, gl)
    out: dict[str, tuple[list[PlanResult], float]] = {}
    for label, p in planners.items():
        if p is ref:
            out[label] = (ref_res, 0.0)
            continue
        maps, spent, guide = None, 0.0, None
        if p.spec.learned and not p.two_heads:  # (two heads: one pass inside plan_batch)
            k = _net_key(p)
            if k not in preds:
                preds[k] = p.predict_timed(glist, st, gl)
            maps, spent, guide = preds[k]
        elif p.spec.oracle:
            if p.mode not in gts:
                stored = [_task_gt(t, p.mode) for t in batch]
                if any(m is None for m in stored):
                    stored = p.ground_truth(glist, st, gl)
                gts[p.mode] = stored
            maps = gts[p.mode]
        res = p.plan_batch(glist, st, gl, maps, guide_expansions=guide)
        # network time spent inside plan_batch (WA*+CF on both heads of a field network)
        out[label] = (res, spent + sum(r.network_ms for r in res) / 1000.0)
    return ref_res, out


def _examples(tasks: Sequence[Any], planners: Mapping[str, Planner], hardness: np.ndarray,
              n_examples: int, group: str) -> list[Example]:
    """``n_examples`` tasks (spread over the hardness) re-planned with expanded masks."""
    examples = []
    for i in _pick_examples(hardness, n_examples):
        t = tasks[i]
        g = np.asarray(t.grid, dtype=bool)
        results = {}
        for label, p in planners.items():
            maps = None
            if p.spec.oracle:
                m = _task_gt(t, p.mode)
                maps = None if m is None else [m]
            results[label] = p.plan_batch([g], np.array([t.start]), np.array([t.goal]), maps,
                                          return_expanded=True)[0]
        examples.append(Example(i, g, tuple(t.start), tuple(t.goal), float(t.hardness), group,
                                results))
    return examples


def evaluate_planners(tasks: Sequence[Any], planners: Mapping[str, Planner], *,
                      batch_size: int = 64, n_examples: int = 4, progress: bool = True,
                      desc: str = "evaluate", group: str = "") -> Evaluation:
    """Run every planner on every task; A* (the reference) is always run.

    ``tasks``: objects with ``grid`` ((H, W) bool, True = blocked), ``start``,
    ``goal`` ((row, col)), ``hardness`` and, for oracle planners, ground truth
    ``ppm`` / ``cf`` / ``hstar`` maps (computed with the planner's rule if absent).
    ``planners``: label -> :class:`Planner`, all with the same corner-cutting rule.
    Networks run once per batch of ``batch_size`` tasks and are shared by planners
    holding the same model. ``n_examples`` tasks are re-planned with expanded masks.
    """
    from tqdm import tqdm

    from transpath.search import warmup

    cc = _check_planners(planners)
    labels = list(planners)
    ref = planners.get(REFERENCE)
    if ref is None or ref.spec.name != "astar":
        ref = Planner("astar", corner_cutting=cc)
    n = len(tasks)
    if n == 0:
        raise TranspathError("no tasks to evaluate (check --min-hardness / --limit)")
    # only the algorithms evaluated here (and A*, the reference): nothing else compiles
    warmup([p.spec.algorithm for p in planners.values()] + ["astar"])
    hardness = np.array([float(t.hardness) for t in tasks])
    found = {k: np.zeros(n, bool) for k in labels}
    cost = {k: np.full(n, math.inf) for k in labels}
    exps = {k: np.zeros(n, np.int64) for k in labels}
    falls = {k: np.zeros(n, bool) for k in labels}
    net_s = dict.fromkeys(labels, 0.0)
    search_s = dict.fromkeys(labels, 0.0)
    a_cost = np.full(n, math.inf)
    a_exp = np.zeros(n, np.int64)
    _warm_networks(planners, tasks[0])

    bar = tqdm(total=n, desc=desc, unit="task", disable=not progress, dynamic_ncols=True,
               leave=False)
    try:
        for lo in range(0, n, batch_size):
            hi = min(n, lo + batch_size)
            ref_res, per_planner = _plan_batch_all(tasks[lo:hi], planners, ref)
            for j, r in enumerate(ref_res):
                a_cost[lo + j] = r.cost
                a_exp[lo + j] = r.expansions
            for label, (res, spent) in per_planner.items():
                net_s[label] += spent
                search_s[label] += sum(r.search_ms for r in res) / 1000.0
                for j, r in enumerate(res):
                    found[label][lo + j] = r.found
                    cost[label][lo + j] = r.cost
                    exps[label][lo + j] = r.expansions
                    falls[label][lo + j] = r.fallback
            bar.update(hi - lo)
    finally:
        bar.close()
    examples = _examples(tasks, planners, hardness, n_examples, group)
    sources = {k: (p.weights_source or "") for k, p in planners.items()}
    return Evaluation(labels, {k: p.spec for k, p in planners.items()}, hardness, a_cost, a_exp,
                      found, cost, exps, net_s, search_s, np.full(n, group, dtype=object),
                      examples, sources, falls)


def _evaluate_chunk(unit: tuple) -> tuple[int, int, Evaluation]:
    """Worker entry: one chunk of one group's tasks, planners rebuilt from the recipe
    (once per worker process)."""
    recipe, gi, lo, tasks, batch_size, group = unit
    planners = _WORKER_PLANNERS.get(recipe)
    if planners is None:
        _WORKER_PLANNERS.clear()
        planners = _WORKER_PLANNERS[recipe] = recipe.build()[0]
    ev = evaluate_planners(tasks, planners, batch_size=batch_size, n_examples=0,
                           progress=False, group=group)
    return gi, lo, ev


#: a worker's planners, by recipe (see :func:`_evaluate_chunk`)
_WORKER_PLANNERS: dict[PlannerRecipe, dict[str, Planner]] = {}


def evaluate_groups(groups: Sequence[tuple[str, Sequence[Any]]],
                    planners: Mapping[str, Planner], *, recipe: PlannerRecipe | None = None,
                    executor: Executor | None = None, batch_size: int = 64,
                    n_examples: int = 4, chunk_tasks: int = CHUNK_TASKS,
                    progress: bool = True, desc: str = "evaluate") -> list[Evaluation]:
    """:func:`evaluate_planners` on each ``(group name, tasks)``; one evaluation per group.

    ``executor`` None: here, one group after the other. Else the tasks of every group go
    to ``executor`` in chunks of ``chunk_tasks`` (rounded up to whole batches of
    ``batch_size``), whose workers build the planners from ``recipe`` (it must describe
    ``planners``); same per-task results, the examples re-planned here with ``planners``.
    """
    if executor is None:
        return [evaluate_planners(tasks, planners, batch_size=batch_size,
                                  n_examples=n_examples, progress=progress,
                                  desc=name or desc, group=name) for name, tasks in groups]
    from tqdm import tqdm

    if recipe is None:
        raise TranspathError("a distributed evaluation needs its planners by name "
                             "(prebuilt planner objects run in this process only)")
    for name, tasks in groups:
        if len(tasks) == 0:
            raise TranspathError(f"no tasks to evaluate{' in ' + name if name else ''} "
                                 "(check --min-hardness / --limit)")
    step = max(1, math.ceil(chunk_tasks / batch_size)) * batch_size
    units = ((recipe, gi, lo, tasks[lo:lo + step], batch_size, name)
             for gi, (name, tasks) in enumerate(groups) for lo in range(0, len(tasks), step))
    parts: list[dict[int, Evaluation]] = [{} for _ in groups]
    bar = tqdm(total=sum(len(t) for _, t in groups), desc=f"{desc} ({executor.name})",
               unit="task", disable=not progress, dynamic_ncols=True, leave=False)
    try:
        for gi, lo, ev in executor.map_unordered(_evaluate_chunk, units):
            parts[gi][lo] = ev
            bar.update(ev.n)
    finally:
        bar.close()
    out = []
    for (name, tasks), got in zip(groups, parts, strict=True):
        ev = Evaluation.concat([got[lo] for lo in sorted(got)])
        ev.examples = _examples(tasks, planners, ev.hardness, n_examples, name)
        ev.sources = {k: (p.weights_source or "") for k, p in planners.items()}
        out.append(ev)
    return out


# --------------------------------------------------------------------------- planners


def parse_planner_label(item: str) -> tuple[str, str, str | None]:
    """``NAME[@WEIGHTS]`` -> (label, planner name, weights or None); see the module docstring
    (the grammar is :meth:`transpath.algorithms.PlannerName.parse`)."""
    parsed = PlannerName.parse(item, option="--planners")
    return parsed.label, parsed.spec.name, parsed.weights


def default_planner_labels(compare: str | None = None) -> list[str]:
    """Every planner of :data:`PLANNER_NAMES`, plus the official rows for ``compare='official'``."""
    labels = list(PLANNER_NAMES)
    if compare is not None:
        if compare != "official":
            raise TranspathError(f"--compare: only 'official' is supported, got {compare!r}")
        labels += list(OFFICIAL_LABELS)
    return labels


def build_planners(items: Sequence[str], *, corner_cutting: bool = True,
                   weights_dir: str | Path | None = None, device: str | None = None,
                   precision: str = DEFAULT_PRECISION, batch_size: int = 64, skip_missing: bool = False,
                   engine: str = "torch", safeguard: bool = True
                   ) -> tuple[dict[str, Planner], list[str]]:
    """Planners for ``items`` (labels as in the module docstring), sharing loaded networks.

    Learned planners without explicit weights use ``weights_dir/{ppm,cf,h}.safetensors``
    when present, else the shipped weights. With ``skip_missing`` a learned planner
    whose default weights are missing is left out and a note returned instead of
    raising. ``safeguard``: the learned planners' expansion budget with A* fallback
    (:mod:`transpath.planning.safeguard`). Returns (label -> planner, notes).
    """
    from transpath.planning.network import load_planner_model

    planners: dict[str, Planner] = {}
    notes: list[str] = []
    models: dict[tuple[str, str], tuple[Any, dict, str]] = {}
    seen: dict[str, str] = {}
    for item in items:
        label, name, weights = parse_planner_label(item)
        if label in seen:
            if seen[label] != str(weights):
                raise TranspathError(f"--planners: two rows would be labelled {label!r} "
                                     f"({seen[label]} and {weights}); rename a weights file")
            continue
        seen[label] = str(weights)
        spec = planner_spec(name)
        if not spec.learned:
            planners[label] = Planner(name, corner_cutting=corner_cutting)
            continue
        explicit = weights is not None
        if weights is None and weights_dir is not None:
            cand = weights_in_dir(weights_dir, spec.mode)  # type: ignore[arg-type]
            if cand is not None:
                weights = str(cand)
        mkey = (spec.mode, str(weights))
        if mkey not in models:
            try:
                models[mkey] = load_planner_model(  # type: ignore[arg-type]
                    spec.mode, weights, corner_cutting=corner_cutting)
            except TranspathError as e:
                if skip_missing and not explicit and weights is None:
                    notes.append(f"skipped {label}: {e}")
                    continue
                raise
        model, meta, source = models[mkey]
        planners[label] = Planner(name, model, corner_cutting=corner_cutting, device=device,
                                  precision=precision, batch_size=batch_size,
                                  weights_source=source, weights_metadata=meta, engine=engine,
                                  safeguard=safeguard)
    return planners, notes


@dataclass(frozen=True)
class PlannerRecipe:
    """The arguments of :func:`build_planners`, to build the same planners in another
    process (a worker of a distributed evaluation): weights are files read there."""

    items: tuple[str, ...]
    corner_cutting: bool = True
    weights_dir: str | None = None
    device: str | None = None
    precision: str = DEFAULT_PRECISION
    batch_size: int = 64
    skip_missing: bool = False
    engine: str = "torch"
    safeguard: bool = True

    def build(self) -> tuple[dict[str, Planner], list[str]]:
        """:func:`build_planners` with these arguments."""
        return build_planners(list(self.items), corner_cutting=self.corner_cutting,
                              weights_dir=self.weights_dir, device=self.device,
                              precision=self.precision, batch_size=self.batch_size,
                              skip_missing=self.skip_missing, engine=self.engine,
                              safeguard=self.safeguard)

    def built(self, planners: Mapping[str, Planner]) -> PlannerRecipe:
        """This recipe for exactly the planners :meth:`build` gave here (the skipped
        ones left out), so that a worker builds the same rows or fails."""
        keep = tuple(i for i in self.items if parse_planner_label(i)[0] in planners)
        return replace(self, items=keep, skip_missing=False)


# --------------------------------------------------------------------------- tasks


def select_tasks(hardness: np.ndarray, *, min_hardness: float = 1.05, limit: int | None = None,
                 seed: int = 0) -> np.ndarray:
    """Indices of the tasks to evaluate: hardness >= ``min_hardness``; with ``limit``, a
    seeded uniform sample of that many of them (sorted, so reruns agree)."""
    h = np.asarray(hardness, dtype=np.float64)
    idx = np.flatnonzero(h >= min_hardness - 1e-12)
    if limit is not None:
        if limit < 1:
            raise TranspathError(f"--limit: must be >= 1, got {limit}")
        if limit < len(idx):
            rng = np.random.default_rng(seed)
            idx = np.sort(rng.choice(idx, size=limit, replace=False))
    return idx


class LazyTasks(Sequence):
    """Tasks ``idx`` of a dataset, materialized on access (memory stays bounded: the
    ground-truth maps a task caches are dropped with the task after its batch)."""

    def __init__(self, dataset: Sequence[Any], idx: np.ndarray):
        self.dataset = dataset
        self.idx = np.asarray(idx, dtype=np.int64)

    def __len__(self) -> int:
        return len(self.idx)

    def __getitem__(self, i):  # type: ignore[override]
        if isinstance(i, slice):
            return [self.dataset[int(j)] for j in self.idx[i]]
        return self.dataset[int(self.idx[i])]


# --------------------------------------------------------------------------- output


def _fmt(v: float | None, digits: int = 2) -> str:
    return "-" if v is None or not math.isfinite(v) else f"{v:.{digits}f}"


def md_table(header: list[str], rows: list[list[str]]) -> str:
    """A Markdown table of ``header`` and ``rows`` (strings), columns padded to width."""
    widths = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(header)]
    def line(cells: list[str]) -> str:
        return "| " + " | ".join(c.ljust(w) for c, w in zip(cells, widths, strict=True)) + " |"
    sep = "|" + "|".join("-" * (w + 2) for w in widths) + "|"
    return "\n".join([line(header), sep, *(line(r) for r in rows)])


def format_table(ev: Evaluation, title: str | None = None, *, caption: bool = True) -> str:
    """The paper's Table 1 as Markdown, plus bound violations and runtimes per planner."""
    summ = ev.summary()
    rt = ev.runtime()
    header = ["Planner", "Optimal Found Ratio (%)", "Cost Ratio (%)", "Expansions Ratio (%)",
              "Bound violations", "Fallbacks", "Network ms / 64", "Search CPU ms / 64"]
    rows = []
    for label in ev.labels:
        s = summ[label]
        spec = ev.specs[label]
        bv = "-" if s["bound_violations"] is None else \
            f"{s['bound_violations']} (bound {spec.bound:g}x)"
        net = rt[label]["network_ms_per_64"]
        fb = "-" if s["fallbacks"] is None else \
            f"{s['fallbacks']} ({_fmt(100.0 * s['fallbacks'] / max(1, ev.n))}%)"
        rows.append([
            label, _fmt(s["optimal_found_pct"]),
            f"{_fmt(s['cost_ratio_mean_pct'])} ± {_fmt(s['cost_ratio_std_pct'])}",
            f"{_fmt(s['expansions_ratio_mean_pct'])} ± {_fmt(s['expansions_ratio_std_pct'])}",
            bv, fb, _fmt(net, 1) if spec.learned else "-",
            _fmt(rt[label]["search_cpu_ms_per_64"], 1),
        ])
    parts = []
    if title:
        parts.append(f"## {title}\n")
    parts.append(md_table(header, rows))
    if caption:
        parts.append(
            f"\n{ev.n} tasks. Ratios are per task against A* (100% = A*), mean ± std. "
            "\"Optimal found\" = |cost - A* cost| <= 1e-6 relative. Bound violations: tasks "
            "whose cost exceeds the guaranteed bound (- where the algorithm has none). "
            "Fallbacks: tasks where the safeguard stopped the learned search at its "
            "expansion budget and A* planned instead (both searches counted). "
            "Network ms / 64: wall-clock time of the network per batch of 64 tasks (shared "
            "by planners using the same network); search CPU ms / 64: CPU time of the "
            "compiled search per 64 tasks; both measured in this run. Oracle rows use the "
            "ground-truth map instead of a prediction.")
    return "\n".join(parts) + "\n"


def tasks_csv(ev: Evaluation, task_ids: Sequence[int] | None = None) -> str:
    """tasks.csv text: one row per task and planner."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["task", "group", "hardness", "astar_cost", "astar_expansions", "planner",
                "found", "cost", "expansions", "cost_ratio_pct", "expansions_ratio_pct",
                "optimal_found", "bound_violation", "fallback"])
    ids = np.arange(ev.n) if task_ids is None else np.asarray(task_ids)
    ratios = {k: ev.ratios(k) for k in ev.labels}
    falls = {k: ev.fallbacks(k) for k in ev.labels}
    for i in range(ev.n):
        for k in ev.labels:
            r = ratios[k]
            w.writerow([int(ids[i]), ev.group[i], f"{ev.hardness[i]:.6f}",
                        f"{ev.astar_cost[i]:.6f}", int(ev.astar_expansions[i]), k,
                        int(ev.found[k][i]), f"{ev.cost[k][i]:.6f}", int(ev.expansions[k][i]),
                        f"{r['cost_ratio'][i]:.4f}", f"{r['expansions_ratio'][i]:.4f}",
                        int(r["optimal"][i]),
                        "" if ev.specs[k].bound is None else int(r["violation"][i]),
                        int(falls[k][i]) if ev.specs[k].learned else ""])
    return buf.getvalue()


def write_report(ev: Evaluation, out: str | Path, *, title: str,
                 meta: dict[str, Any] | None = None, tables: str | None = None,
                 summary: dict[str, Any] | None = None,
                 task_ids: Sequence[int] | None = None) -> dict[str, Path]:
    """Write table.md, summary.json, tasks.csv, boxplots.png, examples.png, meta.json.

    ``tables`` / ``summary`` override the default single table / summary (used by the
    out-of-distribution report). Every file is written atomically.
    """
    from transpath.io.atomic import atomic_write_text

    out = check_out_dir(out)
    out.mkdir(parents=True, exist_ok=True)
    files = {name: out / name for name in ("table.md", "summary.json", "tasks.csv",
                                           "boxplots.png", "examples.png", "meta.json")}
    text = tables if tables is not None else format_table(ev)
    atomic_write_text(files["table.md"], f"# {title}\n\n{text}")
    atomic_write_text(files["summary.json"],
                      json.dumps(summary if summary is not None else ev.summary(), indent=2) + "\n")
    atomic_write_text(files["tasks.csv"], tasks_csv(ev, task_ids))
    from transpath.plot import plot_boxplots, plot_examples

    plot_boxplots(ev, files["boxplots.png"], buckets=HARDNESS_BUCKETS)
    plot_examples(ev, files["examples.png"])
    info = dict(meta or {})
    info["runtime"] = ev.runtime()
    info["weights"] = {k: v for k, v in ev.sources.items() if v}
    atomic_write_text(files["meta.json"], json.dumps(info, indent=2, default=str) + "\n")
    return files


def check_out_dir(out: str | Path) -> Path:
    """Refuse an ``--out`` that cannot become the report folder (checked before the work)."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise TranspathError(f"--out {out}: exists and is not a folder")
    probe = out
    while not probe.exists() and probe != probe.parent:
        probe = probe.parent
    if probe.exists() and not probe.is_dir():
        raise TranspathError(f"--out {out}: {probe} is a file, not a folder")
    from transpath.io.atomic import check_writable_folder

    check_writable_folder(probe, f"--out {out}")
    return out


def run_meta(command: str, plist: Mapping[str, Planner], *, executor: Executor | None,
             started: float, skipped: Sequence[str] | None = None, **fields: Any
             ) -> dict[str, Any]:
    """A report's ``meta.json``: ``command``, the command's own ``fields``, then what every
    evaluation records -- the executor, the planners by label, the skipped ones
    (``skipped``; None: not recorded), the environment and the elapsed seconds since
    ``started`` (a ``time.perf_counter()`` value)."""
    meta: dict[str, Any] = {"command": command, **fields,
                            "executor": "local" if executor is None else executor.name,
                            "planners": {k: p.name for k, p in plist.items()}}
    if skipped is not None:
        meta["skipped"] = list(skipped)
    meta.update(environment=environment_info(), elapsed_s=time.perf_counter() - started)
    return meta


def environment_info() -> dict[str, Any]:
    """Versions and threads, for meta.json."""
    import torch

    import transpath

    return {"transpath": transpath.__version__, "torch": torch.__version__,
            "python": platform.python_version(), "torch_threads": torch.get_num_threads(),
            "cuda": torch.cuda.is_available(), "machine": platform.machine()}


# --------------------------------------------------------------------------- the command


def run_evaluation(data: str | Path, out: str | Path, *, split: str = "test",
                   planners: Sequence[str] | None = None, limit: int | None = None,
                   min_hardness: float = 1.05, compare: str | None = None,
                   weights_dir: str | Path | None = None,
                   corner_cutting: bool | None = None, device: str | None = None,
                   precision: str = DEFAULT_PRECISION, batch_size: int = 64, n_examples: int = 4,
                   seed: int = 0, progress: bool = True, safeguard: bool = True,
                   log: Callable[[str], None] | None = None,
                   prebuilt: Mapping[str, Planner] | None = None,
                   title: str | None = None, executor: Executor | None = None,
                   chunk_tasks: int = CHUNK_TASKS) -> tuple[Evaluation, dict[str, Path]]:
    """``transpath evaluate``: evaluate planners on a built dataset and write the report.

    ``planners``: labels (module docstring); None = every planner (learned ones
    without weights are skipped with a note) plus the official rows with
    ``compare='official'``. ``corner_cutting``: None = the dataset's rule (the one
    its ground truth was built with). Tasks: hardness >= ``min_hardness``, with
    ``limit`` a seeded sample. ``prebuilt``: label -> planner to use instead of
    building them from ``planners``. ``safeguard``: the learned planners' expansion
    budget (:mod:`transpath.planning.safeguard`). ``executor``: run the tasks there in chunks of
    ``chunk_tasks`` (:func:`evaluate_groups`; not with ``prebuilt``). Returns the
    evaluation and the written files.
    """
    from transpath.data import manifest_sha256, open_dataset

    log = log or (lambda s: None)
    started = time.perf_counter()
    check_out_dir(out)
    ds = open_dataset(data, split)
    cc = ds.corner_cutting if corner_cutting is None else bool(corner_cutting)
    if cc != ds.corner_cutting:
        log(f"note: the dataset was built with corner_cutting={ds.corner_cutting}; its "
            f"ground truth (oracle rows, stored optimal costs) assumes that rule")
    explicit = planners is not None
    items = list(planners) if explicit else default_planner_labels(compare)
    if explicit and compare is not None:
        items += [x for x in default_planner_labels(compare)[len(PLANNER_NAMES):]
                  if x not in items]
    recipe = None
    if prebuilt is not None:
        plist, notes = dict(prebuilt), []
        bad = [k for k, p in plist.items() if p.corner_cutting != cc]
        if bad:
            raise TranspathError(f"planners {bad} use another corner-cutting rule than the data")
    else:
        recipe = PlannerRecipe(tuple(items), corner_cutting=cc,
                               weights_dir=None if weights_dir is None else str(weights_dir),
                               device=device, precision=precision, batch_size=batch_size,
                               skip_missing=not explicit, safeguard=safeguard)
        plist, notes = recipe.build()
        recipe = recipe.built(plist)
    for note in notes:
        log(note)
    idx = select_tasks(np.asarray(ds.tasks["hardness"]), min_hardness=min_hardness,
                       limit=limit, seed=seed)
    if len(idx) == 0:
        raise TranspathError(f"{data}: no {split} tasks with hardness >= {min_hardness:g}")
    tasks = LazyTasks(ds, idx)
    (ev,) = evaluate_groups([("", tasks)], plist, recipe=recipe, executor=executor,
                            batch_size=batch_size, n_examples=n_examples,
                            chunk_tasks=chunk_tasks, progress=progress,
                            desc=f"evaluate {split}")
    meta = run_meta(
        "evaluate", plist, executor=executor, started=started, skipped=notes,
        data=str(data), split=split, data_manifest_sha256=manifest_sha256(data), tasks=ev.n,
        min_hardness=min_hardness, limit=limit, seed=seed, corner_cutting=cc,
        batch_size=batch_size, safeguard=safeguard,
        precision=next((p.precision for p in plist.values() if p.spec.learned), precision),
        device=next((str(p.device) for p in plist.values() if p.device), "cpu"))
    title = title or (f"transpath evaluate: {Path(data).name} ({split}), {ev.n} tasks with "
                      f"hardness >= {min_hardness:g}")
    files = write_report(ev, out, title=title, meta=meta, task_ids=idx)
    return ev, files
