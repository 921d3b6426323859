"""Probe: A* with h inflated by the PPM: h' = h*(1+b(1-ppm)) (mult) or h + l*(1-ppm)*h0 (add)."""
import sys
import numpy as np, torch
torch.set_num_threads(1)
from transpath.evaluate.suite import family_tasks, movingai_tasks, MOVINGAI_CLASSES
from transpath.evaluate.core import select_tasks, LazyTasks
from transpath.data import open_dataset
from transpath.planning.planners import Planner
from transpath.search import search_batch
from transpath.grid import octile_map, octile

sizes = [int(s) for s in sys.argv[1].split(",")]
fams = sys.argv[2].split(",")
variants = sys.argv[3].split(",")
gb = Planner.from_pretrained("gbfs-ppm", safeguard=False)
tot = {}
def groups():
    for size in sizes:
        for fam in fams:
            if fam == "tmp":
                ds = open_dataset("data/tmp", "test")
                idx = select_tasks(np.asarray(ds.tasks["hardness"]), limit=size, seed=0)
                yield f"tmp{size}", list(LazyTasks(ds, idx)); continue
            if fam.startswith("movingai-"):
                tasks, _ = movingai_tasks(MOVINGAI_CLASSES[fam[9:]], size, 24)
            else:
                tasks = family_tasks(fam, size, 4, 6)
            yield f"{fam}@{size}", tasks
for name, tasks in groups():
    grids = [t.grid for t in tasks]
    S = np.array([t.start for t in tasks]); G = np.array([t.goal for t in tasks])
    A = search_batch("astar", grids, S, G, None)
    ae = np.array([a.expansions for a in A]); opt = np.array([a.cost for a in A])
    P = []
    for lo in range(0, len(grids), 64):
        P += list(gb.predict(grids[lo:lo+64], S[lo:lo+64], G[lo:lo+64]))
    res = {"gbfs": gb.plan_batch(grids, S, G, maps=P)}
    H = [octile_map(g.shape, G[i]).astype(np.float64) for i, g in enumerate(grids)]
    for v in variants:
        kind, b = v[0], float(v[1:])
        if kind == "m":
            hm = [H[i] * (1 + b * (1 - P[i])) for i in range(len(grids))]
        else:
            hm = [H[i] + b * (1 - P[i]) * octile(S[i], G[i]) for i in range(len(grids))]
        res[v] = search_batch("astar_heuristic", grids, S, G, [h.astype(np.float32) for h in hm])
    out = []
    for k, R in res.items():
        e = np.array([r.expansions for r in R]) / ae; c = np.array([r.cost for r in R]) / opt
        tot.setdefault(k, []).append((e, c))
        out.append(f"{k} {100*e.mean():.1f}/{100*c.mean():.2f}")
    print(f"{name} n={len(tasks)} " + " ".join(out), flush=True)
print("ALL " + " ".join(f"{k} {100*np.concatenate([x[0] for x in v]).mean():.1f}/{100*np.concatenate([x[1] for x in v]).mean():.2f}" for k, v in tot.items()))
