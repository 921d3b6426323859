"""Probe (issue 24): WA*+CF hedged towards WA*.

WA*+CF searches f = g + octile / cf (cf = h / h*, the field network's). Variants, all on the
WA*+CF kernel through the cf map alone:
* ``max<w>``: cf' = min(cf, 1 / w), so f = g + max(w x octile, octile / cf): at least WA*'s
  greed, the network's cf only adds where it says the way is longer than w x octile;
* ``mul<w>``: cf' = cf / w, f = g + w x octile / cf.
* ``fs<w>``: Focal Search (bound 2) whose FOCAL goes in the order of g + w x octile / cf
  (the ``focal_fhat`` search with score = octile - w x octile / cf), the cost bound 2x.
Beside them: A*, WA* (w = 2), WA*+CF as shipped. No safeguard; the network once per task.
Usage: wcf.py SIZES FAMILIES [TMP_DIR N]"""
import sys

import numpy as np
import torch

torch.set_num_threads(1)
from transpath.evaluate.suite import MOVINGAI_CLASSES, family_tasks, movingai_tasks  # noqa: E402
from transpath.planning.planners import Planner, octile_to  # noqa: E402
from transpath.search import CF_FLOOR, search_batch  # noqa: E402

sizes = [int(s) for s in sys.argv[1].split(",")]
fams = sys.argv[2].split(",") if sys.argv[2] else []
cf = Planner.from_pretrained("wastar-cf", safeguard=False)
wa = Planner.from_pretrained("wastar", safeguard=False)
VARIANTS = {"max1.5": lambda m: np.minimum(m, 1 / 1.5), "max2": lambda m: np.minimum(m, 0.5),
            "max3": lambda m: np.minimum(m, 1 / 3), "mul1.5": lambda m: m / 1.5,
            "mul2": lambda m: m / 2}


def groups():
    for size in sizes:
        for fam in fams:
            if fam.startswith("movingai-"):
                tasks, _ = movingai_tasks(MOVINGAI_CLASSES[fam[9:]], size, 24)
            else:
                tasks = family_tasks(fam, size, 4, 6)
            yield f"{fam}@{size}", [t.grid for t in tasks], np.array([t.start for t in tasks]), \
                np.array([t.goal for t in tasks]), np.array([t.optimal_cost for t in tasks])
    if len(sys.argv) > 3:
        from transpath.data.dataset import open_dataset
        ds = open_dataset(sys.argv[3], "test")
        n = int(sys.argv[4])
        idx = np.linspace(0, len(ds) - 1, 4 * n).astype(int)
        tasks = [ds[i] for i in idx]
        tasks = [t for t in tasks if t.hardness >= 1.05][:n]
        yield "tmp", [t.grid for t in tasks], np.array([t.start for t in tasks]), \
            np.array([t.goal for t in tasks]), np.array([t.optimal_cost for t in tasks])


tot = {}
for name, grids, S, G, opt in groups():
    if not grids:
        continue
    A = search_batch("astar", grids, S, G, None)
    ae = np.array([a.expansions for a in A])
    P = cf.predict(grids, S, G)
    rows = {"wastar": wa.plan_batch(grids, S, G), "wastar-cf": cf.plan_batch(grids, S, G, maps=P)}
    for k, f in VARIANTS.items():
        rows[k] = cf.plan_batch(grids, S, G, maps=[f(m).astype(np.float32) for m in P])
    for w in (1.0, 1.5, 2.0):
        sc = []
        for m, t in zip(P, G, strict=True):
            h = octile_to(m.shape, t)
            sc.append((h - w * h / np.maximum(m, CF_FLOOR)).astype(np.float32))
        rows[f"fs{w:g}"] = search_batch("focal_fhat", grids, S, G, sc, weight=2.0)
    out = []
    for k, R in rows.items():
        e = np.array([r.expansions for r in R]) / ae
        c = np.array([r.cost for r in R]) / opt
        tot.setdefault(k, []).append((e, c, name))
        out.append(f"{k} {100 * e.mean():.1f}/{100 * c.mean():.2f}")
    print(f"{name} n={len(grids)} " + " ".join(out), flush=True)
for scope in ("ALL", "HELD"):
    sel = {k: [x for x in v if scope == "ALL" or x[2].split("@")[0] in ("warehouse", "traps", "rings")]
           for k, v in tot.items()}
    print(scope + " " + " ".join(
        f"{k} {100 * np.concatenate([x[0] for x in v]).mean():.1f}/"
        f"{100 * np.concatenate([x[1] for x in v]).mean():.2f}" for k, v in sel.items() if v))
