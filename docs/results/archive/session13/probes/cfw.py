"""Probe: WA*+CF with the heuristic octile/cf weighted by k (cf / k)."""
import sys
import numpy as np, torch
torch.set_num_threads(1)
from transpath.evaluate.suite import family_tasks, movingai_tasks, MOVINGAI_CLASSES
from transpath.evaluate.core import select_tasks, LazyTasks
from transpath.data import open_dataset
from transpath.planning.planners import Planner
from transpath.search import search_batch

sizes = [int(s) for s in sys.argv[1].split(",")]
fams = sys.argv[2].split(",")
ks = [float(x) for x in sys.argv[3].split(",")]
cfp = Planner.from_pretrained("wastar-cf", safeguard=False)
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
            if tasks:
                yield f"{fam}@{size}", tasks
for name, tasks in groups():
    grids = [t.grid for t in tasks]
    S = np.array([t.start for t in tasks]); G = np.array([t.goal for t in tasks])
    A = search_batch("astar", grids, S, G, None)
    ae = np.array([a.expansions for a in A]); opt = np.array([a.cost for a in A])
    P = []
    for lo in range(0, len(grids), 64):
        P += list(cfp.predict(grids[lo:lo+64], S[lo:lo+64], G[lo:lo+64]))
    res = {}
    for k in ks:
        res[f"k{k}"] = search_batch("wastar_cf", grids, S, G, [(p / k).astype(np.float32) for p in P])
    out = []
    for k, R in res.items():
        e = np.array([r.expansions for r in R]) / ae; c = np.array([r.cost for r in R]) / opt
        o = np.mean(np.abs(np.array([r.cost for r in R]) - opt) <= 1e-6 * opt)
        tot.setdefault(k, []).append((e, c))
        out.append(f"{k} {100*e.mean():.1f}/{100*c.mean():.3f}/opt{100*o:.1f}")
    print(f"{name} n={len(tasks)} " + " ".join(out), flush=True)
print("ALL " + " ".join(f"{k} {100*np.concatenate([x[0] for x in v]).mean():.1f}/{100*np.concatenate([x[1] for x in v]).mean():.3f}" for k, v in tot.items()))
