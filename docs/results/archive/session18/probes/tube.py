"""How much of GBFS+PPM's cost excess is local: the best path within a tube around its path,
or within the cells it expanded."""
import sys
import numpy as np
import torch
from scipy.ndimage import binary_dilation
torch.set_num_threads(1)
from transpath.data.dataset import open_dataset
from transpath.evaluate.suite import MOVINGAI_CLASSES, family_tasks, movingai_tasks
from transpath.planning.planners import Planner
from transpath.search import search_batch

gb = Planner.from_pretrained("gbfs-ppm", safeguard=False)
seed = int(sys.argv[2])
def tmp_tasks(split, n):
    ds = open_dataset(sys.argv[1], split)
    idx = np.linspace(0, len(ds) - 1, 4 * n).astype(int)
    return [t for t in (ds[i] for i in idx) if t.hardness >= 1.05][:n]
def groups():
    yield "tmp", tmp_tasks("test", 300)
    for fam in sys.argv[3].split(","):
        if fam.startswith("movingai-"):
            yield f"{fam}@64", movingai_tasks(MOVINGAI_CLASSES[fam[9:]], 64, 24, seed=seed)[0]
        else:
            yield f"{fam}@64", family_tasks(fam, 64, 8, 6, seed=seed)
K = np.ones((3, 3), bool)
for name, tasks in groups():
    grids = [t.grid for t in tasks]; S = np.array([t.start for t in tasks]); G = np.array([t.goal for t in tasks])
    opt = np.array([t.optimal_cost for t in tasks])
    A = search_batch("astar", grids, S, G, None); ae = np.array([a.expansions for a in A], float)
    R = gb.plan_batch(grids, S, G, return_expanded=True)
    out = {"gbfs": ([r.cost for r in R], [0] * len(R))}
    for r_ in (0, 1, 2):
        gl, gl2 = [], []
        for g, r in zip(grids, R):
            m = np.zeros(g.shape, bool); m[r.path[:, 0], r.path[:, 1]] = True
            if r_:
                m = binary_dilation(m, K, iterations=r_)
            gl.append(g | ~m)
        T = search_batch("astar", gl, S, G, None)
        out[f"tube{r_}"] = ([t.cost for t in T], [t.expansions for t in T])
    gl = []
    for g, r in zip(grids, R):
        m = r.expanded.copy(); m[r.path[:, 0], r.path[:, 1]] = True
        gl.append(g | ~m)
    T = search_batch("astar", gl, S, G, None)
    out["closed"] = ([t.cost for t in T], [t.expansions for t in T])
    ge = np.array([r.expansions for r in R]) / ae
    s = f"{name} n={len(tasks)} gbfs_exp {100*ge.mean():.1f} "
    s += " ".join(f"{k} {100*np.mean(np.array(c)/opt):.2f}/+{100*np.mean(np.array(e)/ae):.1f}" for k, (c, e) in out.items())
    print(s, flush=True)
