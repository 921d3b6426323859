"""One training step through differentiable A* vs one direct-supervision step.

Batch of ``--batch`` TMP tasks at 64 x 64 (from ``--data``'s train split), the
``compact`` network as the encoder (as the paper did for Neural A*, "for a fairer
comparison"). Neural A* step: network -> per-cell cost map (its output in [0, 1]) ->
:class:`transpath.nn.neural_astar.DifferentiableAstar` (straight-through softmax
selection) -> L1 between the CLOSED map and the optimal path map -> backward -> Adam.
Direct step: network -> cf -> masked MSE against the ground-truth cf -> backward ->
Adam. Prints the median of ``--steps`` timed steps of each, their ratio, and the
number of A* iterations of the differentiable search, measured in one run.

    python benchmarks/neural_astar_step.py --data data/tmp --threads 2
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import torch


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--data", required=True)
    ap.add_argument("--batch", type=int, default=64)
    ap.add_argument("--steps", type=int, default=3)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--bf16", action="store_true", help="bf16 autocast for the network")
    ap.add_argument("--tmax", type=float, default=0.25,
                    help="search iterations at most, as a fraction of H * W (Neural A*'s Tmax; "
                    "backpropagating through all H * W iterations of a batch of 64 does not fit "
                    "in 24 GB)")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)

    from transpath.data import open_dataset
    from transpath.nn.model import ModelConfig, TransPathNet, make_input
    from transpath.nn.neural_astar import DifferentiableAstar
    from transpath.search import path_from_distances

    ds = open_dataset(args.data, "train")
    rng = np.random.default_rng(0)
    idx = rng.choice(len(ds), args.batch, replace=False)
    tasks = [ds[int(i)] for i in idx]
    grids = np.stack([t.grid for t in tasks])
    starts = np.array([t.start for t in tasks])
    goals = np.array([t.goal for t in tasks])
    path = np.zeros(grids.shape, np.float32)
    for i, t in enumerate(tasks):
        p = path_from_distances(t.grid, t.hstar, t.goal, t.start, t.corner_cutting)
        path[i, p[:, 0], p[:, 1]] = 1.0
    cf = torch.from_numpy(np.stack([t.cf for t in tasks]).astype(np.float32))[:, None]
    free = torch.from_numpy(~grids)[:, None].float()
    path_t = torch.from_numpy(path)

    def net(mode: str) -> TransPathNet:
        torch.manual_seed(0)
        return TransPathNet(ModelConfig.preset("compact", mode))

    ctx = (lambda: torch.autocast("cpu", dtype=torch.bfloat16)) if args.bf16 else (
        lambda: torch.autocast("cpu", enabled=False))
    x_ppm = make_input(grids, starts, goals, "ppm")
    x_cf = make_input(grids, starts, goals, "cf")
    da = DifferentiableAstar(corner_cutting=bool(tasks[0].corner_cutting), move_costs=False,
                             tau=grids.shape[2] ** 0.5,
                             max_iters=max(1, int(args.tmax * grids.shape[1] * grids.shape[2])))

    enc = net("ppm")
    opt = torch.optim.Adam(enc.parameters(), 1e-3)
    iters: list[int] = []

    def neural_step() -> None:
        opt.zero_grad()
        with ctx():
            phi = enc(x_ppm)[:, 0].float()
        out = da(phi, torch.from_numpy(grids), torch.from_numpy(starts), torch.from_numpy(goals))
        iters.append(int(out.expansions.max()))
        loss = (out.histories - path_t).abs().mean()
        loss.backward()
        opt.step()

    direct = net("cf")
    opt2 = torch.optim.Adam(direct.parameters(), 1e-3)

    def direct_step() -> None:
        opt2.zero_grad()
        with ctx():
            pred = direct(x_cf).float()
        loss = (((pred - cf) ** 2) * free).sum() / free.sum()
        loss.backward()
        opt2.step()

    def timed(fn) -> list[float]:
        fn()  # warm-up
        out = []
        for _ in range(args.steps):
            t0 = time.perf_counter()
            fn()
            out.append(time.perf_counter() - t0)
        return out

    td = timed(direct_step)
    tn = timed(neural_step)
    md, mn = statistics.median(td), statistics.median(tn)
    print(f"batch {args.batch} at 64 x 64, compact encoder, {args.threads} threads, "
          f"{'bf16' if args.bf16 else 'fp32'} network, Tmax {args.tmax} "
          f"({da.max_iters} iterations at most)")
    print(f"direct supervision step (cf, MSE):        {md * 1000:8.0f} ms  (median of {len(td)})")
    print(f"differentiable A* step (L1 on histories): {mn * 1000:8.0f} ms  (median of {len(tn)}; "
          f"up to {max(iters)} search iterations per batch)")
    print(f"ratio: {mn / md:.1f}x")


if __name__ == "__main__":
    main()
