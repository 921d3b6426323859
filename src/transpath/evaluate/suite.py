"""The generalisation benchmark (``transpath evaluate-suite``): map classes the weights
never saw, one table per family and size.

Two kinds of map classes, each at 64x64 and 128x128 (``--sizes``):

* **Procedural families** (:mod:`transpath.data.families`), drawn on the benchmark's own
  random stream (never a training map): the training families (random 10-40%, caves,
  mazes with corridors of width 1-8, recursive-division rooms, city blocks, shapes) and
  the **held-out** families that no training data draws (warehouse, traps, rings).
* **MovingAI classes** (city, maze, game, random, room): the maps that ``transpath data
  fetch-movingai all`` puts in its folder, each resampled to the size with conservative
  ``max`` resampling (:func:`transpath.grid.rescale_grid`); a class whose maps are not
  there is skipped with a note.

Tasks follow the dataset's rule with hardness >= 1.05 (:func:`transpath.evaluate.ood.
ood_tasks`). Each table has the A* and WA* rows and, per planner, the number of tasks on
which it expanded more nodes than A* ("worse than A*"). Groups: ``overall``,
``train-families``, ``heldout-families``, ``movingai`` and ``<family>@<size>``
(``summary.json`` keys).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from transpath.algorithms import SUITE_PLANNERS
from transpath.data.families import FAMILIES, HELDOUT_FAMILIES, family_map
from transpath.errors import TranspathError
from transpath.evaluate import (
    CHUNK_TASKS,
    Evaluation,
    PlannerRecipe,
    check_out_dir,
    default_planner_labels,
    evaluate_groups,
    run_meta,
    write_report,
)
from transpath.evaluate.ood import OODTask, ood_tasks
from transpath.executor import Executor
from transpath.planning.network import DEFAULT_PRECISION

#: MovingAI class -> the maps of ``fetch-movingai all`` in it
MOVINGAI_CLASSES: dict[str, tuple[str, ...]] = {
    "city": ("Berlin_1_256", "Boston_0_256", "Paris_1_256"),
    "maze": ("maze512-1-0", "maze512-8-0", "maze512-32-0"),
    "game": ("arena", "brc202d", "den001d", "BigGameHunters", "AR0011SR"),
    "random": ("random512-10-0", "random512-25-0"),
    "room": ("8room_000", "32room_000"),
}
DEFAULT_SIZES: tuple[int, ...] = (64, 128)


def family_tasks(family: str, size: int, n_maps: int, tasks_per_map: int, *, seed: int = 0,
                 corner_cutting: bool = True, min_hardness: float = 1.05) -> list[OODTask]:
    """Tasks on ``n_maps`` benchmark maps of ``family`` at ``size`` (``tasks_per_map``
    each, fewer where a map has few hard tasks)."""
    out: list[OODTask] = []
    for i in range(n_maps):
        grid = family_map(family, size, seed, i, "bench")
        out += ood_tasks(grid, tasks_per_map, min_hardness=min_hardness,
                         seed=seed * 100003 + size * 101 + i, corner_cutting=corner_cutting,
                         max_draws=20 * tasks_per_map)
    return out


def movingai_tasks(names: Sequence[str], size: int, n_tasks: int, *, seed: int = 0,
                   corner_cutting: bool = True, min_hardness: float = 1.05
                   ) -> tuple[list[OODTask], list[str]]:
    """About ``n_tasks`` tasks spread over the MovingAI maps ``names`` found locally
    (:func:`transpath.evaluate.ood.movingai_dirs`), resampled to ``size``; returns the
    tasks and the names not found."""
    from transpath.evaluate.ood import resolve_map
    from transpath.grid import rescale_grid
    from transpath.io import read_map

    found, missing = [], []
    for name in names:
        try:
            found.append(resolve_map(name))
        except TranspathError:
            missing.append(name)
    out: list[OODTask] = []
    if not found:
        return out, missing
    per = max(1, -(-n_tasks // len(found)))
    for i, path in enumerate(found):
        small = rescale_grid(read_map(path), size, method="max")
        try:
            out += ood_tasks(small, per, min_hardness=min_hardness,
                             seed=seed * 100003 + size * 101 + 50 + i,
                             corner_cutting=corner_cutting, max_draws=50 * per)
        except TranspathError:  # e.g. a 1-cell-corridor maze closes up when shrunk
            missing.append(f"{path.stem} (no free region at {size}x{size})")
    return out, missing


def _worse_counts(ev: Evaluation) -> dict[str, int]:
    a = ev.astar_expansions
    ok = np.isfinite(ev.astar_cost)
    return {k: int(((ev.expansions[k] > a) & ok).sum()) for k in ev.labels}


def suite_summary(ev: Evaluation) -> dict[str, dict[str, Any]]:
    """:meth:`Evaluation.summary` plus ``worse_than_astar`` (tasks with more expansions
    than A*) per planner."""
    s = ev.summary()
    for k, v in _worse_counts(ev).items():
        s[k]["worse_than_astar"] = v
    return s


def suite_table(ev: Evaluation, title: str) -> str:
    """One Markdown table: expansions and cost vs A* (mean %), optimal found, tasks worse
    than A* and safeguard fallbacks, per planner."""
    s = suite_summary(ev)

    def f(v: float | None) -> str:
        return "-" if v is None else f"{v:.2f}"

    lines = [f"### {title} ({ev.n} tasks)", "",
             "| planner | expansions vs A* (%) | cost vs A* (%) | optimal found (%) | "
             "worse than A* (tasks) | safeguard fallbacks (tasks) |", "|---|---|---|---|---|---|"]
    for k in ev.labels:
        r = s[k]
        fb = "-" if r["fallbacks"] is None else str(r["fallbacks"])
        lines.append(f"| {k} | {f(r['expansions_ratio_mean_pct'])} | "
                     f"{f(r['cost_ratio_mean_pct'])} | {f(r['optimal_found_pct'])} | "
                     f"{r['worse_than_astar']} | {fb} |")
    return "\n".join(lines) + "\n"


def suite_task_sets(*, families: Sequence[str], movingai: Sequence[str], sizes: Sequence[int],
                    maps_per_family: int, tasks_per_map: int, movingai_tasks_per_class: int,
                    seed: int, corner_cutting: bool, log: Callable[[str], None]
                    ) -> list[tuple[str, str, list[OODTask]]]:
    """(group kind, name, tasks) of every table, built before any planner runs."""
    todo: list[tuple[str, str, list[OODTask]]] = []
    for size in sizes:
        for fam in families:
            kind = "heldout-families" if fam in HELDOUT_FAMILIES else "train-families"
            tasks = family_tasks(fam, size, maps_per_family, tasks_per_map, seed=seed,
                                 corner_cutting=corner_cutting)
            if tasks:
                todo.append((kind, f"{fam}@{size}", tasks))
            else:
                log(f"warning: {fam}@{size}: no tasks with hardness >= 1.05; skipped")
        for cls in movingai:
            tasks, missing = movingai_tasks(MOVINGAI_CLASSES[cls], size,
                                            movingai_tasks_per_class, seed=seed,
                                            corner_cutting=corner_cutting)
            if missing:
                hint = ("" if all("(" in m for m in missing) else
                        " (get missing maps with `transpath data fetch-movingai all`)")
                log(f"note: movingai {cls}@{size}: not used: {', '.join(missing)}{hint}")
            if tasks:
                todo.append(("movingai", f"movingai-{cls}@{size}", tasks))
    return todo


def parse_list(spec: str | None, known: Sequence[str], default: Sequence[str], name: str
               ) -> tuple[str, ...]:
    """Comma-separated names from ``known`` ('' or None: ``default``; 'all': ``known``;
    'none': nothing)."""
    if spec is None or spec == "":
        return tuple(default)
    if spec == "all":
        return tuple(known)
    if spec == "none":
        return ()
    names = tuple(dict.fromkeys(x.strip() for x in spec.split(",") if x.strip()))
    bad = [x for x in names if x not in known]
    if bad:
        raise TranspathError(f"{name}: unknown {', '.join(bad)}; expected some of "
                             f"{', '.join(known)}, 'all' or 'none'")
    return names


def run_evaluation_suite(out: str | Path, *, families: Sequence[str] | None = None,
                         movingai: Sequence[str] | None = None,
                         sizes: Sequence[int] = DEFAULT_SIZES, maps_per_family: int = 8,
                         tasks_per_map: int = 8, movingai_tasks_per_class: int = 64,
                         planners: Sequence[str] | None = None,
                         weights_dir: str | Path | None = None, corner_cutting: bool = True,
                         device: str | None = None,
                         precision: str = DEFAULT_PRECISION, batch_size: int = 64, seed: int = 0,
                         safeguard: bool = True,
                         progress: bool = True, log: Callable[[str], None] | None = None,
                         executor: Executor | None = None, chunk_tasks: int = CHUNK_TASKS
                         ) -> tuple[Evaluation, dict[str, Path]]:
    """``transpath evaluate-suite``: every planner on every family and class; writes
    table.md (one table per family and size, plus the group totals), summary.json and
    the usual report files. ``safeguard``: the learned planners' expansion budget
    (:mod:`transpath.planning.safeguard`). ``executor``: the tasks run there, in chunks of
    ``chunk_tasks`` (:func:`~transpath.evaluate.evaluate_groups`). Returns the joined
    evaluation and the written files."""
    log = log or (lambda s: None)
    started = time.perf_counter()
    fams = tuple(FAMILIES) if families is None else tuple(families)
    classes = tuple(MOVINGAI_CLASSES) if movingai is None else tuple(movingai)
    sizes = [int(s) for s in sizes]
    if not sizes or min(sizes) < 16 or max(sizes) > 1024:
        raise TranspathError(f"--sizes: need sizes in 16..1024, got {sizes}")
    for v, name in ((maps_per_family, "--maps-per-family"), (tasks_per_map, "--tasks-per-map"),
                    (movingai_tasks_per_class, "--movingai-tasks")):
        if not 1 <= v <= 100_000:
            raise TranspathError(f"{name}: must be in 1..100000, got {v}")
    check_out_dir(out)
    todo = suite_task_sets(families=fams, movingai=classes, sizes=sizes,
                           maps_per_family=maps_per_family, tasks_per_map=tasks_per_map,
                           movingai_tasks_per_class=movingai_tasks_per_class, seed=seed,
                           corner_cutting=corner_cutting, log=log)
    if not todo:
        raise TranspathError("evaluate-suite: no tasks in any family or class")
    items = list(planners) if planners is not None else [
        p for p in SUITE_PLANNERS if p in default_planner_labels()]
    recipe = PlannerRecipe(tuple(items), corner_cutting=corner_cutting,
                           weights_dir=None if weights_dir is None else str(weights_dir),
                           device=device, precision=precision, batch_size=batch_size,
                           skip_missing=planners is None, safeguard=safeguard)
    plist, notes = recipe.build()
    for note in notes:
        log(note)
    evs = evaluate_groups([(name, tasks) for _, name, tasks in todo], plist,
                          recipe=recipe.built(plist), executor=executor,
                          batch_size=batch_size, n_examples=1, chunk_tasks=chunk_tasks,
                          progress=progress, desc="evaluate-suite")
    groups = [(kind, name, ev) for (kind, name, _), ev in zip(todo, evs, strict=True)]
    total = Evaluation.concat([ev for _, _, ev in groups])
    kinds = ("train-families", "heldout-families", "movingai")
    by_kind = {k: [ev for kk, _, ev in groups if kk == k] for k in kinds}
    tables = "## Totals\n\n" + suite_table(total, "overall")
    summary: dict[str, Any] = {"overall": suite_summary(total)}
    for k in kinds:
        if by_kind[k]:
            ev = Evaluation.concat(by_kind[k])
            tables += "\n" + suite_table(ev, k)
            summary[k] = suite_summary(ev)
    tables += "\n## Per family and size\n\n"
    for _, name, ev in groups:
        tables += suite_table(ev, name) + "\n"
        summary[name] = suite_summary(ev)
    meta = run_meta(
        "evaluate-suite", plist, executor=executor, started=started, skipped=notes,
        families=list(fams), movingai=list(classes), sizes=sizes,
        maps_per_family=maps_per_family, tasks_per_map=tasks_per_map,
        movingai_tasks_per_class=movingai_tasks_per_class, seed=seed,
        tasks={name: ev.n for _, name, ev in groups}, corner_cutting=corner_cutting,
        batch_size=batch_size, precision=precision, safeguard=safeguard)
    title = (f"transpath evaluate-suite: {len(groups)} tables "
             f"({', '.join(f'{s}x{s}' for s in sizes)})")
    files = write_report(total, out, title=title, meta=meta, tables=tables, summary=summary)
    return total, files
