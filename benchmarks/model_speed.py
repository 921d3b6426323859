"""Training and inference throughput of each model preset on this CPU.

For each preset ('paper', 'compact', 'cnn') and grid size, measures

* training samples/s: forward + L2 loss + backward + Adam step, batch ``--batch``;
* inference maps/s: forward under ``torch.no_grad`` in eval mode, batch ``--batch``;

with bf16 autocast off/on and the default (contiguous) / channels_last memory
format, and prints each throughput next to its ratio to 'paper' fp32 contiguous at
the same size (the baseline row).

Usage (run on a quiet machine; the numbers depend on the thread count):

    OMP_NUM_THREADS=2 .venv/bin/python benchmarks/model_speed.py --threads 2 \
        [--sizes 64 128] [--batch 32] [--steps 5] [--presets paper compact cnn]
"""

from __future__ import annotations

import argparse
import time

import torch

from transpath.nn.model import PRESETS, build_model


def _input(batch: int, size: int, channels_last: bool) -> tuple[torch.Tensor, torch.Tensor]:
    g = torch.Generator().manual_seed(0)
    x = torch.zeros(batch, 2, size, size)
    x[:, 0] = (torch.rand(batch, size, size, generator=g) < 0.3).float()
    x[:, 1, 0, 0] = 1.0
    x[:, 1, -1, -1] = 1.0
    y = torch.rand(batch, 1, size, size, generator=g)
    if channels_last:
        x = x.contiguous(memory_format=torch.channels_last)
    return x, y


def train_rate(preset: str, size: int, batch: int, steps: int, bf16: bool,
               channels_last: bool) -> float:
    """Training samples per second (one warm-up step not timed)."""
    torch.manual_seed(0)
    model = build_model(preset, "ppm").train()
    if channels_last:
        model = model.to(memory_format=torch.channels_last)
    opt = torch.optim.Adam(model.parameters(), lr=4e-4)
    x, y = _input(batch, size, channels_last)
    t0 = 0.0
    for i in range(steps + 1):
        if i == 1:
            t0 = time.perf_counter()
        with torch.autocast("cpu", dtype=torch.bfloat16, enabled=bf16):
            out = model(x)
        loss = (out.float() - y).square().mean()
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
    return batch * steps / (time.perf_counter() - t0)


def infer_rate(preset: str, size: int, batch: int, steps: int, bf16: bool,
               channels_last: bool) -> float:
    """Inference maps per second (one warm-up batch not timed)."""
    model = build_model(preset, "ppm").eval()
    if channels_last:
        model = model.to(memory_format=torch.channels_last)
    x, _ = _input(batch, size, channels_last)
    t0 = 0.0
    with torch.no_grad():
        for i in range(steps + 1):
            if i == 1:
                t0 = time.perf_counter()
            with torch.autocast("cpu", dtype=torch.bfloat16, enabled=bf16):
                model(x)
    return batch * steps / (time.perf_counter() - t0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--sizes", type=int, nargs="+", default=[64, 128])
    ap.add_argument("--batch", type=int, default=32)
    ap.add_argument("--steps", type=int, default=5, help="timed steps per measurement")
    ap.add_argument("--presets", nargs="+", default=list(PRESETS), choices=PRESETS)
    ap.add_argument("--no-inference", action="store_true")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    print(f"torch {torch.__version__}, {args.threads} thread(s), batch {args.batch}, "
          f"{args.steps} timed steps; ratios vs paper fp32 contiguous at the same size")
    header = f"{'size':>5} {'preset':>8} {'bf16':>5} {'layout':>13} " \
             f"{'train/s':>9} {'ratio':>6}"
    if not args.no_inference:
        header += f" {'infer/s':>9} {'ratio':>6}"
    print(header)
    for size in args.sizes:
        base_t = base_i = None
        order = ["paper"] + [p for p in args.presets if p != "paper"]
        for preset in order:
            for bf16 in (False, True):
                for cl in (False, True):
                    t = train_rate(preset, size, args.batch, args.steps, bf16, cl)
                    base_t = t if base_t is None else base_t
                    line = (f"{size:>5} {preset:>8} {'on' if bf16 else 'off':>5} "
                            f"{'channels_last' if cl else 'contiguous':>13} "
                            f"{t:9.1f} {t / base_t:6.2f}")
                    if not args.no_inference:
                        r = infer_rate(preset, size, args.batch, args.steps, bf16, cl)
                        base_i = r if base_i is None else base_i
                        line += f" {r:9.1f} {r / base_i:6.2f}"
                    print(line, flush=True)


if __name__ == "__main__":
    main()
