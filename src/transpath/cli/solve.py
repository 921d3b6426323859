"""``transpath solve``: plan on a MovingAI map, for one task or a whole ``.scen`` file.

Orchestration only: reading files (:mod:`transpath.io`), planning the tasks with one
:class:`~transpath.planning.planners.Planner` (the classic algorithms are planners without a
learned map), printing a table or JSON Lines, drawing a plot (:mod:`transpath.plot`).
"""

from __future__ import annotations

import json
import math
from enum import Enum
from pathlib import Path

import numpy as np
import typer

from transpath.algorithms import (
    DEFAULT_WEIGHT,
    NETWORK_MAPS,
    ORACLE_MAPS,
    PLANNERS,
    SOLVE_ALGORITHMS,
    WEIGHTED_PLANNERS,
    PlannerName,
)
from transpath.errors import TranspathError
from transpath.grid import validate_cell
from transpath.io import ScenEntry, read_map, read_scen
from transpath.io.atomic import check_writable_file

#: The classic algorithms of ``--algorithm`` (deprecated: each is a ``--planner`` name).
Algorithm = Enum("Algorithm", {name: name for name in SOLVE_ALGORITHMS}, type=str)

#: The planners of ``--planner`` by kind (from :data:`transpath.algorithms.PLANNERS`).
LEARNED_PLANNERS = tuple(k for k, v in PLANNERS.items() if v.map in NETWORK_MAPS)
CLASSIC_PLANNERS = tuple(k for k, v in PLANNERS.items() if v.map not in NETWORK_MAPS)
ORACLE_BASES = tuple(k for k in LEARNED_PLANNERS if PLANNERS[k].map in ORACLE_MAPS)
#: Relative tolerance of a scen match (see :meth:`ScenEntry.matches`).
MATCH_REL_TOL = 1e-4
#: The keys of one ``--json`` line, in order.
JSON_KEYS = ("start", "goal", "found", "cost", "expansions", "path_len", "scen_optimal",
             "scanned")


# --- argument handling -------------------------------------------------------


def _parse_cell(text: str, option: str) -> tuple[int, int]:
    parts = text.replace(" ", "").split(",")
    try:
        if len(parts) != 2:
            raise ValueError
        return int(parts[0]), int(parts[1])
    except ValueError:
        raise TranspathError(f"{option}: expected R,C (row,col integers), got {text!r}") from None


def _resolve(arg: str, kind: str) -> tuple[Path, str | None]:
    """A file path, or a built-in example name -> (path, example name or None)."""
    from transpath import assets

    p = Path(arg)
    if p.is_dir():
        raise TranspathError(f"{kind} {arg}: is a folder, not a "
                             f"{'.map' if kind == 'MAP' else '.scen'} file")
    if p.exists():
        return p, None
    if arg in assets.EXAMPLES:
        path = assets.example_map(arg) if kind == "MAP" else assets.example_scen(arg)
        return path, arg
    raise TranspathError(f"{kind}: no such file {arg!r} (built-in examples: "
                         f"{', '.join(assets.example_names())})")


def _check_plot_path(plot: Path) -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    fmt = plot.suffix.lstrip(".").lower()
    supported = FigureCanvasAgg.get_supported_filetypes()
    if fmt not in supported:
        raise TranspathError(f"--plot {plot}: unsupported image format {plot.suffix!r} "
                             f"(use .png, .pdf or .svg)")
    check_writable_file(plot, f"--plot {plot}")  # before the work, not after it


def _tasks_from_scen(scen_path: Path, grid: np.ndarray, map_path: Path,
                     limit: int | None) -> list[ScenEntry]:
    entries = read_scen(scen_path)
    if not entries:
        raise TranspathError(f"{scen_path}: no tasks in the scen file")
    h, w = grid.shape
    for i, e in enumerate(entries, start=1):
        if (e.height, e.width) != (h, w):
            raise TranspathError(
                f"{scen_path}: task {i} is for a {e.width} x {e.height} (width x height) map, "
                f"but {map_path} is {w} x {h}")
    entries = entries[:limit] if limit is not None else entries
    for i, e in enumerate(entries, start=1):
        for tag, cell in (("start", e.start), ("goal", e.goal)):
            if grid[cell]:
                raise TranspathError(f"{scen_path}: task {i}: {tag} {cell} (row, col) is a "
                                     f"blocked cell of {map_path}")
    return entries


def _parse_planner(name: str, weight: float | None, weights: str | None) -> PlannerName:
    """``--planner`` (or ``--algorithm``) with ``--weight`` and ``--weights``, checked."""
    parsed = PlannerName.parse(name)
    if weight is not None:
        if not parsed.spec.weighted:
            if weight == parsed.spec.weight:
                weight = None
            else:
                raise TranspathError(f"--weight applies to {', '.join(WEIGHTED_PLANNERS)} "
                                     f"only, not {parsed.spec.name}")
        elif not (math.isfinite(weight) and weight >= 1.0):
            raise TranspathError(f"--weight: must be a number >= 1, got {weight}")
    if weights is not None and not parsed.spec.learned:
        raise TranspathError(f"--weights applies to --planner with a network, not "
                             f"{parsed.spec.name}")
    return PlannerName.parse(name, weight=weight, weights=weights)


# --- the command -------------------------------------------------------------


def solve(
    map_arg: str = typer.Argument(
        ..., metavar="MAP",
        help="MovingAI .map file, or the name of a built-in example map ('example')."),
    scen: str | None = typer.Option(
        None, "--scen", metavar="FILE.scen",
        help="MovingAI .scen file: solve its tasks (x = column, y = row in the file)."),
    start: str | None = typer.Option(None, "--start", metavar="R,C",
                                     help="Start cell as row,col (0-based, row 0 at the top)."),
    goal: str | None = typer.Option(None, "--goal", metavar="R,C", help="Goal cell as row,col."),
    limit: int | None = typer.Option(None, "--limit", min=1, metavar="N",
                                     help="Solve only the first N tasks of the scen file."),
    algorithm: Algorithm | None = typer.Option(
        None, "--algorithm", "-a", case_sensitive=False,
        help="Deprecated, the same as --planner: a classic search algorithm (each is "
             "described above)."),
    weight: float | None = typer.Option(
        None, "--weight", "-w", help=f"Weight of wastar / focal (default {DEFAULT_WEIGHT})."),
    corner_cutting: bool | None = typer.Option(
        None, "--corner-cutting/--no-corner-cutting",
        help="Allow a diagonal move between two blocked cells (only its target must be "
             "free; the TransPath paper's rule) or forbid it (both orthogonal neighbours "
             "must be free too; the MovingAI rule). Default: forbidden with a scen file "
             "(its optimal lengths assume the MovingAI rule), allowed otherwise (the "
             "library default)."),
    json_out: bool = typer.Option(
        False, "--json",
        help="Print JSON Lines, one object per task: start and goal (row, col pairs), found, "
             "cost (null if not found), expansions, path_len (cells), scen_optimal (or null), "
             "scanned (cells scanned by jps's jumps; null for the other algorithms)."),
    plot: Path | None = typer.Option(
        None, "--plot", metavar="OUT.png",
        help="Draw the map, expanded cells, path, start and goal (first task with a scen)."),
    planner: str | None = typer.Option(
        None, "--planner", metavar="NAME",
        help="What plans (default astar): a classic algorithm, "
             f"{', '.join(CLASSIC_PLANNERS)} (each is described above), a learned planner, "
             f"{', '.join(LEARNED_PLANNERS)}, or oracle-<learned> on the ground truth for "
             f"{', '.join(ORACLE_BASES)}; see transpath.planning.planners."),
    weights: str | None = typer.Option(
        None, "--weights", metavar="FILE|official",
        help="Network of --planner: a .safetensors file, or 'official' (the official "
             "TransPath weights, after `transpath weights fetch-official`). Default: the "
             "weights shipped with transpath."),
) -> None:
    """Find paths on a MovingAI map: one --start/--goal task or the tasks of a .scen file.

    Classic planners (--planner, or the deprecated --algorithm): astar; wastar
    (weighted A*, f = g + w*h); focal (Focal Search, FOCAL = open nodes with
    f <= w*f_min); gbfs (greedy best-first); dijkstra
    (cost = distance to the goal, expansions = cells settled by a full
    single-source search); theta (Theta*, any-angle: the path lists turning
    points, cost is its Euclidean length); jps (Jump Point Search: optimal, A*'s
    cost; expansions = jump points expanded, the cells its jumps scanned shown
    apart); jps_plus (JPS+: jps on a jump table built once for the map, faster
    for a .scen file of many tasks). Without a learned model, focal and
    gbfs use the negated octile distance to the goal as their secondary score:
    gbfs is then plain greedy search. The learned planners (focal-ppm, gbfs-ppm, ...)
    are listed under --planner.

    Expansions: nodes taken off the open list and expanded (see the README).

    Exit status: 0 when every task found a path, 1 when some goal was unreachable
    (the results are still printed; with every planner, oracles included), 2 on bad
    input, 130 on Ctrl-C, 141 when the output pipe closes early (`... | head`).

    Examples:

      transpath solve example

      transpath solve city.map --scen city.map.scen --limit 20 --json

      transpath solve city.map --start 10,3 --goal 200,180 --plot path.png
    """
    from rich.console import Console

    map_path, example = _resolve(map_arg, "MAP")
    scen = _check_options(scen, start, goal, limit, example, planner, algorithm)
    name = _parse_planner(planner or getattr(algorithm, "value", None) or "astar", weight,
                          weights)
    if plot is not None:
        _check_plot_path(plot)
    grid = read_map(map_path)
    entries, tasks = _load_tasks(grid, map_path, scen, start, goal, limit)

    out = Console(highlight=False, soft_wrap=False)
    if not out.is_terminal:  # piped or captured: no terminal width to respect
        out = Console(highlight=False, soft_wrap=False, width=120)
    err = Console(stderr=True, highlight=False)
    note = out if not json_out else err
    if corner_cutting is None:
        corner_cutting = entries is None
        if entries is not None:
            note.print("note: corner cutting forbidden (MovingAI rule, assumed by scen optimal "
                       "lengths);\n      pass --corner-cutting to allow it")
    if entries is not None and any(Path(e.map).name != map_path.name for e in entries[:1]):
        err.print(f"warning: the scen tasks name map {entries[0].map!r}, "
                  f"solving them on {map_path}")

    from transpath.planning.planners import Planner, plan_on_grid

    lp = Planner.from_pretrained(name.spec.name, name.weights, corner_cutting=corner_cutting)
    results = plan_on_grid(lp, grid, tasks, expanded_first=plot is not None)
    label = lp.name  # the label of tables and plots

    rows = _rows(tasks, results, entries)
    if json_out:
        for row in rows:
            typer.echo(json.dumps({k: row[k] for k in JSON_KEYS}))
    else:
        _print_table(out, rows, entries, label, corner_cutting, map_path)
    if plot is not None:
        _write_plot(plot, grid, tasks[0], results[0], rows[0], label, map_path, lp)
        note.print(f"plot written to {plot}")
    n_unfound = sum(not row["found"] for row in rows)
    if n_unfound:
        # the documented convention: exit 1 when any task has no path (results are printed)
        note.print(f"{n_unfound} of {len(rows)} task(s): no path from start to goal (exit 1)")
        raise typer.Exit(1)


def _check_options(scen: str | None, start: str | None, goal: str | None, limit: int | None,
                   example: str | None, planner: str | None,
                   algorithm: Algorithm | None) -> str | None:
    """Refuse contradictory options in one line; returns the scen to solve (a built-in
    example map brings its own)."""
    if (start is None) != (goal is None):
        raise TranspathError("--start and --goal must be given together")
    if scen is not None and start is not None:
        raise TranspathError("give either --scen or --start/--goal, not both")
    if scen is None and start is None:
        if example is None:
            raise TranspathError("give a task: --scen FILE.scen, or --start R,C --goal R,C")
        scen = example  # a built-in example comes with its own scen file
    if limit is not None and scen is None:
        raise TranspathError("--limit applies to --scen only")
    if planner is not None and algorithm is not None:
        raise TranspathError("give either --planner or --algorithm, not both")
    return scen


def _load_tasks(grid: np.ndarray, map_path: Path, scen: str | None, start: str | None,
                goal: str | None, limit: int | None
                ) -> tuple[list[ScenEntry] | None, list[tuple[tuple[int, int], tuple[int, int]]]]:
    """(scen entries or None, the (start, goal) tasks) of the command line."""
    if scen is not None:
        scen_path, _ = _resolve(scen, "--scen")
        entries = _tasks_from_scen(scen_path, grid, map_path, limit)
        return entries, [(e.start, e.goal) for e in entries]
    assert start is not None and goal is not None
    s = validate_cell(grid, _parse_cell(start, "--start"), "--start")
    t = validate_cell(grid, _parse_cell(goal, "--goal"), "--goal")
    return None, [(s, t)]


def _rows(tasks: list, results: list, entries: list[ScenEntry] | None) -> list[dict]:
    """One printable row per task (the keys of ``--json``)."""
    rows = []
    for i, ((s, t), r) in enumerate(zip(tasks, results, strict=True)):
        found = bool(r.found)
        rows.append({
            "start": [int(s[0]), int(s[1])],
            "goal": [int(t[0]), int(t[1])],
            "found": found,
            "cost": float(r.cost) if found else None,
            "expansions": int(r.expansions),
            "path_len": int(len(r.path)) if found else 0,
            "scen_optimal": float(entries[i].optimal_length) if entries is not None else None,
            "scanned": getattr(r, "scanned", None),
        })
    return rows


def _write_plot(plot: Path, grid: np.ndarray, task: tuple, result: object, row: dict,
                label: str, map_path: Path, lp: object) -> None:
    """--plot: the first task's search, with the planner's map as the overlay."""
    from transpath.plot import plot_search, save_figure

    title = f"{label} on {map_path.name}: " + (
        f"cost {row['cost']:.4f}, {row['expansions']} expansions"
        if row["found"] else f"no path, {row['expansions']} expansions")
    overlay, overlay_label, overlay_range = None, "overlay", None
    mode = lp.mode  # type: ignore[attr-defined]
    if mode in NETWORK_MAPS:
        from transpath.plot import overlay_map

        overlay = overlay_map(result.predicted, mode)  # type: ignore[attr-defined]
        kind = "ground-truth" if lp.spec.oracle else "predicted"  # type: ignore[attr-defined]
        overlay_label = f"{kind} " + {"ppm": "PPM (path probability)", "cf": "cf = h / h*",
                                      "h": "h* (cost to goal)"}.get(mode, f"{mode} map")
        if overlay is not None and mode == "h":  # drawn as h* / max: the bar reads h*
            overlay_range = (0.0, float(np.max(result.predicted, initial=0.0)))  # type: ignore[attr-defined]
    fig = plot_search(grid, result, title=title, start=task[0], goal=task[1],
                      overlay=overlay, overlay_label=overlay_label, overlay_range=overlay_range)
    save_figure(fig, plot)


def _print_table(out, rows: list[dict], entries: list[ScenEntry] | None, label: str,
                 corner_cutting: bool, map_path: Path) -> None:
    from rich import box
    from rich.table import Table

    rule = "allowed" if corner_cutting else "forbidden"
    table = Table(title=f"{label} on {map_path.name} (corner cutting {rule})",
                  box=box.SIMPLE_HEAD, title_justify="left")
    scans = any(row["scanned"] is not None for row in rows)
    for name in ("#", "start", "goal", "found", "cost", "expansions", "path_len"):
        table.add_column(name, justify="right" if name not in ("start", "goal") else "left")
    if scans:
        table.add_column("scanned", justify="right")
    if entries is not None:
        table.add_column("optimal", justify="right")
        table.add_column("diff", justify="right")
        table.add_column("match", justify="center")
    matched, worst, unfound = 0, 0.0, 0
    for i, row in enumerate(rows):
        cells = [str(i + 1), f"{row['start'][0]},{row['start'][1]}",
                 f"{row['goal'][0]},{row['goal'][1]}", "yes" if row["found"] else "no",
                 f"{row['cost']:.4f}" if row["found"] else "-", str(row["expansions"]),
                 str(row["path_len"])]
        if scans:
            cells.append(str(row["scanned"]) if row["scanned"] is not None else "-")
        if entries is not None:
            e = entries[i]
            if row["found"]:
                diff = row["cost"] - e.optimal_length
                ok = e.matches(row["cost"], MATCH_REL_TOL)
                worst = max(worst, abs(diff))
                cells += [f"{e.optimal_length:.4f}", f"{diff:+.2e}", "yes" if ok else "NO"]
            else:
                ok = False
                unfound += 1
                cells += [f"{e.optimal_length:.4f}", "-", "NO"]
            matched += ok
        table.add_row(*cells)
    out.print(table)
    if entries is not None:
        extra = f"; {unfound} not found" if unfound else ""
        tol = f"|cost - optimal| <= {MATCH_REL_TOL:g} x optimal"
        places = entries[0].optimal_decimals
        if places is not None and places <= 3:
            tol += f" or <= {0.5 * 10.0 ** -places:g} (the file rounds to {places} decimals)"
        out.print(f"matched {matched} / {len(rows)} scen optimal lengths ({tol}); "
                  f"largest |cost - optimal| {worst:.3g}{extra}")
