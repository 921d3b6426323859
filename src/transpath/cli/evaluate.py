"""``transpath evaluate``, ``evaluate-ood``, ``evaluate-movingai`` and ``demo``.

Orchestration only: argument handling here, the work in :mod:`transpath.evaluate`,
:mod:`transpath.evaluate.ood`, :mod:`transpath.evaluate.movingai` and :mod:`transpath.evaluate.demo`.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import typer

from transpath.algorithms import PLANNER_NAMES, SUITE_PLANNERS
from transpath.errors import TranspathError
from transpath.io.atomic import check_writable_folder

#: typer context settings of the commands that take space-separated list values.
EXTRA_ARGS = {"allow_extra_args": True}


def _split_list(values: list[str] | None, extra: list[str] | None = None) -> list[str] | None:
    """Repeated and/or comma-separated option values (plus space-separated extras)."""
    out: list[str] = []
    for v in [*(values or []), *(extra or [])]:
        out += [x.strip() for x in v.split(",") if x.strip()]
    return out or None


def _set_threads(threads: int | None) -> None:
    if threads is not None:
        import torch

        if threads < 1:
            raise TranspathError(f"--threads: must be >= 1, got {threads}")
        torch.set_num_threads(threads)


def _print(text: str) -> None:
    typer.echo(text)


def _report(files: dict[str, Path]) -> None:
    """Print a written report's table, then (on stderr) the files written."""
    _print(files["table.md"].read_text().rstrip())
    typer.echo(f"wrote {', '.join(str(f) for f in files.values())}", err=True)


def _extras(ctx: typer.Context) -> list[str]:
    bad = [a for a in ctx.args if a.startswith("-")]
    if bad:
        raise TranspathError(f"unknown option {bad[0]!r} (see --help)")
    return list(ctx.args)


def _run_and_report(run: Any, ex_opts: tuple[str, str | None, int | None, int], *args: Any,
                    **kwargs: Any) -> None:
    """Run one evaluation (``run``: a ``run_evaluation*`` function) on the executor of
    ``ex_opts`` (``--executor``, ``--address``, ``--workers``, ``--chunk-tasks``), notes on
    stderr, then print its table and the files written."""
    kind, address, workers, chunk_tasks = ex_opts
    with _executor(kind, address, workers) as ex:
        _, files = run(*args, log=lambda s: typer.echo(s, err=True), executor=ex,
                       chunk_tasks=chunk_tasks, **kwargs)
    _report(files)


def _executor_options() -> dict:
    """``--executor``, ``--address``, ``--workers``, ``--chunk-tasks`` (one set per command)."""
    return {
        "executor": typer.Option(
            "local", "--executor", help="local (in this process) or ray (chunks of "
            "--chunk-tasks tasks on a Ray cluster; pip install 'transpath[cluster]'). Same "
            "summary.json either way."),
        "address": typer.Option(
            None, "--address", help="--executor ray: the cluster's address (HOST:PORT, or "
            "'auto' for the one `ray start` runs here); default: start a local Ray "
            "instance."),
        "workers": typer.Option(
            None, "--workers", min=1, help="--executor ray without --address: CPUs of the "
            "local Ray instance (default: all)."),
        "chunk_tasks": typer.Option(
            256, "--chunk-tasks", min=1, help="--executor ray: tasks per work unit "
            "(rounded up to whole --batch-size batches)."),
    }


_EXEC = _executor_options()


def _maps_option(default: str) -> Any:
    """The ``--maps`` option of the MovingAI evaluations; ``default`` ends its help."""
    return typer.Option(
        None, "--maps", metavar="MAP",
        help="MovingAI .map files or names (space- or comma-separated, or repeated), looked "
             "up in $TRANSPATH_MOVINGAI_DIR, then `transpath data fetch-movingai`'s cache "
             f"(~/.cache/transpath/movingai). Default: {default}")
#: the options every evaluation command takes the same way
_RUN = {
    "out": typer.Option(..., "--out", metavar="OUT_DIR", help="Folder for the report."),
    "device": typer.Option(None, "--device",
                           help="torch device (default: cuda if available, else cpu)."),
    "precision": typer.Option("fp32", "--precision",
                              help="Network precision: fp32 (the default everywhere), bf16 "
                                   "or auto (bf16 where the hardware has it)."),
    "batch_size": typer.Option(64, "--batch-size", min=1, help="Tasks per network call."),
    "threads": typer.Option(None, "--threads", help="torch CPU threads."),
    "progress": typer.Option(True, "--progress/--no-progress", help="Progress bars."),
}


@contextlib.contextmanager
def _executor(kind: str, address: str | None, workers: int | None) -> Iterator[Any]:
    """The evaluation's executor: None (this process) for ``local``, else a started one."""
    if kind == "local":
        if address is not None or workers is not None:
            raise TranspathError(f"{'--address' if address is not None else '--workers'}: "
                                 "only with --executor ray (a local evaluation runs in "
                                 "this process)")
        yield None
        return
    from transpath.executor import make_executor

    with make_executor(kind, workers=workers, address=address) as ex:
        yield ex


_PLANNERS_HELP = (
    "Planners to evaluate, comma- or space-separated or repeated: "
    f"{', '.join(PLANNER_NAMES)}; wastar and focal-ppm take a -w<weight> suffix "
    "(focal-ppm-w4); NAME@FILE.safetensors or NAME@official picks a learned planner's "
    "weights. Default: all (learned ones without weights are skipped with a note).")


_SAFEGUARD_HELP = ("Learned planners stop after an expansion budget and fall back to A* "
                   "(both searches counted; transpath.planning.safeguard). --no-safeguard: the "
                   "learned search alone.")


def evaluate(
    ctx: typer.Context,
    data: Path = typer.Option(..., "--data", metavar="DIR",
                              help="Dataset folder (built by `transpath data build`)."),
    out: Path = _RUN["out"],
    split: str = typer.Option("test", "--split", help="Split: train, val or test."),
    planners: list[str] | None = typer.Option(None, "--planners", help=_PLANNERS_HELP),
    limit: int | None = typer.Option(None, "--limit", min=1, metavar="N",
                                     help="Evaluate a seeded random sample of N tasks."),
    min_hardness: float = typer.Option(1.05, "--min-hardness",
                                       help="Only tasks with hardness >= this."),
    compare: str | None = typer.Option(
        None, "--compare", metavar="official",
        help="Add rows with the official TransPath weights (official-wastar-cf, "
             "official-focal-ppm, official-gbfs-ppm; run `transpath weights fetch-official` "
             "first)."),
    weights_dir: Path | None = typer.Option(
        None, "--weights-dir", metavar="DIR",
        help="Folder with ppm.safetensors and cf/h.safetensors (or one field.safetensors for both) to use instead of the shipped weights."),
    ablation: bool = typer.Option(
        False, "--ablation",
        help="Add the ablation rows focal-ppm-w4 and oracle-focal-ppm-w4 "
             "(Focal Search with w = 4; focal-ppm-paper-w4 is the paper's own). For transformer vs CNN use --min-hardness 1.5 "
             "--planners focal-ppm@paper.safetensors,focal-ppm@cnn.safetensors."),
    corner_cutting: bool | None = typer.Option(
        None, "--corner-cutting/--no-corner-cutting",
        help="Move rule (default: the one the dataset was built with)."),
    device: str | None = _RUN["device"],
    precision: str = _RUN["precision"],
    batch_size: int = _RUN["batch_size"],
    examples: int = typer.Option(4, "--examples", min=0, help="Tasks drawn in examples.png."),
    seed: int = typer.Option(0, "--seed", help="Seed of the --limit sample."),
    threads: int | None = _RUN["threads"],
    progress: bool = _RUN["progress"],
    safeguard: bool = typer.Option(True, "--safeguard/--no-safeguard", help=_SAFEGUARD_HELP),
    executor: str = _EXEC["executor"],
    address: str | None = _EXEC["address"],
    workers: int | None = _EXEC["workers"],
    chunk_tasks: int = _EXEC["chunk_tasks"],
) -> None:
    """Evaluate planners against A* on a dataset split and write a report.

    Writes table.md, summary.json, tasks.csv, boxplots.png, examples.png and
    meta.json into OUT_DIR.

    Metrics per planner (the paper's Table 1): Optimal Found Ratio (%), Cost Ratio
    (%) and Expansions Ratio (%) vs A* as mean ± std, bound violations, and the
    network / search time per batch of 64 tasks measured in the same run.

    Example: transpath evaluate --data data/tmp --limit 500 --compare official --out out/eval
    """
    _set_threads(threads)
    from transpath.evaluate import PLANNER_NAMES, run_evaluation

    items = _split_list(planners, _extras(ctx))
    if ablation:
        items = (items or list(PLANNER_NAMES)) + ["focal-ppm-w4", "oracle-focal-ppm-w4"]
    _run_and_report(
        run_evaluation, (executor, address, workers, chunk_tasks),
        data, out, split=split, planners=items, limit=limit, min_hardness=min_hardness,
        compare=compare, weights_dir=weights_dir, corner_cutting=corner_cutting,
        device=device, precision=precision, batch_size=batch_size, n_examples=examples,
        seed=seed, progress=progress, safeguard=safeguard)


def evaluate_ood(
    ctx: typer.Context,
    out: Path = _RUN["out"],
    maps: list[str] | None = _maps_option("Berlin_1_256 maze512-32-0 BigGameHunters."),
    sizes: list[str] | None = typer.Option(None, "--sizes", metavar="N",
                                           help="Rescaled sizes (default 64 128)."),
    tasks: int = typer.Option(1000, "--tasks", min=1, help="Tasks per map and size."),
    planners: list[str] | None = typer.Option(None, "--planners", help=_PLANNERS_HELP),
    compare: str | None = typer.Option(None, "--compare", metavar="official",
                                       help="Add the official TransPath rows."),
    weights_dir: Path | None = typer.Option(None, "--weights-dir", metavar="DIR",
                                            help="Folder with ppm.safetensors and cf/h.safetensors (or field.safetensors)."),
    resample: str = typer.Option(
        "max", "--resample",
        help="max: a cell is blocked if any part of it is (keeps every wall); fraction: "
             "blocked if at least --threshold of it is."),
    threshold: float = typer.Option(0.5, "--threshold", help="Blocked share for --resample "
                                    "fraction."),
    min_hardness: float = typer.Option(1.05, "--min-hardness", help="Task hardness floor."),
    corner_cutting: bool = typer.Option(True, "--corner-cutting/--no-corner-cutting",
                                        help="Move rule (default: the paper's, allowed)."),
    device: str | None = _RUN["device"],
    precision: str = _RUN["precision"],
    batch_size: int = _RUN["batch_size"],
    seed: int = typer.Option(0, "--seed", help="Task seed."),
    threads: int | None = _RUN["threads"],
    progress: bool = _RUN["progress"],
    executor: str = _EXEC["executor"],
    address: str | None = _EXEC["address"],
    workers: int | None = _EXEC["workers"],
    chunk_tasks: int = _EXEC["chunk_tasks"],
) -> None:
    """Out-of-distribution test on MovingAI maps rescaled to 64x64 and 128x128.

    Tasks with hardness >= 1.05 by the dataset's start/goal rule; one table per map
    and size plus an overall one (same files as `transpath evaluate`).

    Space-separated values after --maps / --sizes are accepted (--sizes 64 128).
    """
    _set_threads(threads)
    from transpath.evaluate.ood import DEFAULT_SIZES, run_evaluation_ood

    extra = _extras(ctx)
    size_extra = [a for a in extra if a.isdigit()]
    map_extra = [a for a in extra if not a.isdigit()]
    if map_extra and maps is None:
        raise TranspathError(f"unexpected argument {map_extra[0]!r} (use --maps)")
    if size_extra and sizes is None:
        raise TranspathError(f"unexpected argument {size_extra[0]!r} (use --sizes)")
    size_items = _split_list(sizes, size_extra)
    try:
        size_list = [int(s) for s in size_items] if size_items else list(DEFAULT_SIZES)
    except ValueError:
        raise TranspathError(f"--sizes: expected integers, got {size_items}") from None
    _run_and_report(
        run_evaluation_ood, (executor, address, workers, chunk_tasks),
        out, maps=_split_list(maps, map_extra), sizes=size_list, n_tasks=tasks,
        planners=_split_list(planners), compare=compare, weights_dir=weights_dir,
        min_hardness=min_hardness, method=resample, threshold=threshold,
        corner_cutting=corner_cutting, device=device, precision=precision,
        batch_size=batch_size, seed=seed, progress=progress)


def evaluate_movingai(
    ctx: typer.Context,
    out: Path = _RUN["out"],
    maps: list[str] | None = _maps_option("every map of the first of those folders."),
    scen: list[str] | None = typer.Option(
        None, "--scen", metavar="SCEN",
        help="The .scen file of each map, in the same order (default: ../scen/<map>.scen "
             "or beside the map)."),
    buckets: int = typer.Option(2, "--buckets", min=0,
                                help="The longest N scen buckets of each map (0 = all)."),
    per_bucket: int = typer.Option(10, "--per-bucket", min=1, help="Tasks per bucket."),
    min_hardness: float = typer.Option(
        1.05, "--min-hardness", min=1.0,
        help="Only tasks with optimal length / octile distance >= this (1 = all)."),
    planners: list[str] | None = typer.Option(
        None, "--planners", help=_PLANNERS_HELP.replace("Default: all (learned ones without "
                                                         "weights are skipped with a note).",
                                                         "Default: astar jps focal-ppm gbfs-ppm.")),
    weights_dir: Path | None = typer.Option(None, "--weights-dir", metavar="DIR",
                                            help="Folder with ppm.safetensors (and cf/h)."),
    corner_cutting: bool = typer.Option(False, "--corner-cutting/--no-corner-cutting",
                                        help="Move rule (default: forbidden, as in the .scen "
                                             "optimal lengths)."),
    device: str | None = _RUN["device"],
    precision: str = _RUN["precision"],
    batch_size: int = _RUN["batch_size"],
    engine: str = typer.Option("torch", "--engine",
                               help="Network engine: torch, openvino, onnxruntime (CPU) or auto "
                                    "(the fastest installed: onnxruntime, openvino, torch)."),
    threads: int | None = _RUN["threads"],
    progress: bool = _RUN["progress"],
    executor: str = _EXEC["executor"],
    address: str | None = _EXEC["address"],
    workers: int | None = _EXEC["workers"],
    chunk_tasks: int = _EXEC["chunk_tasks"],
) -> None:
    """Learned planners on MovingAI maps at native size, on their own .scen tasks.

    Expansions and cost against A* per map, per map class and per scen bucket,
    network and search ms per task, end-to-end time against A*; A* is checked against
    the .scen optimal lengths.
    """
    _set_threads(threads)
    from transpath.evaluate.movingai import default_maps, run_evaluation_movingai

    extra = _extras(ctx)
    if extra and maps is None:
        raise TranspathError(f"unexpected argument {extra[0]!r} (use --maps)")
    map_list = _split_list(maps, extra) or default_maps()
    _run_and_report(
        run_evaluation_movingai, (executor, address, workers, chunk_tasks),
        out, map_list, scens=_split_list(scen), buckets=buckets, per_bucket=per_bucket,
        min_hardness=min_hardness, planners=_split_list(planners), weights_dir=weights_dir,
        corner_cutting=corner_cutting, device=device, precision=precision,
        batch_size=batch_size, engine=engine, progress=progress)


def evaluate_suite(
    out: Path = _RUN["out"],
    families: str | None = typer.Option(
        None, "--families",
        help="Procedural families, comma-separated (random, caves, maze, rooms, city, shapes; "
             "held out of training: warehouse, traps, rings), 'all' (default) or 'none'."),
    movingai: str | None = typer.Option(
        None, "--movingai",
        help="MovingAI classes, comma-separated (city, maze, game, random, room), 'all' "
             "(default) or 'none'; their maps come from `transpath data fetch-movingai all`."),
    sizes: list[int] = typer.Option([64, 128], "--sizes", help="Map sizes (repeat the option)."),
    maps_per_family: int = typer.Option(8, "--maps-per-family", min=1,
                                        help="Benchmark maps per family and size."),
    tasks_per_map: int = typer.Option(8, "--tasks-per-map", min=1,
                                      help="Tasks per procedural map."),
    movingai_tasks: int = typer.Option(64, "--movingai-tasks", min=1,
                                       help="Tasks per MovingAI class and size."),
    planners: list[str] | None = typer.Option(
        None, "--planners", help="Planner labels (default: "
                                 f"{' '.join(SUITE_PLANNERS)})."),
    weights_dir: Path | None = typer.Option(None, "--weights-dir", metavar="DIR",
                                            help="Folder with ppm.safetensors and "
                                                 "field.safetensors (default: shipped)."),
    corner_cutting: bool = typer.Option(True, "--corner-cutting/--no-corner-cutting",
                                        help="Move rule (default: the paper's)."),
    precision: str = _RUN["precision"],
    batch_size: int = _RUN["batch_size"],
    seed: int = typer.Option(0, "--seed", help="Benchmark seed (same seed: same tasks)."),
    threads: int | None = _RUN["threads"],
    progress: bool = _RUN["progress"],
    safeguard: bool = typer.Option(True, "--safeguard/--no-safeguard", help=_SAFEGUARD_HELP),
    executor: str = _EXEC["executor"],
    address: str | None = _EXEC["address"],
    workers: int | None = _EXEC["workers"],
    chunk_tasks: int = _EXEC["chunk_tasks"],
) -> None:
    """The generalisation benchmark: map families and MovingAI classes at 64 and 128.

    One table per family and size with A* and WA* rows and the tasks worse than A*,
    plus totals over the training families, the held-out families and MovingAI.
    """
    _set_threads(threads)
    from transpath.data.families import FAMILIES
    from transpath.evaluate.suite import MOVINGAI_CLASSES, parse_list, run_evaluation_suite

    fams = parse_list(families, tuple(FAMILIES), tuple(FAMILIES), "--families")
    classes = parse_list(movingai, tuple(MOVINGAI_CLASSES), tuple(MOVINGAI_CLASSES),
                         "--movingai")
    _run_and_report(
        run_evaluation_suite, (executor, address, workers, chunk_tasks),
        out, families=fams, movingai=classes, sizes=sizes,
        maps_per_family=maps_per_family, tasks_per_map=tasks_per_map,
        movingai_tasks_per_class=movingai_tasks, planners=_split_list(planners),
        weights_dir=weights_dir, corner_cutting=corner_cutting,
        precision=precision, batch_size=batch_size, seed=seed, progress=progress,
        safeguard=safeguard)


def demo(
    out: Path = typer.Option(Path("out/demo"), "--out", metavar="DIR",
                             help="Folder for the dataset and the report."),
    base_maps: int = typer.Option(20, "--base-maps", min=3, help="Base maps of the dataset."),
    tasks: int = typer.Option(200, "--tasks", min=1, help="Test tasks evaluated at most."),
    weights_dir: Path | None = typer.Option(
        None, "--weights-dir", metavar="DIR",
        help="Folder with ppm.safetensors and cf/h.safetensors or field.safetensors (default: the weights shipped with transpath)."),
    precision: str = typer.Option("fp32", "--precision",
                                  help="Network precision: fp32 (default: the exact "
                                       "reference), bf16 or auto (bf16 where supported)."),
    threads: int | None = typer.Option(None, "--threads",
                                       help="torch CPU threads (default: up to 2)."),
    progress: bool = _RUN["progress"],
) -> None:
    """Run every planner on a small test set built on the spot (no download).

    Prints the table and writes the report and figures into DIR (about a minute on
    2 cores).
    """
    from transpath.evaluate.demo import run_demo

    if weights_dir is not None and not weights_dir.is_dir():
        raise TranspathError(f"--weights-dir {weights_dir}: no such folder")
    if out.exists() and not out.is_dir():
        raise TranspathError(f"--out {out}: is a file, not a folder")
    check_writable_folder(out, f"--out {out}", missing_ok=True)
    run_demo(out, base_maps=base_maps, limit=tasks, weights_dir=weights_dir, precision=precision,
             threads=threads, progress=progress, log=typer.echo)


def register(app: typer.Typer) -> None:
    """Add ``evaluate``, ``evaluate-ood`` and ``demo`` to the ``transpath`` app."""
    app.command("evaluate", context_settings=EXTRA_ARGS)(evaluate)
    app.command("evaluate-ood", context_settings=EXTRA_ARGS)(evaluate_ood)
    app.command("evaluate-movingai", context_settings=EXTRA_ARGS)(evaluate_movingai)
    app.command("evaluate-suite")(evaluate_suite)
    app.command("demo")(demo)
