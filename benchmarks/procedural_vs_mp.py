"""How close are the procedural MP-like maps to the real MP maps?

Per class, real (MP train split) vs procedural (``generate_split('train', ...)``):
obstacle density (mean, std), share of free cells in the largest 8-connected free
component, and the hardness distribution of sampled tasks (goal uniform among free
cells, start uniform among the third of the cells reachable from the goal with the
highest cost to it; hardness = optimal cost / octile(start, goal), corner cutting
allowed). Also times the generator and saves a side-by-side figure.

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/procedural_vs_mp.py \
        [--mp-dir ../shared/data/mp] [--tasks 200] [--fig docs/procedural_vs_mp.png]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from scipy import ndimage

from transpath.data.mp import MP_CLASSES, load_mp
from transpath.data.procedural import generate_split
from transpath.grid import octile

ROOT = Path(__file__).resolve().parents[1]


def _distances(grid: np.ndarray, goal: tuple[int, int]) -> np.ndarray:
    """8-connected cost-to-go to ``goal`` (corner cutting allowed), inf if unreachable."""
    try:
        from transpath.search import dijkstra
    except ImportError:  # fall back to scipy on the grid graph
        return _scipy_distances(grid, goal)
    return dijkstra(grid, goal, corner_cutting=True)


def _scipy_distances(grid: np.ndarray, goal: tuple[int, int]) -> np.ndarray:
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra as sp_dijkstra

    h, w = grid.shape
    rr, cc = np.mgrid[0:h, 0:w]
    rows, cols, vals = [], [], []
    for dr, dc, cost in ((0, 1, 1.0), (1, 0, 1.0), (1, 1, 2 ** 0.5), (1, -1, 2 ** 0.5)):
        r2, c2 = rr + dr, cc + dc
        ok = (r2 < h) & (c2 >= 0) & (c2 < w)
        ok[ok] &= ~grid[rr[ok], cc[ok]] & ~grid[r2[ok], c2[ok]]
        a, b = rr[ok] * w + cc[ok], r2[ok] * w + c2[ok]
        rows += [a, b]
        cols += [b, a]
        vals += [np.full(len(a), cost)] * 2
    m = coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                   shape=(h * w, h * w)).tocsr()
    return sp_dijkstra(m, indices=goal[0] * w + goal[1]).reshape(h, w)


def sample_hardness(maps: np.ndarray, n_tasks: int, rng: np.random.Generator) -> np.ndarray:
    """Hardness of ``n_tasks`` tasks, one per randomly chosen map of ``maps``."""
    out = []
    while len(out) < n_tasks:
        grid = maps[rng.integers(len(maps))]
        free = np.argwhere(~grid)
        goal = tuple(int(v) for v in free[rng.integers(len(free))])
        d = _distances(grid, goal)
        reach = np.argwhere(np.isfinite(d))
        reach = reach[(reach[:, 0] != goal[0]) | (reach[:, 1] != goal[1])]
        if len(reach) < 3:  # goal in a tiny pocket: resample
            continue
        cost = d[reach[:, 0], reach[:, 1]]
        far = reach[np.argsort(cost, kind="stable")[-max(1, len(reach) // 3):]]
        start = tuple(int(v) for v in far[rng.integers(len(far))])
        out.append(d[start] / octile(start, goal))
    return np.array(out)


def largest_free_share(maps: np.ndarray) -> np.ndarray:
    """Per map: share of free cells in the largest 8-connected free component."""
    res = []
    for g in maps:
        lab, n = ndimage.label(~g, structure=np.ones((3, 3)))
        res.append(np.bincount(lab.ravel())[1:].max() / (~g).sum() if n else 0.0)
    return np.array(res)


def figure(real: dict, proc: dict, path: Path, per_class: int = 4) -> None:
    """Side-by-side figure: per class, ``per_class`` real maps then procedural maps."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(MP_CLASSES), 2 * per_class,
                             figsize=(2 * per_class * 0.9, len(MP_CLASSES) * 0.95))
    for i, cls in enumerate(MP_CLASSES):
        for j in range(per_class):
            axes[i, j].imshow(real[cls][j * 97 % len(real[cls])], cmap="gray_r",
                              interpolation="nearest")
            axes[i, per_class + j].imshow(proc[cls][j], cmap="Blues", vmax=1.4,
                                          interpolation="nearest")
        axes[i, 0].set_ylabel(cls.replace("_", "\n"), fontsize=6, rotation=0, ha="right",
                              va="center")
    for ax in axes.flat:
        ax.set_xticks([])
        ax.set_yticks([])
    axes[0, 0].set_title("real MP (black)", fontsize=7, loc="left")
    axes[0, per_class].set_title("procedural (blue)", fontsize=7, loc="left")
    fig.tight_layout(pad=0.2, w_pad=0.1, h_pad=0.1)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=80)
    plt.close(fig)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--mp-dir", type=Path, default=ROOT.parent / "shared" / "data" / "mp")
    ap.add_argument("--tasks", type=int, default=200, help="tasks per class and source")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--fig", type=Path, default=ROOT / "docs" / "procedural_vs_mp.png")
    args = ap.parse_args()

    real = load_mp(args.mp_dir, "train")
    t = time.perf_counter()
    proc = generate_split("train", 800, seed=args.seed)
    gen_s = time.perf_counter() - t
    t = time.perf_counter()
    generate_split("train", 4000, seed=args.seed + 1)
    gen32k_s = time.perf_counter() - t
    print(f"generator: 8 x 800 = 6,400 maps in {gen_s:.2f} s; 32,000 maps in {gen32k_s:.2f} s\n")

    print("| class | density real | density proc | largest free comp. real | proc "
          "| hardness mean real | proc | median real | proc | share >= 1.05 real | proc |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    rng = np.random.default_rng(args.seed)
    all_h = {"real": [], "proc": []}
    for cls in MP_CLASSES:
        row = [cls]
        dens = {k: v[cls].mean(axis=(1, 2)) for k, v in (("real", real), ("proc", proc))}
        row += [f"{dens[k].mean():.3f} ± {dens[k].std():.3f}" for k in ("real", "proc")]
        row += [f"{largest_free_share(v[cls]).mean():.3f}" for v in (real, proc)]
        hard = {k: sample_hardness(v[cls], args.tasks, rng) for k, v in (("real", real),
                                                                          ("proc", proc))}
        for k in hard:
            all_h[k].append(hard[k])
        row += [f"{hard[k].mean():.3f}" for k in ("real", "proc")]
        row += [f"{np.median(hard[k]):.3f}" for k in ("real", "proc")]
        row += [f"{(hard[k] >= 1.05).mean():.1%}" for k in ("real", "proc")]
        print("| " + " | ".join(row) + " |")
    h_r, h_p = (np.concatenate(all_h[k]) for k in ("real", "proc"))
    print(f"| all | | | | | {h_r.mean():.3f} | {h_p.mean():.3f} | {np.median(h_r):.3f} | "
          f"{np.median(h_p):.3f} | {(h_r >= 1.05).mean():.1%} | {(h_p >= 1.05).mean():.1%} |")
    figure(real, proc, args.fig)
    print(f"\nfigure: {args.fig} ({args.fig.stat().st_size / 1024:.0f} KB)")


if __name__ == "__main__":
    main()
