"""Probe (issue 24): does the field network know when WA*+CF will lose to A*?

Per task: the network's cf at the start cell (cf = octile / h*, so 1 / cf[start] is its own
estimate of the task's hardness), the true hardness, and WA*+CF's expansions and cost
against A* (safeguard on, as shipped). Prints per-class means and, for a gate "plain A*
when 1 / cf[start] > H", the expansions each H would give per class.
Usage: cf_gate.py SIZES FAMILIES [TMP_DIR N]"""
import sys

import numpy as np
import torch

torch.set_num_threads(1)
from transpath.evaluate.suite import MOVINGAI_CLASSES, family_tasks, movingai_tasks  # noqa: E402
from transpath.planning.planners import Planner  # noqa: E402
from transpath.search import search_batch  # noqa: E402

sizes = [int(s) for s in sys.argv[1].split(",")]
fams = sys.argv[2].split(",") if sys.argv[2] else []
cf = Planner.from_pretrained("wastar-cf")
wa = Planner.from_pretrained("wastar")
GATES = [1.5, 2.0, 3.0, 5.0]


def groups():
    for size in sizes:
        for fam in fams:
            if fam.startswith("movingai-"):
                tasks, _ = movingai_tasks(MOVINGAI_CLASSES[fam[9:]], size, 24)
            else:
                tasks = family_tasks(fam, size, 4, 6)
            yield f"{fam}@{size}", tasks
    if len(sys.argv) > 3:
        from transpath.data.dataset import open_dataset
        ds = open_dataset(sys.argv[3], "test")
        n = int(sys.argv[4])
        idx = np.linspace(0, len(ds) - 1, 4 * n).astype(int)
        tasks = [ds[i] for i in idx]
        yield "tmp", [t for t in tasks if t.hardness >= 1.05][:n]


for name, tasks in groups():
    if not tasks:
        continue
    grids = [t.grid for t in tasks]
    S = np.array([t.start for t in tasks])
    G = np.array([t.goal for t in tasks])
    opt = np.array([t.optimal_cost for t in tasks])
    hard = np.array([t.hardness for t in tasks])
    A = search_batch("astar", grids, S, G, None)
    ae = np.array([a.expansions for a in A], float)
    P = cf.predict(grids, S, G)
    est = np.array([1.0 / max(float(m[tuple(s)]), 1e-3) for m, s in zip(P, S, strict=True)])
    R = cf.plan_batch(grids, S, G, maps=P)
    e = np.array([r.expansions for r in R]) / ae
    c = np.array([r.cost for r in R]) / opt
    W = wa.plan_batch(grids, S, G)
    we = np.array([r.expansions for r in W]) / ae
    gated = " ".join(f"H{h:g} {100 * np.where(est > h, 1.0, e).mean():.1f}/"
                     f"{100 * np.where(est > h, 1.0, c).mean():.2f}"
                     f"({int((est > h).sum())})" for h in GATES)
    print(f"{name} n={len(tasks)} hardness {hard.mean():.2f} est {np.median(est):.2f} "
          f"corr {np.corrcoef(hard, est)[0, 1]:.2f} wastar {100 * we.mean():.1f} "
          f"wastar-cf {100 * e.mean():.1f}/{100 * c.mean():.2f} {gated}", flush=True)
