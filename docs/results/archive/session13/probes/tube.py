"""Probe: refine GBFS+PPM's path by A* inside a tube around it (radius r) -- cost and added expansions."""
import sys, time
import numpy as np, torch
from scipy.ndimage import binary_dilation
torch.set_num_threads(1)
from transpath.evaluate.suite import family_tasks, movingai_tasks, MOVINGAI_CLASSES
from transpath.data.families import FAMILIES, HELDOUT_FAMILIES
from transpath.planning.planners import Planner
from transpath.search import search_batch

sizes = [int(s) for s in sys.argv[1].split(",")] if len(sys.argv) > 1 else [64]
fams = sys.argv[2].split(",") if len(sys.argv) > 2 else list(HELDOUT_FAMILIES)
gb = Planner.from_pretrained("gbfs-ppm")
radii = [1, 2, 3]
for size in sizes:
    for fam in fams:
        if fam.startswith("movingai-"):
            tasks, _ = movingai_tasks(MOVINGAI_CLASSES[fam[9:]], size, 24)
        else:
            tasks = family_tasks(fam, size, 4, 6)
        grids = [t.grid for t in tasks]
        S = np.array([t.start for t in tasks]); G = np.array([t.goal for t in tasks])
        A = search_batch("astar", grids, S, G, None)
        R = gb.plan_batch(grids, S, G, return_expanded=True)
        rows = {"gbfs": ([], [])}
        for r in radii:
            rows[f"tube{r}"] = ([], [])
            rows[f"exp{r}"] = ([], [])
        for i, t in enumerate(tasks):
            a, g = A[i], R[i]
            opt = t.optimal_cost
            rows["gbfs"][0].append(g.expansions / a.expansions); rows["gbfs"][1].append(g.cost / opt)
            pm = np.zeros(t.grid.shape, bool); p = np.asarray(g.path); pm[p[:, 0], p[:, 1]] = True
            for r in radii:
                tube = binary_dilation(pm, np.ones((3, 3), bool), iterations=r) & ~t.grid
                gt = t.grid | ~tube
                q = search_batch("astar", [gt], S[i:i+1], G[i:i+1], None)[0]
                rows[f"tube{r}"][0].append((g.expansions + q.expansions) / a.expansions)
                rows[f"tube{r}"][1].append(min(q.cost, g.cost) / opt)
                ex = g.expanded | tube if False else None
                # tube = GBFS's expanded cells dilated by r (what GBFS saw)
                em = binary_dilation(g.expanded, np.ones((3, 3), bool), iterations=r - 1) if r > 1 else g.expanded
                gt2 = t.grid | ~(em | pm)
                q2 = search_batch("astar", [gt2], S[i:i+1], G[i:i+1], None)[0]
                rows[f"exp{r}"][0].append((g.expansions + q2.expansions) / a.expansions)
                rows[f"exp{r}"][1].append(min(q2.cost, g.cost) / opt)
        line = f"{fam}@{size} n={len(tasks)} " + " ".join(
            f"{k} {100*np.mean(v[0]):.1f}/{100*np.mean(v[1]):.2f}" for k, v in rows.items())
        print(line, flush=True)
