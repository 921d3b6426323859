"""Probe (issue 24): GBFS+PPM with a fallback triggered by the network's confidence.

GBFS+PPM has no cost bound and pays on unseen classes (held-out families at 64: 106.5% cost).
Here a task runs GBFS+PPM when its PPM is crisp (ambiguity, the share of free cells with
0.1 < PPM < 0.9, at most a percentile of its values on 1,000 TMP *validation* tasks), and FS+PPM
(the shipped ``focal-ppm``: bounded, WA*+PPM's order) otherwise. No safeguard; the PPM once per
task (GBFS and FS+PPM share the ppm network). Usage: gbfs_gate.py TMP_DIR N SIZES FAMILIES"""
import sys

import numpy as np
import torch

torch.set_num_threads(1)
from transpath.data.dataset import open_dataset  # noqa: E402
from transpath.evaluate.suite import MOVINGAI_CLASSES, family_tasks, movingai_tasks  # noqa: E402
from transpath.planning.planners import Planner, ppm_ambiguity  # noqa: E402
from transpath.search import search_batch  # noqa: E402

gb = Planner.from_pretrained("gbfs-ppm", safeguard=False)
fs = Planner.from_pretrained("focal-ppm", safeguard=False)
QS = [50, 80, 90, 95, 99]


def tmp_tasks(split, n):
    ds = open_dataset(sys.argv[1], split)
    idx = np.linspace(0, len(ds) - 1, 4 * n).astype(int)
    return [t for t in (ds[i] for i in idx) if t.hardness >= 1.05][:n]


def arrays(tasks):
    return ([t.grid for t in tasks], np.array([t.start for t in tasks]),
            np.array([t.goal for t in tasks]), np.array([t.optimal_cost for t in tasks]))


n = int(sys.argv[2])
vg, vs, vt, _ = arrays(tmp_tasks("val", n))
vamb = np.array([ppm_ambiguity(m, g) for m, g in zip(gb.predict(vg, vs, vt), vg, strict=True)])
thr = {q: float(np.percentile(vamb, q)) for q in QS}
print("thresholds " + " ".join(f"p{q} {v:.4f}" for q, v in thr.items()), flush=True)


def groups():
    yield "tmp", tmp_tasks("test", n)
    for size in [int(s) for s in sys.argv[3].split(",")]:
        for fam in sys.argv[4].split(","):
            if fam.startswith("movingai-"):
                yield f"{fam}@{size}", movingai_tasks(MOVINGAI_CLASSES[fam[9:]], size, 24)[0]
            else:
                yield f"{fam}@{size}", family_tasks(fam, size, 4, 6)


for name, tasks in groups():
    grids, S, G, opt = arrays(tasks)
    A = search_batch("astar", grids, S, G, None)
    ae = np.array([a.expansions for a in A], float)
    P = gb.predict(grids, S, G)
    amb = np.array([ppm_ambiguity(m, g) for m, g in zip(P, grids, strict=True)])
    res = {}
    for k, p in (("gbfs", gb), ("fs", fs)):
        R = p.plan_batch(grids, S, G, maps=P)
        res[k] = (np.array([r.expansions for r in R]) / ae, np.array([r.cost for r in R]) / opt)
    out = [f"{k} {100 * e.mean():.1f}/{100 * c.mean():.2f}" for k, (e, c) in res.items()]
    for q, v in thr.items():
        g = amb <= v
        e = np.where(g, res["gbfs"][0], res["fs"][0])
        c = np.where(g, res["gbfs"][1], res["fs"][1])
        out.append(f"p{q} {100 * e.mean():.1f}/{100 * c.mean():.2f}({g.mean():.2f})")
    print(f"{name} n={len(tasks)} " + " ".join(out), flush=True)
