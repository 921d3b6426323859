"""Probe (issue 24): the shipped PPM quantised into B bins before the search, so that GBFS+PPM
and FS+PPM break ties inside a bin by A*'s f (their kernels order by score, then f, then g):
where the network is unsure between routes (similar PPM), the geometrically shorter wins.
No safeguard (the search alone). Usage: quant.py SIZES FAMILIES [TMP_DIR N]"""
import sys

import numpy as np
import torch

torch.set_num_threads(1)
from transpath.evaluate.suite import MOVINGAI_CLASSES, family_tasks, movingai_tasks  # noqa: E402
from transpath.planning.planners import Planner  # noqa: E402
from transpath.search import search_batch  # noqa: E402

BINS = (0, 20, 10, 5, 3)
sizes = [int(s) for s in sys.argv[1].split(",")]
fams = sys.argv[2].split(",") if sys.argv[2] else []
gb = Planner.from_pretrained("gbfs-ppm", safeguard=False)
fs = Planner.from_pretrained("focal-ppm", safeguard=False)


def quant(P, b):
    if b == 0:
        return P
    return [np.minimum(np.floor(m * b), b - 1).astype(np.float32) / (b - 1) for m in P]


def groups():
    for size in sizes:
        for fam in fams:
            if fam.startswith("movingai-"):
                tasks, _ = movingai_tasks(MOVINGAI_CLASSES[fam[9:]], size, 24)
            else:
                tasks = family_tasks(fam, size, 4, 6)
            yield f"{fam}@{size}", [t.grid for t in tasks], np.array([t.start for t in tasks]), \
                np.array([t.goal for t in tasks]), np.array([t.optimal_cost for t in tasks])
    if len(sys.argv) > 3:
        from transpath.data.dataset import open_dataset
        ds = open_dataset(sys.argv[3], "test")
        n = int(sys.argv[4])
        idx = np.linspace(0, len(ds) - 1, 4 * n).astype(int)
        tasks = [ds[i] for i in idx]
        tasks = [t for t in tasks if t.hardness >= 1.05][:n]
        yield "tmp", [t.grid for t in tasks], np.array([t.start for t in tasks]), \
            np.array([t.goal for t in tasks]), np.array([t.optimal_cost for t in tasks])


tot = {}
for name, grids, S, G, opt in groups():
    A = search_batch("astar", grids, S, G, None)
    ae = np.array([a.expansions for a in A])
    P = gb.predict(grids, S, G)
    out = []
    for b in BINS:
        Q = quant(P, b)
        for lab, pl in (("gbfs", gb), ("fs", fs)):
            R = pl.plan_batch(grids, S, G, maps=Q)
            e = np.array([r.expansions for r in R]) / ae
            c = np.array([r.cost for r in R]) / opt
            k = f"{lab}-b{b}"
            tot.setdefault(k, []).append((e, c))
            out.append(f"{k} {100 * e.mean():.1f}/{100 * c.mean():.2f}")
    print(f"{name} n={len(grids)} " + " ".join(out), flush=True)
print("ALL " + " ".join(
    f"{k} {100 * np.concatenate([x[0] for x in v]).mean():.1f}/"
    f"{100 * np.concatenate([x[1] for x in v]).mean():.2f}" for k, v in tot.items()))
