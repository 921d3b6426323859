"""Probe: a confidence measure for the field network's cf: the Bellman residual of its
cost-to-go octile/cf (0 for the true h*), per task; gate WA*+CF's weight on it."""
import sys
import numpy as np
import torch
torch.set_num_threads(1)
from transpath.data.dataset import open_dataset
from transpath.evaluate.suite import MOVINGAI_CLASSES, family_tasks, movingai_tasks
from transpath.grid import octile_map
from transpath.planning.planners import Planner
from transpath.search import search_batch

SQ2 = np.sqrt(2.0)
def residual(cf, grid, goal):
    h = octile_map(cf.shape, goal) / np.maximum(cf.astype(np.float64), 1e-3)
    H, W = grid.shape
    hp = np.full((H + 2, W + 2), np.inf); hp[1:-1, 1:-1] = np.where(grid, np.inf, h)
    m = np.full((H, W), np.inf)
    for dr in (-1, 0, 1):
        for dc in (-1, 0, 1):
            if dr == dc == 0: continue
            c = SQ2 if dr and dc else 1.0
            m = np.minimum(m, c + hp[1 + dr:H + 1 + dr, 1 + dc:W + 1 + dc])
    free = ~grid & np.isfinite(m); free[goal[0], goal[1]] = False
    r = np.abs(h - m)[free]
    return float(r.mean()), float(np.mean(r > 0.5))

seed = int(sys.argv[1]); fams = sys.argv[2].split(",") if sys.argv[2] else []
cf = Planner.from_pretrained("wastar-cf", safeguard=False)
hl = Planner.from_pretrained("astar-hl", safeguard=False)
wa = Planner.from_pretrained("wastar", safeguard=False)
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
    est = np.array([1.0 / max(float(m[s[0], s[1]]), 1e-3) for m, s in zip(P, S)])
    H = hl.predict(grids, S, G)
    rows = {"wastar": wa.plan_batch(grids, S, G)}
    def gate(Rw, fb):
        return [b if e > 2 else a for a, b, e in zip(Rw, fb, est)]
    hl102 = search_batch("astar_heuristic", grids, S, G, [(h * np.float32(1.02)) for h in H])
    for w in (1.2, 1.3):
        Rw = search_batch("wastar_cf", grids, S, G, [(m / np.float32(w)) for m in P])
        hw = search_batch("astar_heuristic", grids, S, G, [(h * np.float32(w)) for h in H])
        rows[f"cf{w:g}nogate"] = Rw
        rows[f"cf{w:g}hl"] = gate(Rw, hl102); rows[f"cf{w:g}hw"] = gate(Rw, hw)
    out = " ".join(f"{k} {100*np.mean([r.expansions for r in v]/ae):.1f}/{100*np.mean([r.cost for r in v]/opt):.2f}" for k, v in rows.items())
    print(f"{name} n={len(tasks)} est {est.mean():.2f} {out}", flush=True)
