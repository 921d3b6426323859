"""Out-of-distribution evaluation on MovingAI maps (``transpath evaluate-ood``).

The paper tests models trained on 64x64 TMP maps on city, maze and game maps
rescaled to 64x64 and 128x128. Here:

* **Maps**: by default ``Berlin_1_256``, ``maze512-32-0`` and ``BigGameHunters``,
  looked up in ``$TRANSPATH_MOVINGAI_DIR`` or ``transpath data fetch-movingai``'s cache
  (``~/.cache/transpath/movingai``); or any ``.map`` files given by path.
* **Resampling** (:func:`rescale_grid`) to ``size x size`` (the aspect ratio is not
  kept): every output cell covers an ``(H / size) x (W / size)`` block of source
  cells, fractional overlaps weighted by area. ``method='max'`` (default) blocks a
  cell when any part of its block is blocked -- the usual conservative
  occupancy-grid downsampling: every wall survives (a path on the small map never
  crosses a wall of the original), narrow passages may close. ``method='fraction'``
  blocks a cell when at least ``threshold`` (0.5) of its block is blocked: closer
  obstacle density, but thin walls vanish (maze512-32-0's one-cell walls disappear
  entirely at 64x64 and 128x128, leaving an empty map with no hard task).
  Measured obstacle density (original / max / fraction 0.5): Berlin_1_256 0.275 /
  0.442 / 0.283 at 64, 0.330 / 0.306 at 128; maze512-32-0 0.032 / 0.252 / 0.0 at
  64, 0.127 / 0.0 at 128; BigGameHunters 0.317 / 0.403 / 0.316 at 64, 0.349 /
  0.331 at 128.
* **Tasks** (:func:`ood_tasks`): the dataset's rule (goal uniform among free cells
  of areas of >= 32 cells; start uniform among the farthest third of the cells
  reachable from the goal), redrawn until the task's hardness is >= 1.05; ground
  truth (for oracle rows) computed on demand with the planners' corner-cutting rule.

The report has one table per map and size plus an overall one; summary.json is
keyed ``"overall"`` and ``"<map>@<size>"``, each a planner-keyed summary as in
:mod:`transpath.evaluate`.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from transpath.errors import TranspathError
from transpath.evaluate import (
    CHUNK_TASKS,
    Evaluation,
    PlannerRecipe,
    check_out_dir,
    default_planner_labels,
    evaluate_groups,
    format_table,
    run_meta,
    write_report,
)
from transpath.evaluate.tasks import Task
from transpath.executor import Executor
from transpath.grid import rescale_grid
from transpath.planning.network import DEFAULT_PRECISION

#: The paper's out-of-distribution maps.
DEFAULT_OOD_MAPS: tuple[str, ...] = ("Berlin_1_256", "maze512-32-0", "BigGameHunters")
DEFAULT_SIZES: tuple[int, ...] = (64, 128)


def movingai_dirs() -> list[Path]:
    """Folders searched for MovingAI maps given by name, in order."""
    dirs = []
    if os.environ.get("TRANSPATH_MOVINGAI_DIR"):
        dirs.append(Path(os.environ["TRANSPATH_MOVINGAI_DIR"]))
    from transpath.data.movingai import default_movingai_dir

    dirs.append(default_movingai_dir())
    return list(dict.fromkeys(dirs))


def resolve_map(arg: str | Path) -> Path:
    """A ``.map`` path, or a map name (with or without ``.map``) in :func:`movingai_dirs`."""
    p = Path(arg)
    if p.is_file():
        return p
    name = p.name if p.suffix == ".map" else p.name + ".map"
    for d in movingai_dirs():
        cand = d / name
        if cand.is_file():
            return cand
    raise TranspathError(f"--maps: no such map file {str(arg)!r}; get it with `transpath data "
                         f"fetch-movingai {p.stem}`, or give the path of a .map file")


#: the suite's and evaluate-ood's tasks are the one evaluation Task (the old name kept)
OODTask = Task


def ood_tasks(grid: np.ndarray, n: int, *, min_hardness: float = 1.05, seed: int = 0,
              corner_cutting: bool = True, max_draws: int | None = None) -> list[OODTask]:
    """Up to ``n`` tasks with hardness >= ``min_hardness`` on ``grid`` by the dataset's
    start/goal rule (see the module docstring); draws at most ``max_draws`` (default
    ``50 * n``) candidates, so a map with few hard tasks yields fewer."""
    from transpath.data.groundtruth import sample_tasks
    from transpath.grid import octile

    rng = np.random.default_rng(seed)
    limit = 50 * n if max_draws is None else max_draws
    out: list[OODTask] = []
    drawn = 0
    w = grid.shape[1]
    while len(out) < n and drawn < limit:
        k = min(256, limit - drawn)
        for s, g, dist in sample_tasks(grid, k, rng, corner_cutting=corner_cutting):
            cost = float(dist[s[0] * w + s[1]])
            o = octile(s, g)
            hard = cost / o if o > 0 else 1.0
            if hard >= min_hardness - 1e-12 and math.isfinite(cost):
                out.append(OODTask(grid, (int(s[0]), int(s[1])), (int(g[0]), int(g[1])),
                                   cost, hard, corner_cutting))
                if len(out) == n:
                    break
        drawn += k
    return out


def _ood_task_sets(paths: Sequence[Path], sizes: Sequence[int], n_tasks: int,
                   min_hardness: float, method: str, threshold: float, seed: int,
                   corner_cutting: bool, log: Callable[[str], None]
                   ) -> list[tuple[str, list[OODTask]]]:
    """Every map read, rescaled and given its tasks before any planner runs: a bad or
    degenerate map is refused or skipped (logged) up front, not after hours of work."""
    from transpath.io import read_map

    todo: list[tuple[str, list[OODTask]]] = []
    for pi, path in enumerate(paths):
        grid = read_map(path)
        for si, size in enumerate(sizes):
            small = rescale_grid(grid, size, method=method, threshold=threshold)
            name = f"{path.stem}@{size}"
            try:
                tasks = ood_tasks(small, n_tasks, min_hardness=min_hardness,
                                  seed=seed * 1000 + pi * 10 + si, corner_cutting=corner_cutting)
            except TranspathError as e:
                log(f"warning: {name}: skipped ({e})")
                continue
            if not tasks:
                log(f"warning: {name}: no tasks with hardness >= {min_hardness:g}; skipped")
                continue
            if len(tasks) < n_tasks:
                log(f"{name}: only {len(tasks)} tasks with hardness >= {min_hardness:g} found")
            todo.append((name, tasks))
    return todo


def run_evaluation_ood(out: str | Path, *, maps: Sequence[str | Path] | None = None,
                       sizes: Sequence[int] = DEFAULT_SIZES, n_tasks: int = 1000,
                       planners: Sequence[str] | None = None, compare: str | None = None,
                       weights_dir: str | Path | None = None, min_hardness: float = 1.05,
                       method: str = "max", threshold: float = 0.5,
                       corner_cutting: bool = True, device: str | None = None,
                       precision: str = DEFAULT_PRECISION, batch_size: int = 64, seed: int = 0,
                       progress: bool = True, log: Callable[[str], None] | None = None,
                       executor: Executor | None = None, chunk_tasks: int = CHUNK_TASKS
                       ) -> tuple[Evaluation, dict[str, Path]]:
    """``transpath evaluate-ood``: every planner on rescaled MovingAI maps; writes the report.

    ``executor``: the tasks of every map and size run there, in chunks of
    ``chunk_tasks`` (:func:`~transpath.evaluate.evaluate_groups`). Returns the joined
    evaluation (all maps and sizes) and the written files.
    """
    log = log or (lambda s: None)
    started = time.perf_counter()
    if n_tasks < 1:
        raise TranspathError(f"--tasks: must be >= 1, got {n_tasks}")
    sizes = [int(s) for s in sizes]
    if not sizes or min(sizes) < 8:
        raise TranspathError(f"--sizes: need sizes >= 8, got {sizes}")
    paths = [resolve_map(m) for m in (maps or DEFAULT_OOD_MAPS)]
    check_out_dir(out)
    todo = _ood_task_sets(paths, sizes, n_tasks, min_hardness, method, threshold, seed,
                          corner_cutting, log)
    if not todo:
        raise TranspathError("evaluate-ood: no tasks on any map")
    explicit = planners is not None
    items = list(planners) if explicit else default_planner_labels(compare)
    if explicit and compare is not None:
        items += [x for x in default_planner_labels(compare) if x.startswith("official-")
                  and x not in items]
    recipe = PlannerRecipe(tuple(items), corner_cutting=corner_cutting,
                           weights_dir=None if weights_dir is None else str(weights_dir),
                           device=device, precision=precision, batch_size=batch_size,
                           skip_missing=not explicit)
    plist, notes = recipe.build()
    for note in notes:
        log(note)
    evs = evaluate_groups(todo, plist, recipe=recipe.built(plist), executor=executor,
                          batch_size=batch_size, n_examples=1, chunk_tasks=chunk_tasks,
                          progress=progress, desc="evaluate-ood")
    groups = [(name, ev) for (name, _), ev in zip(todo, evs, strict=True)]
    total = Evaluation.concat(evs)
    tables = format_table(total, "Overall")
    for name, ev in groups:
        tables += "\n" + format_table(ev, name, caption=False)
    summary = {"overall": total.summary(), **{name: ev.summary() for name, ev in groups}}
    meta = run_meta(
        "evaluate-ood", plist, executor=executor, started=started, skipped=notes,
        maps=[str(p) for p in paths], sizes=sizes, tasks_per_map_and_size=n_tasks,
        tasks={name: ev.n for name, ev in groups}, min_hardness=min_hardness,
        resample={"method": method, "threshold": threshold}, seed=seed,
        corner_cutting=corner_cutting, batch_size=batch_size, precision=precision)
    title = (f"transpath evaluate-ood: {', '.join(p.stem for p in paths)} at "
             f"{', '.join(f'{s}x{s}' for s in sizes)} ({method} resampling)")
    files = write_report(total, out, title=title, meta=meta, tables=tables, summary=summary)
    return total, files
