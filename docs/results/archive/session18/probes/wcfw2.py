"""Probe (issue 24): WA*+CF with a weight on its heuristic, f = g + w x octile / cf, and a
per-task gate on the cf's predicted hardness 1/cf[start]. No safeguard.
Usage: wcfw.py SEED SIZES FAMILIES TMP_DIR SPLIT N"""
import sys
import numpy as np
import torch
torch.set_num_threads(1)
from transpath.data.dataset import open_dataset
from transpath.evaluate.suite import MOVINGAI_CLASSES, family_tasks, movingai_tasks
from transpath.planning.planners import Planner
from transpath.search import search_batch

seed = int(sys.argv[1]); sizes = [int(s) for s in sys.argv[2].split(",")]
fams = sys.argv[3].split(",") if sys.argv[3] else []
cf = Planner.from_pretrained("wastar-cf", safeguard=False)
hl = Planner.from_pretrained("astar-hl", safeguard=False)
wa = Planner.from_pretrained("wastar", safeguard=False)
WS = (1.05, 1.1, 1.2)
HS = (1.5, 2.0, 3.0)
HELD = ("warehouse", "traps", "rings", "movingai-maze", "movingai-game", "movingai-city")

def groups():
    n = int(sys.argv[6])
    if n:
        ds = open_dataset(sys.argv[4], sys.argv[5])
        idx = np.linspace(0, len(ds) - 1, 4 * n).astype(int)
        tasks = [t for t in (ds[i] for i in idx) if t.hardness >= 1.05][:n]
        yield "tmp", tasks
    for size in sizes:
        for fam in fams:
            if fam.startswith("movingai-"):
                tasks, _ = movingai_tasks(MOVINGAI_CLASSES[fam[9:]], size, 24, seed=seed)
            else:
                tasks = family_tasks(fam, size, 8 if seed else 4, 6, seed=seed)
            yield f"{fam}@{size}", tasks

tot = {}
for name, tasks in groups():
    if not tasks:
        continue
    grids = [t.grid for t in tasks]; S = np.array([t.start for t in tasks]); G = np.array([t.goal for t in tasks])
    opt = np.array([t.optimal_cost for t in tasks])
    A = search_batch("astar", grids, S, G, None); ae = np.array([a.expansions for a in A], float)
    P = cf.predict(grids, S, G)
    est = np.array([1.0 / max(float(m[s[0], s[1]]), 1e-3) for m, s in zip(P, S)])
    rows = {"wastar": wa.plan_batch(grids, S, G), "cf": cf.plan_batch(grids, S, G, maps=P),
            "hl": hl.plan_batch(grids, S, G)}
    H = hl.predict(grids, S, G)
    hlr = hl.plan_batch(grids, S, G, maps=H)
    for w in WS:
        R = cf.plan_batch(grids, S, G, maps=[(m / w).astype(np.float32) for m in P])
        rows[f"cf{w:g}"] = R
        for th in HS:
            rows[f"cf{w:g}H{th:g}"] = [b if e > th else a for a, b, e in zip(R, hlr, est)]
    for th in HS:
        print(f"  frac est>{th:g}: {(est > th).mean():.3f}", flush=True)
    out = []
    for k, R in rows.items():
        e = np.array([r.expansions for r in R]) / ae
        c = np.array([r.cost for r in R]) / opt
        o = np.array([r.cost <= a.cost + 1e-6 for r, a in zip(R, A)])
        tot.setdefault(k, []).append((e, c, o, name))
        out.append(f"{k} {100 * e.mean():.1f}/{100 * c.mean():.2f}/{100*o.mean():.0f}")
    print(f"{name} n={len(grids)} est {est.mean():.2f} " + " ".join(out), flush=True)
for scope in ("ALL", "UNSEEN"):
    sel = {k: [x for x in v if scope == "ALL" or x[3].split("@")[0] in HELD] for k, v in tot.items()}
    print(scope + " " + " ".join(
        f"{k} {100 * np.concatenate([x[0] for x in v]).mean():.1f}/"
        f"{100 * np.concatenate([x[1] for x in v]).mean():.2f}" for k, v in sel.items() if v), flush=True)
