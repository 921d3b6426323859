"""Time the TMP dataset build from the real MP maps and extrapolate to the full build.

The full build is 4,000 base maps -> 64,000 maps -> 640,000 tasks (target: <= 20 min
on a 2-core machine). ``--fraction 0.1`` builds 400 base maps and scales the wall
time and the disk size linearly (chunks are independent, so the build is linear).

Usage: OMP_NUM_THREADS=1 python benchmarks/data_build.py [--fraction 0.1] [--workers 2]
       [--mp-dir ../shared/data/mp] [--out DIR] [--keep]
"""

from __future__ import annotations

import argparse
import os
import shutil
import tempfile
import time
from pathlib import Path

from transpath.data.build import BuildConfig, build_dataset

ROOT = Path(__file__).resolve().parents[1]
FULL_BASE_MAPS = 4000


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--fraction", type=float, default=0.1)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--mp-dir", type=Path, default=ROOT.parent / "shared" / "data" / "mp")
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument("--keep", action="store_true", help="keep the built dataset")
    args = ap.parse_args()

    n_base = max(3, round(FULL_BASE_MAPS * args.fraction))
    out = args.out or Path(tempfile.mkdtemp(prefix="tp_build_")) / "ds"
    cfg = BuildConfig(source="mp", base_maps=n_base)
    t0 = time.perf_counter()
    c0 = os.times()
    build_dataset(out, cfg, mp_dir=args.mp_dir, workers=args.workers, progress=True)
    wall = time.perf_counter() - t0
    c1 = os.times()
    cpu = (c1.user - c0.user) + (c1.children_user - c0.children_user) \
        + (c1.system - c0.system) + (c1.children_system - c0.children_system)
    size = sum(p.stat().st_size for p in out.rglob("*") if p.is_file())
    n_tasks = n_base * 16 * cfg.tasks_per_map
    scale = FULL_BASE_MAPS / n_base
    print(f"built {n_base} base maps / {n_tasks} tasks with {args.workers} workers "
          f"in {wall:.1f} s wall, {cpu:.1f} s CPU ({cpu / n_tasks * 1e3:.2f} ms CPU per task)")
    print(f"disk: {size / 2**20:.1f} MiB")
    print(f"extrapolated full build ({FULL_BASE_MAPS} base maps, {int(n_tasks * scale)} tasks): "
          f"{wall * scale / 60:.1f} min wall with {args.workers} workers "
          f"(CPU-bound: {cpu * scale / 60 / max(1, args.workers):.1f} min if {args.workers} cores are free), "
          f"{size * scale / 2**30:.2f} GiB on disk (target: <= 20 min, <= 3 GB)")
    if not args.keep and args.out is None:
        shutil.rmtree(out.parent, ignore_errors=True)


if __name__ == "__main__":
    main()
