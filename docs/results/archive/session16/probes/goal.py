"""Probe (issue 24): FS+PPM's score with a goal term beside the detour: score = PPM - 0.05 x
detour - k x octile(c, goal) / octile(start, goal). Inside FOCAL, nodes of the same score go in
f-order (A*'s), so where the PPM is flat (open maps) FS+PPM floods the plateau like A*; the goal
term makes it progress (greedy like WA*) while the PPM still decides where it is sharp. The
cost bound is Focal Search's (w = 2) whatever the score. No safeguard; the PPM once per task.
Usage: goal.py SIZES FAMILIES [TMP_DIR N]"""
import sys

import numpy as np
import torch

torch.set_num_threads(1)
from transpath.evaluate.suite import MOVINGAI_CLASSES, family_tasks, movingai_tasks  # noqa: E402
from transpath.planning.planners import Planner, detour_score  # noqa: E402
from transpath.search import search_batch  # noqa: E402

KS = [0.0, 0.02, 0.05, 0.1, 0.2, 0.5]
sizes = [int(s) for s in sys.argv[1].split(",")]
fams = sys.argv[2].split(",") if sys.argv[2] else []
fs = Planner.from_pretrained("focal-ppm-paper", safeguard=False)  # the score as given
wa = Planner.from_pretrained("wastar", safeguard=False)


def octile(shape, r, c):
    rr, cc = np.indices(shape)
    dr, dc = np.abs(rr - r), np.abs(cc - c)
    return np.maximum(dr, dc) + (np.sqrt(2) - 1) * np.minimum(dr, dc)


def score(P, S, G, k):
    out = []
    for m, s, t in zip(P, S, G, strict=True):
        x = detour_score(m, s, t)
        if k:
            ht = octile(m.shape, *t)
            x = x - np.float32(k) * (ht / max(ht[tuple(s)], 1.0)).astype(np.float32)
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
    if not grids:
        continue
    A = search_batch("astar", grids, S, G, None)
    ae = np.array([a.expansions for a in A])
    W = wa.plan_batch(grids, S, G)
    out = [f"wastar {100 * np.mean([r.expansions for r in W] / ae):.1f}/"
           f"{100 * np.mean([r.cost for r in W] / opt):.2f}"]
    P = fs.predict(grids, S, G)
    for k in KS:
        R = fs.plan_batch(grids, S, G, maps=score(P, S, G, k))
        e = np.array([r.expansions for r in R]) / ae
        c = np.array([r.cost for r in R]) / opt
        tot.setdefault(k, []).append((e, c, name))
        out.append(f"k{k} {100 * e.mean():.1f}/{100 * c.mean():.2f}")
    print(f"{name} n={len(grids)} " + " ".join(out), flush=True)
for scope in ("ALL", "HELD"):
    sel = {k: [x for x in v if scope == "ALL" or x[2].split("@")[0] in ("warehouse", "traps", "rings")]
           for k, v in tot.items()}
    print(scope + " " + " ".join(
        f"k{k} {100 * np.concatenate([x[0] for x in v]).mean():.1f}/"
        f"{100 * np.concatenate([x[1] for x in v]).mean():.2f}" for k, v in sel.items() if v))
