"""Probe (issue 24): WA*+CF's safeguard budget factor (octile x F, then A* goes on from the
search's state). WA*+CF is above A* on the mazes at 64 (maze@64 101.5%, movingai-maze@64
118.9%); a tighter budget hands those tasks to A* sooner, where the resumed A* reuses what
WA*+CF closed. Safeguard on, the field network once per task, the 64x64 suite classes and
1,000 TMP test tasks. Usage: budget_cf.py FACTORS TMP_DIR N"""
import sys

import numpy as np
import torch

torch.set_num_threads(1)
from transpath.evaluate.suite import MOVINGAI_CLASSES, family_tasks, movingai_tasks  # noqa: E402
from transpath.planning import safeguard  # noqa: E402
from transpath.planning.planners import Planner  # noqa: E402
from transpath.search import search_batch  # noqa: E402

factors = [float(x) for x in sys.argv[1].split(",")]
FAMS = ["random", "caves", "maze", "rooms", "city", "shapes", "warehouse", "traps", "rings",
        "movingai-city", "movingai-maze", "movingai-game"]
pl = Planner.from_pretrained("wastar-cf")


def groups():
    for fam in FAMS:
        if fam.startswith("movingai-"):
            tasks, _ = movingai_tasks(MOVINGAI_CLASSES[fam[9:]], 64, 24)
        else:
            tasks = family_tasks(fam, 64, 4, 6)
        yield f"{fam}@64", tasks
    from transpath.data.dataset import open_dataset
    ds = open_dataset(sys.argv[2], "test")
    n = int(sys.argv[3])
    idx = np.linspace(0, len(ds) - 1, 4 * n).astype(int)
    tasks = [ds[i] for i in idx]
    yield "tmp", [t for t in tasks if t.hardness >= 1.05][:n]


tot = {}
for name, tasks in groups():
    if not tasks:
        continue
    grids = [t.grid for t in tasks]
    S = np.array([t.start for t in tasks])
    G = np.array([t.goal for t in tasks])
    opt = np.array([t.optimal_cost for t in tasks])
    ae = np.array([a.expansions for a in search_batch("astar", grids, S, G, None)])
    P = pl.predict(grids, S, G)
    out = []
    for f in factors:
        safeguard.RULES["wastar-cf"] = safeguard.BudgetRule("octile", f)
        R = pl.plan_batch(grids, S, G, maps=P)
        e = np.array([r.expansions for r in R]) / ae
        c = np.array([r.cost for r in R]) / opt
        fb = sum(bool(r.fallback) for r in R)
        tot.setdefault(f, []).append((e, c, name))
        out.append(f"F{f:g} {100 * e.mean():.1f}/{100 * c.mean():.2f} fb{fb}")
    print(f"{name} n={len(tasks)} " + " ".join(out), flush=True)
for scope in ("ALL64", "HELD64"):
    sel = {f: [x for x in v if x[2] != "tmp" and (scope == "ALL64" or x[2].split("@")[0] in
                                                  ("warehouse", "traps", "rings"))]
           for f, v in tot.items()}
    print(scope + " " + " ".join(
        f"F{f:g} {100 * np.concatenate([x[0] for x in v]).mean():.1f}/"
        f"{100 * np.concatenate([x[1] for x in v]).mean():.2f}" for f, v in sel.items()))
