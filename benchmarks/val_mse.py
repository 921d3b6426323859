"""Validation error of weights files on the same tasks: all tasks and hardness > 1.5.

For each weights file (``official-ppm`` / ``official-cf`` name the ported official
models in the cache), predicts in fp32 the first ``--tasks`` validation tasks with
hardness >= 1.05 and the first ``--tasks`` with hardness > 1.5, and prints MSE and
MAE against the dataset's targets (the training targets of ``transpath train``: PPM,
cf, or h*/h_scale) on each set (the paper's ablation reports PPM
MSE 3.2e-3 with transformer, 5.3e-3 without; its targets differ from ours, see
docs/dataset.md), plus each file's preset, parameter count and samples seen.

    OMP_NUM_THREADS=1 python benchmarks/val_mse.py --data data/tmp_mp --tasks 2048 \\
        src/transpath/pretrained/ppm.safetensors official-ppm --out out/val_mse.md
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("weights", nargs="+")
    ap.add_argument("--data", type=Path, required=True)
    ap.add_argument("--split", default="val")
    ap.add_argument("--tasks", type=int, default=2048)
    ap.add_argument("--batch", type=int, default=64)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--out", type=Path, default=None, help="also write the table here")
    args = ap.parse_args()

    import torch

    from transpath.data import TorchTaskDataset, open_dataset
    from transpath.nn.official import load_official
    from transpath.nn.weights import load_weights

    torch.set_num_threads(args.threads)
    ds = open_dataset(args.data, args.split)
    hardness = np.asarray(ds.tasks["hardness"], dtype=np.float64)
    # the first --tasks tasks with hardness >= 1.05, and the first --tasks with > 1.5
    idx_all = np.flatnonzero(hardness >= 1.05)[: args.tasks]
    idx_hard = np.flatnonzero(hardness > 1.5)[: args.tasks]
    idx = np.union1d(idx_all, idx_hard)
    in_all, hard = np.isin(idx, idx_all), np.isin(idx, idx_hard)
    rows = ["| weights | preset | mode | parameters | samples seen | tasks | MSE | MAE | "
            "tasks h>1.5 | MSE h>1.5 | MAE h>1.5 |", "|" + "---|" * 11]
    for w in args.weights:
        if w.startswith("official-"):
            model, md = load_official(w.split("-", 1)[1])
        else:
            model, md = load_weights(w)
        cfg = model.config
        tds = TorchTaskDataset(ds, mode=cfg.mode)
        se, ae = [], []
        with torch.inference_mode():
            for s in range(0, len(idx), args.batch):
                xs, ys = zip(*(tds[int(i)] for i in idx[s:s + args.batch]), strict=True)
                pred = model(torch.stack(xs)).float()
                y = torch.stack(ys)
                se.append((pred - y).square().mean(dim=(1, 2, 3)).numpy())
                ae.append((pred - y).abs().mean(dim=(1, 2, 3)).numpy())
        se_a, ae_a = np.concatenate(se), np.concatenate(ae)
        n_par = sum(p.numel() for p in model.parameters())
        seen = md.get("samples_seen", "official (paper: 35 x 512k)")
        rows.append(f"| {Path(w).name} | {cfg.name} | {cfg.mode} | {n_par:,} | {seen} | "
                    f"{int(in_all.sum())} | {se_a[in_all].mean():.5f} | {ae_a[in_all].mean():.5f} | {int(hard.sum())} | "
                    f"{se_a[hard].mean():.5f} | {ae_a[hard].mean():.5f} |")
        print(rows[-1], flush=True)
    text = (f"Validation error on the first {int(in_all.sum())} {args.split} tasks with "
            f"hardness >= 1.05 and the first {int(hard.sum())} with hardness > 1.5 of "
            f"{args.data}, fp32, against the dataset's targets.\n\n" + "\n".join(rows) + "\n")
    print(text)
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(text)


if __name__ == "__main__":
    main()
