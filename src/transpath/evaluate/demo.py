"""``transpath demo``: the whole pipeline on a small test set, with no download.

1. Builds a small TMP dataset (``--base-maps 20``: 2 test base maps x 16 variants x
   10 tasks) from the MP maps when they are present locally
   (``$TRANSPATH_DATA`` or ``~/.cache/transpath/mp``, see ``transpath data fetch-mp``),
   otherwise from the procedural MP-like generator. The build is cached in
   ``OUT/data`` and reused by a rerun.
2. Loads the weights shipped with the package (``transpath/pretrained/``) or those of
   ``--weights-dir``; planners whose weights are missing are reported and left out:
   the non-learned and oracle rows always run.
3. Evaluates every planner on the test tasks with hardness >= 1.05 (as
   ``transpath evaluate``), prints the table and writes table.md, summary.json,
   tasks.csv, boxplots.png, examples.png and meta.json into ``OUT``.

About a minute on 2 CPU cores; the network uses bf16 autocast where the CPU
supports it (``--precision``).
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from transpath.errors import TranspathError
from transpath.planning.network import DEFAULT_PRECISION

#: Base maps of the demo dataset (8:1:1 -> 16 train, 2 val, 2 test).
DEMO_BASE_MAPS = 20
#: Test tasks evaluated at most.
DEMO_TASKS = 200


def demo_source() -> tuple[str, Path | None]:
    """``('mp', dir)`` when all eight MP files are in the default MP folder, else
    ``('procedural', None)``."""
    from transpath.data.mp import MP_CLASSES, default_mp_dir, mp_filename

    d = default_mp_dir()
    if all((d / mp_filename(c)).is_file() for c in MP_CLASSES):
        return "mp", d
    return "procedural", None


def run_demo(out: str | Path = "out/demo", *, base_maps: int = DEMO_BASE_MAPS,
             limit: int | None = DEMO_TASKS, weights_dir: str | Path | None = None,
             source: str | None = None, precision: str = DEFAULT_PRECISION, threads: int | None = None,
             progress: bool = True, log: Callable[[str], None] = print) -> tuple[Any, dict]:
    """Run the demo (module docstring); returns (evaluation, written files)."""
    import torch

    from transpath.data import BuildConfig, build_dataset
    from transpath.evaluate import build_planners, default_planner_labels, run_evaluation

    started = time.perf_counter()
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise TranspathError(f"--out {out}: exists and is not a folder")
    torch.set_num_threads(threads or max(1, min(2, os.cpu_count() or 1)))
    if source is None:
        source, mp_dir = demo_source()
    else:
        mp_dir = None
    what = f"MP maps from {mp_dir}" if source == "mp" else "procedural MP-like maps"
    log(f"[1/3] dataset: {base_maps} base maps of {what} -> {out / 'data'}")
    data = out / "data"
    build_dataset(data, BuildConfig(source=source, base_maps=base_maps), mp_dir=mp_dir,
                  progress=progress)

    log("[2/3] planners")
    planners, notes = build_planners(default_planner_labels(), weights_dir=weights_dir,
                                     precision=precision, skip_missing=True)
    if notes:
        missing = [n.split(":")[0].removeprefix("skipped ") for n in notes]
        where = weights_dir if weights_dir is not None else "the package (transpath/pretrained/)"
        log(f"note: no trained weights found in {where} for {', '.join(missing)}; "
            "running the non-learned and oracle rows only. Train and export weights "
            "(`transpath train` / `transpath export`) and pass --weights-dir DIR "
            "(holding ppm.safetensors and cf/h.safetensors or field.safetensors).")
    learned = [p for p in planners.values() if p.spec.learned]
    if learned:
        p = learned[0]
        log(f"      networks on {p.device} ({p.precision}), {torch.get_num_threads()} threads: "
            + ", ".join(f"{k} <- {v.weights_source}" for k, v in planners.items()
                        if v.spec.learned))

    log("[3/3] evaluation")
    ev, files = run_evaluation(
        data, out, split="test", limit=limit, prebuilt=planners, progress=progress, log=log,
        title=f"transpath demo: {ev_title(source)}")
    log("")
    log(files["table.md"].read_text().split("\n", 2)[2].rstrip())
    log("")
    log(f"wrote {', '.join(str(f) for f in files.values())}")
    log(f"demo finished in {time.perf_counter() - started:.0f} s")
    return ev, files


def ev_title(source: str) -> str:
    """Title of the demo report."""
    what = "MP maps" if source == "mp" else "procedural MP-like maps"
    return f"test tasks on 64x64 TMP maps built from {what} (hardness >= 1.05)"
