"""Probe: WA*+CF's (w = 1.3) safeguard budget factor F (B = max(64, F x octile)), the planner
as shipped otherwise (safeguard on, hard tasks on A*+HL's rule).
Usage: cfbudget.py SEED FAMILIES TMP_DIR SPLIT N"""
import sys
import numpy as np
import torch
torch.set_num_threads(1)
from transpath.data.dataset import open_dataset
from transpath.evaluate.suite import MOVINGAI_CLASSES, family_tasks, movingai_tasks
from transpath.planning import safeguard
from transpath.planning.planners import Planner
from transpath.search import search_batch
seed = int(sys.argv[1]); fams = sys.argv[2].split(",") if sys.argv[2] else []
cf = Planner.from_pretrained("wastar-cf")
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
for name, tasks in groups():
    grids = [t.grid for t in tasks]; S = np.array([t.start for t in tasks]); G = np.array([t.goal for t in tasks])
    opt = np.array([t.optimal_cost for t in tasks])
    A = search_batch("astar", grids, S, G, None); ae = np.array([a.expansions for a in A], float)
    P = cf.predict(grids, S, G)
    out = []
    for F in (32.0, 16.0, 8.0, 4.0):
        safeguard.RULES["wastar-cf"] = safeguard.BudgetRule("octile", F)
        R = cf.plan_batch(grids, S, G, maps=P)
        e = np.array([r.expansions for r in R]) / ae; c = np.array([r.cost for r in R]) / opt
        out.append(f"F{F:g} {100*e.mean():.1f}/{100*c.mean():.2f}({sum(r.fallback for r in R)})")
    print(f"{name} n={len(tasks)} " + " ".join(out), flush=True)
