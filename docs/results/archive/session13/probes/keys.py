"""Probe: other keys over the shipped PPM: FS with small w; WA* with h inflated off the PPM."""
import sys
import numpy as np, torch
torch.set_num_threads(1)
from transpath.evaluate.suite import family_tasks, movingai_tasks, MOVINGAI_CLASSES
from transpath.planning.planners import Planner
from transpath.search import search_batch

sizes = [int(s) for s in sys.argv[1].split(",")]
fams = sys.argv[2].split(",")
gb = Planner.from_pretrained("gbfs-ppm", safeguard=False)
fsw = {w: Planner.from_pretrained("focal-ppm", weight=w, safeguard=False) for w in (1.1, 1.25, 1.5, 2.0)}
tot = {}
for size in sizes:
    for fam in fams:
        if fam.startswith("movingai-"):
            tasks, _ = movingai_tasks(MOVINGAI_CLASSES[fam[9:]], size, 24)
        else:
            tasks = family_tasks(fam, size, 4, 6)
        grids = [t.grid for t in tasks]
        S = np.array([t.start for t in tasks]); G = np.array([t.goal for t in tasks])
        A = search_batch("astar", grids, S, G, None)
        ae = np.array([a.expansions for a in A]); opt = np.array([t.optimal_cost for t in tasks])
        P = gb.predict(grids, S, G)
        res = {"gbfs": gb.plan_batch(grids, S, G, maps=P)}
        for w, p in fsw.items():
            res[f"fs{w}"] = p.plan_batch(grids, S, G, maps=P)
        for b in (0.25, 0.5, 1.0, 2.0):
            cf = [1.0 / (1.0 + b * (1.0 - m)) for m in P]
            res[f"inf{b}"] = search_batch("wastar_cf", grids, S, G, [c.astype(np.float32) for c in cf])
        out = []
        for k, R in res.items():
            e = np.array([r.expansions for r in R]) / ae; c = np.array([r.cost for r in R]) / opt
            tot.setdefault(k, []).append((e, c))
            out.append(f"{k} {100*e.mean():.1f}/{100*c.mean():.2f}")
        print(f"{fam}@{size} n={len(tasks)} " + " ".join(out), flush=True)
print("ALL " + " ".join(f"{k} {100*np.concatenate([x[0] for x in v]).mean():.1f}/{100*np.concatenate([x[1] for x in v]).mean():.2f}" for k, v in tot.items()))
