"""Network inference for planning: fp32 vs bf16 autocast (and channels_last) on this CPU.

Prints, per preset and grid size, the time of one forward pass over a batch of 64
grids in each setting, its ratio to fp32, and the largest output difference to
fp32. With the official weights (``transpath weights fetch-official`` or
``--official-from DIR`` with focal.pth / cf.pth) it also compares planning
quality (expansions and cost ratios vs A*) of fp32 and bf16 on procedural test
tasks, which is what decides whether bf16 is safe for planning.

    python benchmarks/planner_inference.py --threads 1 [--official-from ../shared/data/transpath_weights]
"""

from __future__ import annotations

import argparse
import contextlib
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

from transpath.nn.model import build_model, make_input


def forward_ms(model, x, bf16: bool, channels_last: bool, repeats: int) -> tuple[float, torch.Tensor]:
    if channels_last:
        model = model.to(memory_format=torch.channels_last)
        x = x.contiguous(memory_format=torch.channels_last)
    ctx = torch.autocast("cpu", dtype=torch.bfloat16) if bf16 else contextlib.nullcontext()
    times = []
    with torch.no_grad(), ctx:
        y = model(x[:4])  # warm-up
        for _ in range(repeats):
            t0 = time.perf_counter()
            y = model(x)
            times.append(time.perf_counter() - t0)
    model.to(memory_format=torch.contiguous_format)
    return 1000 * statistics.median(times), y.float()


def speed(presets: list[str], sizes: list[int], batch: int, repeats: int) -> None:
    rng = np.random.default_rng(0)
    print(f"forward pass of a batch of {batch}, median of {repeats}, "
          f"{torch.get_num_threads()} thread(s)")
    print(f"{'preset':8} {'size':>5} {'setting':22} {'ms/batch':>9} {'vs fp32':>8} {'max |diff|':>11}")
    for preset in presets:
        model = build_model(preset, "ppm").eval()
        for size in sizes:
            g = rng.random((batch, size, size)) < 0.25
            g[:, 0, 0] = g[:, -1, -1] = False
            x = make_input(g, np.zeros((batch, 2), int), np.full((batch, 2), size - 1), "ppm")
            ref_ms, ref = forward_ms(model, x, False, False, repeats)
            for name, bf16, cl in (("fp32", False, False), ("bf16 autocast", True, False),
                                   ("fp32 channels_last", False, True),
                                   ("bf16 channels_last", True, True)):
                ms, y = (ref_ms, ref) if name == "fp32" else forward_ms(model, x, bf16, cl, repeats)
                print(f"{preset:8} {size:5d} {name:22} {ms:9.1f} {ref_ms / ms:7.2f}x "
                      f"{float((y - ref).abs().max()):11.2e}")


def planning(official_from: str | None, n_tasks: int) -> None:
    import os

    from transpath.data import BuildConfig, build_dataset, open_dataset
    from transpath.evaluate import evaluate_planners, format_table, select_tasks
    from transpath.nn.official import fetch_official, load_official
    from transpath.planning.planners import Planner

    with tempfile.TemporaryDirectory() as tmp:
        if official_from:
            os.environ["TRANSPATH_CACHE"] = str(Path(tmp) / "cache")
            fetch_official(from_dir=official_from, progress=False)
        try:
            models = {m: load_official(m)[0] for m in ("ppm", "cf")}
        except ValueError as e:
            print(f"\nplanning comparison skipped: {e}")
            return
        data = Path(tmp) / "data"
        build_dataset(data, BuildConfig(source="procedural", base_maps=30), progress=False)
        ds = open_dataset(data, "test")
        idx = select_tasks(ds.tasks["hardness"], limit=n_tasks)
        tasks = [ds[int(i)] for i in idx]
        planners = {"astar": Planner("astar")}
        for prec in ("fp32", "bf16"):
            for name, mode in (("focal-ppm", "ppm"), ("gbfs-ppm", "ppm"), ("wastar-cf", "cf")):
                planners[f"{name} {prec}"] = Planner(name, models[mode], precision=prec)
        ev = evaluate_planners(tasks, planners, n_examples=0, progress=False)
        print(f"\nofficial weights, {ev.n} procedural test tasks (hardness >= 1.05):")
        print(format_table(ev, caption=False))
        for name in ("focal-ppm", "gbfs-ppm", "wastar-cf"):
            same = np.mean(ev.expansions[f"{name} fp32"] == ev.expansions[f"{name} bf16"])
            print(f"{name}: identical expansions fp32 vs bf16 on {100 * same:.0f}% of tasks")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--presets", default="paper,compact")
    ap.add_argument("--sizes", default="64,128")
    ap.add_argument("--batch", type=int, default=64)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--official-from", default=None,
                    help="folder with the official focal.pth / cf.pth (else the fetched cache)")
    ap.add_argument("--tasks", type=int, default=128)
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    speed(args.presets.split(","), [int(s) for s in args.sizes.split(",")], args.batch,
          args.repeats)
    planning(args.official_from, args.tasks)


if __name__ == "__main__":
    main()
