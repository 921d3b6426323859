"""Probe: WA*+CF (w = 1.3) with the field network's two heads combined on the tasks the
hard-task rule keeps: h-hat = min / mean of (octile / cf, h head), times w; A*+HL at w = 1.3;
hard tasks as shipped (A*+HL, w = 1.02). No safeguard. Usage: ens.py SEED FAMILIES TMP_DIR SPLIT N"""
import sys
import numpy as np
import torch
torch.set_num_threads(1)
from transpath.data.dataset import open_dataset
from transpath.evaluate.suite import MOVINGAI_CLASSES, family_tasks, movingai_tasks
from transpath.grid import octile_map
from transpath.planning.planners import Planner
from transpath.search import search_batch
seed = int(sys.argv[1]); fams = sys.argv[2].split(",") if sys.argv[2] else []
cf = Planner.from_pretrained("wastar-cf", safeguard=False)
hl = Planner.from_pretrained("astar-hl", safeguard=False)
W = 1.3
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
    P = cf.predict(grids, S, G); H = hl.predict(grids, S, G)
    hard = np.array([m[tuple(s)] < 0.5 for m, s in zip(P, S)])
    oc = [octile_map(m.shape, t) for m, t in zip(P, G)]
    hc = [o / np.maximum(m.astype(np.float64), 1e-3) for o, m in zip(oc, P)]
    hl102 = search_batch("astar_heuristic", grids, S, G, [(h * np.float32(1.02)) for h in H])
    def run(hmaps):
        R = search_batch("astar_heuristic", grids, S, G, [(W * h).astype(np.float32) for h in hmaps])
        return [b if k else a for a, b, k in zip(R, hl102, hard)]
    rows = {"shipped": [b if k else a for a, b, k in zip(
                search_batch("wastar_cf", grids, S, G, [(m / np.float32(W)) for m in P]), hl102, hard)],
            "min": run([np.minimum(a, b) for a, b in zip(hc, H)]),
            "mean": run([(a + b) / 2 for a, b in zip(hc, H)]),
            "hl1.3": run(list(H))}
    out = []
    for k, R in rows.items():
        e = np.array([r.expansions for r in R]) / ae; c = np.array([r.cost for r in R]) / opt
        o = np.mean([abs(r.cost - a.cost) <= 1e-6 * a.cost for r, a in zip(R, A)])
        out.append(f"{k} {100*e.mean():.1f}/{100*c.mean():.2f}/{100*o:.0f}")
    print(f"{name} n={len(tasks)} " + " ".join(out), flush=True)
