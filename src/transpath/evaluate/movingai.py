"""Learned planners on MovingAI maps at native size, on their own ``.scen`` tasks
(``transpath evaluate-movingai``).

* **Maps**: ``.map`` files or names looked up as in :mod:`transpath.evaluate.ood`; each
  one's ``.scen`` is ``<maps>/../scen/<name>.map.scen`` or ``<name>.map.scen`` beside
  the map, unless given.
* **Tasks**: the ``buckets`` longest buckets of each ``.scen`` (0 = all), at most
  ``per_bucket`` tasks of each (file order) among those with hardness >= ``min_hardness``
  (1.05, as every other evaluation here: on a task whose optimal path is the octile line,
  A* with exact ties expands only the path, and no guidance can beat it; a map with no such
  task in those buckets is left out with a note). A* runs on every task as the reference;
  under the ``.scen`` rule (no corner cutting) its cost must equal the file's optimal
  length -- a mismatch stops the run, as a wrong map or a broken search would.
  Hardness = optimal cost / octile(start, goal).
* **Report** (same files as ``transpath evaluate``): tables overall, per map class
  (:func:`map_class`), per map and per map x bucket, and an end-to-end table: network
  (guidance) ms, search ms and their sum per task against A*'s search ms, all measured
  in this run. Learned PPM planners guide these maps through :mod:`transpath.planning.pyramid`.
"""

from __future__ import annotations

import dataclasses
import re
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
    evaluate_groups,
    format_table,
    md_table,
    run_meta,
    write_report,
)
from transpath.evaluate.ood import resolve_map
from transpath.evaluate.tasks import Task
from transpath.executor import Executor
from transpath.planning.network import DEFAULT_PRECISION

#: The default planners of the command: the reference, Jump Point Search (the fastest
#: classical planner here) and the PPM planners.
DEFAULT_PLANNERS: tuple[str, ...] = ("astar", "jps", "focal-ppm", "gbfs-ppm")
CLASSES: tuple[str, ...] = ("city", "game", "maze", "random", "room")


def map_class(name: str) -> str:
    """The benchmark family of a MovingAI map name: city (``Berlin_1_256``), maze,
    random, room (``8room_000``) or game (everything else: Baldur's Gate, Dragon Age,
    StarCraft, ...)."""
    stem = Path(name).stem
    if stem.startswith("maze"):
        return "maze"
    if stem.startswith("random"):
        return "random"
    if re.fullmatch(r"\d+room_\d+", stem):
        return "room"
    if re.fullmatch(r"[A-Za-z]+_\d+_(256|512|1024)", stem):
        return "city"
    return "game"


def default_maps() -> list[str]:
    """Every ``.map`` of the first MovingAI maps folder that exists (sorted)."""
    from transpath.evaluate.ood import movingai_dirs

    for d in movingai_dirs():
        found = sorted(d.glob("*.map")) if d.is_dir() else []
        if found:
            return [str(p) for p in found]
    raise TranspathError("evaluate-movingai: no maps given and no MovingAI maps folder found "
                         "(give --maps, or set $TRANSPATH_MOVINGAI_DIR)")


def resolve_scen(map_path: Path, scen: str | Path | None = None) -> Path:
    """The ``.scen`` file of ``map_path`` (``scen`` if given)."""
    if scen is not None:
        p = Path(scen)
        if not p.is_file():
            raise TranspathError(f"--scen {p}: no such file")
        return p
    name = map_path.name + ".scen"
    for p in (map_path.parent.parent / "scen" / name, map_path.parent / name):
        if p.is_file():
            return p
    raise TranspathError(f"{map_path}: no {name} in {map_path.parent.parent / 'scen'} or beside "
                         "the map (give it with --scen)")


def scen_tasks(map_path: Path, scen_path: Path, *, buckets: int = 2,
               per_bucket: int | None = 10, min_hardness: float = 1.0) -> list[Task]:
    """The selected tasks of one map (module docstring): the first ``per_bucket`` of each
    kept bucket whose hardness (optimal length / octile distance) is >= ``min_hardness``;
    checks that they fit the map."""
    from transpath.grid import octile
    from transpath.io import read_map, read_scen

    grid = read_map(map_path)
    entries = read_scen(scen_path)
    if not entries:
        raise TranspathError(f"{scen_path}: no tasks")
    h, w = grid.shape
    bad = [e for e in entries if (e.height, e.width) != (h, w)]
    if bad:
        raise TranspathError(f"{scen_path}: tasks are for a {bad[0].width}x{bad[0].height} map "
                             f"(width x height), but {map_path.name} is {w}x{h}")
    keep = sorted({e.bucket for e in entries})
    if buckets > 0:
        keep = keep[-buckets:]
    tasks = []
    for b in keep:
        chosen = []
        for e in (e for e in entries if e.bucket == b):
            if per_bucket is not None and len(chosen) >= per_bucket:
                break
            for cell, what in ((e.start, "start"), (e.goal, "goal")):
                if grid[cell]:
                    raise TranspathError(f"{scen_path}: bucket {b}: {what} (row, col) {cell} "
                                         f"is blocked on {map_path.name}")
            h0 = float(octile(e.start, e.goal))
            hard = e.optimal_length / h0 if h0 > 0 else 1.0
            if min_hardness <= 1.0 or hard >= min_hardness:  # 1: every task
                chosen.append(Task(grid, e.start, e.goal, float(e.optimal_length), hard, corner_cutting=False,
                                    group=map_path.stem, bucket=b, entry=e))
        tasks.extend(chosen)
    return tasks


def _check_astar(ev: Evaluation, tasks: Sequence[Task], scen: Path) -> None:
    for i, t in enumerate(tasks):
        c = float(ev.astar_cost[i])
        if not t.entry.matches(c):
            raise TranspathError(f"{scen}: bucket {t.bucket}: A* cost {c:.4f} from {t.start} "
                                 f"to {t.goal} differs from the file's optimal length "
                                 f"{t.entry.optimal_length:.4f}")


def end_to_end_table(groups: Sequence[tuple[str, Evaluation]]) -> str:
    """Per group: each planner's network, search and total ms per task and the total
    against A*'s search time (< 1: faster than A* end to end)."""
    header = ["Tasks", "n", "A* search ms", "Planner", "Network ms", "Search ms",
              "Total ms", "Total / A*"]
    rows = []
    for name, ev in groups:
        n = max(1, ev.n)
        a_ms = 1000.0 * ev.search_s.get("astar", float("nan")) / n
        for label in ev.labels:
            if label == "astar":
                continue
            net = 1000.0 * ev.network_s[label] / n
            srch = 1000.0 * ev.search_s[label] / n
            rows.append([name, str(ev.n), f"{a_ms:.2f}", label, f"{net:.1f}", f"{srch:.2f}",
                         f"{net + srch:.1f}", f"{(net + srch) / a_ms:.1f}x" if a_ms > 0 else "-"])
    return md_table(header, rows) + (
        "\n\nNetwork ms: wall-clock guidance time per task (network, pooling, stitching, "
        "coarse routes; batched over the map's tasks); search ms: CPU time of the final "
        "compiled search; A* search ms: the reference's CPU time on the same tasks.\n")


def run_evaluation_movingai(out: str | Path, maps: Sequence[str | Path], *,
                            scens: Sequence[str | Path] | None = None, buckets: int = 2,
                            per_bucket: int | None = 10, min_hardness: float = 1.05,
                            planners: Sequence[str] | None = None,
                            weights_dir: str | Path | None = None,
                            corner_cutting: bool = False, device: str | None = None,
                            precision: str = DEFAULT_PRECISION, batch_size: int = 64,
                            engine: str = "torch", progress: bool = True,
                            log: Callable[[str], None] | None = None,
                            executor: Executor | None = None, chunk_tasks: int = CHUNK_TASKS
                            ) -> tuple[Evaluation, dict[str, Path]]:
    """``transpath evaluate-movingai``: planners on MovingAI maps at native size.

    ``executor``: the tasks of every map run there, in chunks of ``chunk_tasks``
    (:func:`~transpath.evaluate.evaluate_groups`). Returns the joined evaluation and
    the written files (see the module docstring).
    """
    log = log or (lambda s: None)
    started = time.perf_counter()
    if not maps:
        raise TranspathError("evaluate-movingai: give at least one map")
    if buckets < 0:
        raise TranspathError(f"--buckets: must be >= 0, got {buckets}")
    if per_bucket is not None and per_bucket < 1:
        raise TranspathError(f"--per-bucket: must be >= 1, got {per_bucket}")
    if not min_hardness >= 1.0:
        raise TranspathError(f"--min-hardness: must be >= 1, got {min_hardness}")
    if scens is not None and len(scens) != len(maps):
        raise TranspathError(f"--scen: give one per map ({len(maps)}), got {len(scens)}")
    check_out_dir(out)
    todo, left_out = [], []
    for i, m in enumerate(maps):
        path = resolve_map(m)
        scen = resolve_scen(path, None if scens is None else scens[i])
        tasks = scen_tasks(path, scen, buckets=buckets, per_bucket=per_bucket,
                           min_hardness=min_hardness)
        if tasks:
            todo.append((path, scen, tasks))
        else:
            left_out.append(path.stem)
            log(f"{path.stem}: no task of the chosen buckets has hardness >= {min_hardness:g} "
                "(A* expands only the path there); left out")
    if not todo:
        raise TranspathError(f"evaluate-movingai: no task has hardness >= {min_hardness:g} "
                             "(lower --min-hardness)")
    items = list(planners) if planners else list(DEFAULT_PLANNERS)
    if "astar" not in items:
        items = ["astar", *items]
    recipe = PlannerRecipe(tuple(items), corner_cutting=corner_cutting,
                           weights_dir=None if weights_dir is None else str(weights_dir),
                           device=device, precision=precision, batch_size=batch_size,
                           engine=engine)
    plist, notes = recipe.build()
    for note in notes:
        log(note)
    evs = evaluate_groups([(path.stem, tasks) for path, _, tasks in todo], plist,
                          recipe=recipe, executor=executor, batch_size=batch_size,
                          n_examples=1, chunk_tasks=chunk_tasks, progress=progress,
                          desc="evaluate-movingai")
    per_map: list[tuple[str, Evaluation]] = []
    per_bucket_ev: list[tuple[str, Evaluation]] = []
    for (path, scen, tasks), ev in zip(todo, evs, strict=True):
        if not corner_cutting:
            _check_astar(ev, tasks, scen)
        per_map.append((path.stem, ev))
        b = np.array([t.bucket for t in tasks])
        for bucket in sorted(set(b.tolist())):
            per_bucket_ev.append((f"{path.stem} bucket {bucket}", ev.subset(b == bucket)))
        log(f"{path.stem}: {ev.n} tasks done")
    total = Evaluation.concat([ev for _, ev in per_map])
    classes = [(c, Evaluation.concat([ev for name, ev in per_map if map_class(name) == c]))
               for c in CLASSES if any(map_class(name) == c for name, _ in per_map)]
    tables = format_table(total, "Overall")
    for c, ev in classes:
        tables += "\n" + format_table(ev, f"class {c}", caption=False)
    for name, ev in per_map:
        tables += "\n" + format_table(ev, name, caption=False)
    for name, ev in per_bucket_ev:
        tables += "\n" + format_table(ev, name, caption=False)
    tables += "\n## End to end (per map)\n\n" + end_to_end_table(per_map)
    summary = {"overall": total.summary(), **{f"class:{c}": ev.summary() for c, ev in classes},
               **{name: ev.summary() for name, ev in per_map},
               **{name: ev.summary() for name, ev in per_bucket_ev}}
    meta = run_meta(
        "evaluate-movingai", plist, executor=executor, started=started,
        maps=[str(p) for p, _, _ in todo], scens=[str(s) for _, s, _ in todo],
        buckets=buckets, per_bucket=per_bucket, min_hardness=min_hardness, left_out=left_out,
        tasks={name: ev.n for name, ev in per_map}, corner_cutting=corner_cutting,
        batch_size=batch_size, precision=precision, engine=engine,
        pyramid={k: dataclasses.asdict(p.pyramid) for k, p in plist.items()
                 if p.mode == "ppm"})
    title = (f"transpath evaluate-movingai: {', '.join(p.stem for p, _, _ in todo)} at native "
             f"size ({'longest ' + str(buckets) if buckets else 'all'} buckets, hardness >= "
             f"{min_hardness:g})")
    if left_out:
        title += f"; left out (no task that hard): {', '.join(left_out)}"

    files = write_report(total, out, title=title, meta=meta, tables=tables, summary=summary)
    return total, files
