"""``transpath data`` commands: fetch-mp, build, show, stats."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import typer

from transpath.errors import TranspathError
from transpath.io.atomic import check_writable_folder

data_app = typer.Typer(rich_markup_mode=None, help="Datasets: fetch the MP maps, build TMP datasets, inspect them.",
                       no_args_is_help=True)


@data_app.command("fetch-mp")
def fetch_mp_cmd(
    dest: Path = typer.Option(None, "--dest", help="Target folder (default $TRANSPATH_DATA or ~/.cache/transpath/mp)."),
    from_dir: Path = typer.Option(None, "--from-dir", help="Copy from this local folder instead of downloading."),
) -> None:
    """Download (or copy) the eight MP map files and verify their sha256."""
    from transpath.data.mp import fetch_mp

    out = fetch_mp(dest=dest, from_dir=from_dir, progress=True)
    typer.echo(f"MP maps ready in {out}")


@data_app.command("fetch-movingai")
def fetch_movingai_cmd(
    names: list[str] = typer.Argument(None, metavar="[NAMES]...", help="Map names (default: "
                                      "the paper's OOD maps Berlin_1_256, maze512-32-0, "
                                      "BigGameHunters; 'all': every known map)."),
    dest: Path = typer.Option(None, "--dest", help="Target folder (default "
                              "$TRANSPATH_MOVINGAI_DIR or ~/.cache/transpath/movingai)."),
    from_dir: Path = typer.Option(None, "--from", help="Copy from this local folder instead "
                                  "of downloading."),
) -> None:
    """Download (or copy) MovingAI maps and their scenarios, sha256-verified."""
    from transpath.data.movingai import fetch_movingai

    out = fetch_movingai(names or None, dest=dest, from_dir=from_dir, progress=True)
    typer.echo(f"MovingAI maps ready in {out} (evaluate-ood finds them there by name)")


@data_app.command("build")
def build_cmd(
    out: Path = typer.Option(..., "--out", help="Dataset folder to create (or resume)."),
    source: str = typer.Option("mp", "--source", help="mp (the MP maps), procedural (MP-like, no download), diverse (32x32 rooms, mazes, caves, cities, noise, shapes, tiled; no download), families (whole 64x64 maps of the procedural families: random, caves, maze, rooms, city, shapes; no download) or maps (your own .map files: --maps)."),
    maps: list[str] = typer.Option(None, "--maps", help="--source maps only: .map files or folders of them, comma-separated or repeated (64x64 tiles and rescaled windows are cut from them; see --map-mode)."),
    map_mode: str = typer.Option("both", "--map-mode", help="--source maps only: tiles (64x64 windows at the map's scale), rescale (square windows of any side resampled to 64) or both."),
    map_size: int = typer.Option(64, "--map-size", help="--source families or maps only: the side of every map (a multiple of 16 in 32..256; 128 trains the network on 128x128 maps directly)."),
    mp_dir: Path = typer.Option(None, "--mp-dir", help="Folder of the MP .npz files (default: fetch-mp's folder)."),
    base_maps: int = typer.Option(4000, "--base-maps", help="Total base maps, split 8:1:1 (x16 variants each)."),
    tasks_per_map: int = typer.Option(10, "--tasks-per-map", help="Tasks drawn on each map."),
    seed: int = typer.Option(0, "--seed", help="Random seed (same arguments -> identical files)."),
    workers: int = typer.Option(1, "--workers", help="Worker processes (--executor ray "
                                "without --address: the CPUs of the local Ray instance)."),
    executor: str = typer.Option("local", "--executor", help="local (processes on this "
                                 "machine) or ray (a Ray cluster; pip install "
                                 "'transpath[cluster]'). Same files either way."),
    address: str = typer.Option(None, "--address", help="--executor ray: the cluster's "
                                "address (HOST:PORT, or 'auto' for the one `ray start` "
                                "runs here); default: start a local Ray instance."),
    shared_out: bool = typer.Option(False, "--shared-out", help="--executor ray: every Ray "
                                    "node sees --out at the same path (a shared file "
                                    "system); workers write their chunks there instead of "
                                    "sending them back."),
    corner_cutting: bool = typer.Option(True, "--corner-cutting/--no-corner-cutting",
                                        help="Diagonal moves may pass between two blocked cells (paper rule)."),
    ppm_costs: str = typer.Option(None, "--ppm-costs", help="PPM definition (see docs/dataset.md)."),
    classes: str = typer.Option(None, "--classes", help="--source diverse or families only: "
                                "comma-separated classes (diverse default: caves, city, maze, "
                                "noise, rooms, shapes; 'lines' adds walls at any angle; families "
                                "default: random, caves, maze, rooms, city, shapes)."),
    progress: bool = typer.Option(True, "--progress/--no-progress", help="Show a progress bar."),
) -> None:
    """Build a TMP dataset (64x64 maps, or --map-size, x16 augmentation, tasks, PPM targets); resumable."""
    from transpath.data.build import BuildConfig, build_dataset
    from transpath.data.groundtruth import DEFAULT_PPM_COSTS
    from transpath.data.usermaps import expand_map_args

    map_files = None
    if maps:
        items = [x.strip() for v in maps for x in v.split(",") if x.strip()]
        map_files = tuple(str(p) for p in expand_map_args(items))
    check_writable_folder(out, f"--out {out}", missing_ok=True)
    config = BuildConfig(source=source, base_maps=base_maps, tasks_per_map=tasks_per_map,
                         seed=seed, corner_cutting=corner_cutting,
                         ppm_costs=ppm_costs or DEFAULT_PPM_COSTS,
                         classes=None if classes is None else tuple(
                             c.strip() for c in classes.split(",") if c.strip()),
                         map_files=map_files, map_mode=map_mode, map_size=map_size)
    from transpath.executor import make_executor

    if shared_out and executor != "ray":
        raise TranspathError("--shared-out: only with --executor ray")
    config.validate()  # bad settings are refused before a Ray instance starts
    with make_executor(executor, workers=workers, address=address) as ex:
        manifest = build_dataset(out, config, mp_dir=mp_dir, workers=workers, progress=progress,
                                 executor=None if ex.name == "local" else ex,
                                 shared_out=shared_out)
    import json

    counts = json.loads(manifest.read_text())["counts"]
    typer.echo(f"dataset ready in {out}: " + ", ".join(
        f"{s} {counts[s]['maps']} maps / {counts[s]['tasks']} tasks" for s in ("train", "val", "test")))


@data_app.command("show")
def show_cmd(
    folder: Path = typer.Argument(..., help="Dataset folder."),
    out: Path = typer.Option(..., "--out", help="PNG file to write."),
    split: str = typer.Option("test", "--split", help="train, val or test."),
    n: int = typer.Option(8, "-n", help="Number of tasks (evenly spaced through the split)."),
) -> None:
    """Render tasks: map with start, goal and optimal path; h*, cf and PPM panels."""
    from transpath.data.dataset import open_dataset
    from transpath.plot import plot_dataset_tasks, save_figure
    from transpath.search import path_from_distances

    if n < 1:
        raise TranspathError(f"-n: need at least 1, got {n}")
    if out.suffix.lower() != ".png":
        raise TranspathError(f"--out {out}: expected a .png file name")
    if out.is_dir():
        raise TranspathError(f"--out {out}: is a folder, not a file name")
    check_writable_folder(out.parent, f"--out {out}", missing_ok=True)
    ds = open_dataset(folder, split)
    idx = np.linspace(0, len(ds) - 1, min(n, len(ds))).astype(int)
    tasks = [ds[int(i)] for i in idx]
    # h* is the distance field from the goal: the path read off it runs goal -> start
    paths = [path_from_distances(t.grid, t.hstar, t.goal, t.start, t.corner_cutting)[::-1]
             for t in tasks]
    fig = plot_dataset_tasks(tasks, paths, [int(i) for i in idx],
                             f"{Path(folder).name} ({split}): map with optimal path (red), "
                             "start (green), goal (red); ground truth per task")
    out.parent.mkdir(parents=True, exist_ok=True)
    save_figure(fig, out, dpi=100)
    typer.echo(f"wrote {out} ({len(idx)} tasks from {split})")


def _describe(a: np.ndarray) -> str:
    if a.size == 0:
        return "n/a"
    q = np.percentile(a, [5, 50, 95])
    return (f"mean {a.mean():.2f}  min {a.min():.2f}  p5 {q[0]:.2f}  median {q[1]:.2f}  "
            f"p95 {q[2]:.2f}  max {a.max():.2f}")


@data_app.command("stats")
def stats_cmd(folder: Path = typer.Argument(..., help="Dataset folder.")) -> None:
    """Counts, hardness histogram, path-length and PPM tunnel-size statistics."""
    from transpath.data.dataset import dataset_stats

    st = dataset_stats(folder)
    c = st["config"]
    typer.echo(f"{folder}: source {c['source']}, seed {c['seed']}, corner cutting "
               f"{c['corner_cutting']}, PPM {c['ppm_costs']}, {c['tasks_per_map']} tasks/map")
    edges = [1.0, 1.05, 1.1, 1.2, 1.3, 1.5, 2.0, np.inf]
    for split, s in st["splits"].items():
        typer.echo(f"\n[{split}] {s['base_maps']} base maps, {s['maps']} maps, {s['tasks']} tasks, "
                   f"obstacle density {s['obstacle_density']:.3f}")
        typer.echo(f"  hardness >= 1.05: {s['share_hard']:.1%} of tasks")
        hist, _ = np.histogram(s["hardness"], bins=edges)
        for lo, hi, k in zip(edges[:-1], edges[1:], hist, strict=True):
            share = k / max(1, s["tasks"])
            typer.echo(f"  hardness [{lo:.2f}, {hi:.2f}): {k:8d} {share:6.1%} " + "#" * int(40 * share))
        typer.echo(f"  optimal cost: {_describe(s['optimal_cost'])}")
        typer.echo(f"  PPM tunnel (cells >= 0.95): {_describe(s['ppm_cells'])}")
