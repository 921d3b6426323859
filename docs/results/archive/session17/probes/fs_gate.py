"""Probe (issue 24): FS+PPM's near-tie weight c by the network's confidence.

FS+PPM orders FOCAL by g + octile x (2 - PPM) - c x L x (PPM - 0.05 detour): c = 1 trusts the
PPM as session 16's score did (TMP 22.6%), c = 0.1 (shipped) hedges towards WA*+PPM (held-out
families at 64: 42.1% against 45.2%). Here c = 1 on a task whose PPM looks like the PPMs of the
training distribution and 0.1 otherwise. "Looks like": a confidence statistic of the PPM on the
free cells at most the q-th percentile of its values on the TMP *validation* split (so the
threshold is set on training-distribution data only; the test split and the suite measure it):
* ``amb``: the share of free cells with PPM in (0.1, 0.9) (a crisp PPM has few);
* ``ent``: the mean binary entropy of the PPM over the free cells.
No safeguard; the PPM once per task; the product's ``focal_fhat`` search.
Usage: fs_gate.py TMP_DIR N SIZES FAMILIES"""
import sys

import numpy as np
import torch

torch.set_num_threads(1)
from transpath.data.dataset import open_dataset  # noqa: E402
from transpath.evaluate.suite import MOVINGAI_CLASSES, family_tasks, movingai_tasks  # noqa: E402
from transpath.planning.planners import Planner, focal_fhat_map  # noqa: E402
from transpath.search import search_batch  # noqa: E402

fs = Planner.from_pretrained("focal-ppm", safeguard=False)
QS = [50, 80, 90, 95]


def stats(P, grids):
    amb, ent = [], []
    for m, g in zip(P, grids, strict=True):
        p = np.clip(m[~g], 1e-6, 1 - 1e-6)
        amb.append(float(((p > 0.1) & (p < 0.9)).mean()))
        ent.append(float((-(p * np.log(p) + (1 - p) * np.log(1 - p))).mean()))
    return {"amb": np.array(amb), "ent": np.array(ent)}


def tmp_tasks(split, n):
    ds = open_dataset(sys.argv[1], split)
    idx = np.linspace(0, len(ds) - 1, 4 * n).astype(int)
    return [t for t in (ds[i] for i in idx) if t.hardness >= 1.05][:n]


def arrays(tasks):
    return ([t.grid for t in tasks], np.array([t.start for t in tasks]),
            np.array([t.goal for t in tasks]), np.array([t.optimal_cost for t in tasks]))


n = int(sys.argv[2])
vg, vs, vt, _ = arrays(tmp_tasks("val", n))
vstat = stats(fs.predict(vg, vs, vt), vg)
thr = {(k, q): float(np.percentile(v, q)) for k, v in vstat.items() for q in QS}
print("thresholds " + " ".join(f"{k}{q} {v:.4f}" for (k, q), v in thr.items()), flush=True)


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
    P = fs.predict(grids, S, G)
    st = stats(P, grids)
    runs = {}
    for c in (0.1, 1.0):
        maps = [focal_fhat_map(m, s, t, 2.0, c) for m, s, t in zip(P, S, G, strict=True)]
        R = search_batch("focal_fhat", grids, S, G, maps, weight=2.0)
        runs[c] = (np.array([r.expansions for r in R]) / ae, np.array([r.cost for r in R]) / opt)
    out = [f"c0.1 {100 * runs[0.1][0].mean():.1f}/{100 * runs[0.1][1].mean():.2f}",
           f"c1 {100 * runs[1.0][0].mean():.1f}/{100 * runs[1.0][1].mean():.2f}"]
    for (k, q), v in thr.items():
        hi = st[k] <= v
        e = np.where(hi, runs[1.0][0], runs[0.1][0])
        c = np.where(hi, runs[1.0][1], runs[0.1][1])
        out.append(f"{k}{q} {100 * e.mean():.1f}/{100 * c.mean():.2f}({hi.mean():.2f})")
    print(f"{name} n={len(tasks)} amb {np.median(st['amb']):.4f} ent {np.median(st['ent']):.4f} "
          + " ".join(out), flush=True)
