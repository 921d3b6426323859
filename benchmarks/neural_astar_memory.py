"""Peak memory of one differentiable-A* training step, with and without checkpointing.

Neural A*'s users report memory growing with search length on large maps: backward
through T expansions keeps T iterations' tensors. :class:`transpath.nn.neural_astar.
DifferentiableAstar` bounds it with ``checkpoint_every=K`` (only every K-th state is
kept; the iterations in between are recomputed in backward). Each configuration runs
in a fresh subprocess; the number is that process's peak resident memory minus its
resident memory just before the step (inputs and the cost map built), so it is the
search's own forward + backward memory. Tasks: ``--batch`` random grids (20% blocked)
from near the top-left to near the bottom-right corner (long searches), a cost map
with requires_grad, L1 loss on the CLOSED map, ``Tmax`` = ``--tmax`` * H * W. The searches
use move costs plus the map (A*-like, so they run the full ``Tmax`` iterations: the worst
case; the memory per iteration does not depend on the cost model).

    python benchmarks/neural_astar_memory.py --sizes 64 128 --threads 2
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys


def _one(size: int, batch: int, tmax: float, every: int | None, threads: int) -> dict:
    import resource
    import time

    import numpy as np
    import torch

    from transpath.nn.neural_astar import DifferentiableAstar

    torch.set_num_threads(threads)
    rng = np.random.default_rng(size)
    grids = rng.random((batch, size, size)) < 0.2
    starts = np.zeros((batch, 2), np.int64)
    goals = np.full((batch, 2), size - 1, np.int64)
    grids[:, 0, 0] = grids[:, -1, -1] = False
    target = torch.from_numpy((rng.random(grids.shape) < 0.02).astype(np.float32))
    phi = torch.rand(batch, size, size, requires_grad=True)
    da = DifferentiableAstar(tau=size ** 0.5, max_iters=int(tmax * size * size),
                             checkpoint_every=every)
    # warm-up on a tiny grid: lazy imports and allocator pools are not the search's memory
    w = torch.rand(1, 8, 8, requires_grad=True)
    DifferentiableAstar(checkpoint_every=every)(
        w, torch.zeros(1, 8, 8, dtype=torch.bool), torch.tensor([[0, 0]]),
        torch.tensor([[7, 7]])).histories.sum().backward()
    with open("/proc/self/statm") as f:
        before = int(f.read().split()[1]) * resource.getpagesize()
    t0 = time.perf_counter()
    out = da(phi, torch.from_numpy(grids), torch.from_numpy(starts), torch.from_numpy(goals))
    (out.histories - target).abs().mean().backward()
    seconds = time.perf_counter() - t0
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    return {"size": size, "batch": batch, "iterations": int(out.expansions.max()),
            "checkpoint_every": every, "peak_mib": (peak - before) / 2**20,
            "seconds": seconds}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[64, 128])
    ap.add_argument("--batch", type=int, default=16)
    ap.add_argument("--tmax", type=float, default=0.25)
    ap.add_argument("--every", type=int, default=32,
                    help="checkpoint_every of the bounded runs")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--child", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        size, every = json.loads(args.child)
        print(json.dumps(_one(size, args.batch, args.tmax, every, args.threads)))
        return
    print(f"batch {args.batch}, Tmax {args.tmax} * H * W, {args.threads} threads; peak RSS "
          "of forward + backward (fresh process each)")
    print(f"{'size':>6} {'iterations':>10} {'checkpoint':>10} {'peak MiB':>9} {'seconds':>8}")
    for size in args.sizes:
        for every in (None, args.every):
            cmd = [sys.executable, __file__, "--batch", str(args.batch), "--tmax",
                   str(args.tmax), "--threads", str(args.threads), "--child",
                   json.dumps([size, every])]
            r = json.loads(subprocess.run(cmd, check=True, capture_output=True,
                                          text=True).stdout.strip().splitlines()[-1])
            print(f"{size:>4}^2 {r['iterations']:>10} {str(every or '-'):>10} "
                  f"{r['peak_mib']:>9.0f} {r['seconds']:>8.1f}")


if __name__ == "__main__":
    main()
