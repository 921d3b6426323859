"""Probe (issue 24): GBFS+PPM / FS+PPM scores that mix the PPM with the cell's geometric
detour d(c) = (octile(s, c) + octile(c, t) - octile(s, t)) / octile(s, t) (0 on the straight
line): where the network's PPM is diffuse (open maps), the straighter route wins.

  lin<l>: score = PPM - l * d
  b<B>h:  PPM quantised into B bins, ties inside a bin by h (octile to the goal: greedy)
  b<B>d:  PPM quantised into B bins, ties inside a bin by d
No safeguard. Usage: detour.py SIZES FAMILIES [TMP_DIR N]"""
import sys

import numpy as np
import torch

torch.set_num_threads(1)
from transpath.evaluate.suite import MOVINGAI_CLASSES, family_tasks, movingai_tasks  # noqa: E402
from transpath.planning.planners import Planner  # noqa: E402
from transpath.search import search_batch  # noqa: E402

VARIANTS = ["b0", "lin0.05", "lin0.1", "lin0.2", "lin0.5", "b10h", "b10d", "b20d"]
sizes = [int(s) for s in sys.argv[1].split(",")]
fams = sys.argv[2].split(",") if sys.argv[2] else []
gb = Planner.from_pretrained("gbfs-ppm", safeguard=False)
fs = Planner.from_pretrained("focal-ppm", safeguard=False)


def octile(shape, r, c):
    rr, cc = np.indices(shape)
    dr, dc = np.abs(rr - r), np.abs(cc - c)
    return np.maximum(dr, dc) + (np.sqrt(2) - 1) * np.minimum(dr, dc)


def score(P, S, G, v):
    out = []
    for m, s, t in zip(P, S, G):
        if v == "b0":
            out.append(m)
            continue
        hs = octile(m.shape, *s)
        ht = octile(m.shape, *t)
        base = max(hs[tuple(t)], 1.0)
        d = (hs + ht - base) / base
        if v.startswith("lin"):
            x = m - float(v[3:]) * d
        else:
            B = int(v[1:-1])
            q = np.minimum(np.floor(m * B), B - 1)
            key = ht / ht.max() if v.endswith("h") else d / max(d.max(), 1e-9)
            x = (q + 0.999 * (1.0 - key)) / B
        out.append(x.astype(np.float32))
    return out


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
    for v in VARIANTS:
        Q = score(P, S, G, v)
        for lab, pl in (("gbfs", gb), ("fs", fs)):
            R = pl.plan_batch(grids, S, G, maps=Q)
            e = np.array([r.expansions for r in R]) / ae
            c = np.array([r.cost for r in R]) / opt
            k = f"{lab}-{v}"
            tot.setdefault(k, []).append((e, c))
            out.append(f"{k} {100 * e.mean():.1f}/{100 * c.mean():.2f}")
    print(f"{name} n={len(grids)} " + " ".join(out), flush=True)
print("ALL " + " ".join(
    f"{k} {100 * np.concatenate([x[0] for x in v]).mean():.1f}/"
    f"{100 * np.concatenate([x[1] for x in v]).mean():.2f}" for k, v in tot.items()))
