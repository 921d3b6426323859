"""Probe (issue 24): GBFS+PPM's cost on unseen maps. Keys between WA*+PPM and GBFS:
f = g + W x octile x (2 - PPM) (W = 1: WA*+PPM), searched by the WA*+CF kernel on
cf = 1 / (W (2 - PPM)); and GBFS+PPM itself. No safeguard; the PPM once per task.
Usage: gbw.py SEED FAMILIES TMP_DIR SPLIT N"""
import sys
import numpy as np
import torch
torch.set_num_threads(1)
from transpath.data.dataset import open_dataset
from transpath.evaluate.suite import MOVINGAI_CLASSES, family_tasks, movingai_tasks
from transpath.planning.planners import Planner
from transpath.search import search_batch

seed = int(sys.argv[1]); fams = sys.argv[2].split(",") if sys.argv[2] else []
gb = Planner.from_pretrained("gbfs-ppm", safeguard=False)
WS = (1, 2, 3, 5, 10)
def groups():
    n = int(sys.argv[5])
    if n:
        ds = open_dataset(sys.argv[3], sys.argv[4])
        idx = np.linspace(0, len(ds) - 1, 4 * n).astype(int)
        yield "tmp", [t for t in (ds[i] for i in idx) if t.hardness >= 1.05][:n]
    for fam in fams:
        if fam.startswith("movingai-"):
            yield f"{fam}@64", movingai_tasks(MOVINGAI_CLASSES[fam[9:]], 64, 24, seed=seed)[0]
        else:
            yield f"{fam}@64", family_tasks(fam, 64, 8 if seed else 4, 6, seed=seed)
tot = {}
for name, tasks in groups():
    grids = [t.grid for t in tasks]; S = np.array([t.start for t in tasks]); G = np.array([t.goal for t in tasks])
    opt = np.array([t.optimal_cost for t in tasks])
    A = search_batch("astar", grids, S, G, None); ae = np.array([a.expansions for a in A], float)
    P = gb.predict(grids, S, G)
    rows = {"gbfs": gb.plan_batch(grids, S, G, maps=P)}
    for W in WS:
        rows[f"W{W}"] = search_batch("wastar_cf", grids, S, G,
                                     [(1.0 / (W * (2.0 - p))).astype(np.float32) for p in P])
    out = []
    for k, R in rows.items():
        e = np.array([r.expansions for r in R]) / ae; c = np.array([r.cost for r in R]) / opt
        tot.setdefault(k, []).append((e, c, name)); out.append(f"{k} {100*e.mean():.1f}/{100*c.mean():.2f}")
    print(f"{name} n={len(tasks)} " + " ".join(out), flush=True)
HELD = ("warehouse", "traps", "rings")
for scope in ("ALL", "HELD"):
    sel = {k: [x for x in v if scope == "ALL" or x[2].split("@")[0] in HELD] for k, v in tot.items()}
    print(scope + " " + " ".join(f"{k} {100*np.concatenate([x[0] for x in v]).mean():.1f}/{100*np.concatenate([x[1] for x in v]).mean():.2f}" for k, v in sel.items() if v), flush=True)
