"""Samples/s delivered by TorchTaskDataset + DataLoader, ground truth included.

Target: >= 5x what training consumes (~100 samples/s on this CPU -> >= 500/s).
Modes: ppm (stored sparse target), cf and h (one Dijkstra per sample, on the fly).

Usage: OMP_NUM_THREADS=1 python benchmarks/data_throughput.py [--data DIR] [--workers 0 1 2]
       [--batch 32] [--samples 4000]
Without --data a small procedural dataset is built in a temporary folder.
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
import time
from pathlib import Path

import torch

from transpath.data import BuildConfig, TorchTaskDataset, build_dataset

CONSUMED = 100.0  # samples/s a CPU training run uses (compact model, bf16)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--data", type=Path, default=None)
    ap.add_argument("--workers", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--batch", type=int, default=32)
    ap.add_argument("--samples", type=int, default=4000)
    args = ap.parse_args()
    torch.set_num_threads(1)
    tmp = None
    data = args.data
    if data is None:
        tmp = Path(tempfile.mkdtemp(prefix="tp_tp_"))
        data = tmp / "ds"
        build_dataset(data, BuildConfig(source="procedural", base_maps=30, tasks_per_map=10),
                      progress=False)
    print(f"dataset {data}; batch {args.batch}; {args.samples} samples per run (shuffled)")
    print(f"{'mode':5s} {'workers':>7s} {'samples/s':>10s} {'x consumed':>10s}")
    for mode in ("ppm", "cf", "h"):
        ds = TorchTaskDataset(data, "train", mode)
        for nw in args.workers:
            dl = torch.utils.data.DataLoader(ds, batch_size=args.batch, shuffle=True,
                                             num_workers=nw, persistent_workers=False,
                                             generator=torch.Generator().manual_seed(0))
            n = 0
            t0 = None
            for x, _ in dl:
                if t0 is None:  # exclude worker start-up and the first batch
                    t0 = time.perf_counter()
                    continue
                n += x.shape[0]
                if n >= args.samples:
                    break
            rate = n / (time.perf_counter() - t0)
            print(f"{mode:5s} {nw:7d} {rate:10.0f} {rate / CONSUMED:9.1f}x")
    if tmp is not None:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
