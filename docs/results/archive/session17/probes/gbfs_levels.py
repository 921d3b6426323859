"""Probe (issue 24): GBFS+PPM's cost on unseen classes, from its ties.

GBFS+PPM expands the highest PPM first, the smaller f on ties. With the PPM rounded to q
levels (floor(q x PPM) / q), cells of nearly the same PPM tie, and among them f (A*'s order)
decides: a shorter route inside each band, at more expansions.
No safeguard; the PPM once per task. Usage: gbfs_levels.py SIZES FAMILIES [TMP_DIR N]"""
import sys

import numpy as np
import torch

torch.set_num_threads(1)
from transpath.evaluate.suite import MOVINGAI_CLASSES, family_tasks, movingai_tasks  # noqa: E402
from transpath.planning.planners import Planner  # noqa: E402
from transpath.search import search_batch  # noqa: E402

sizes = [int(s) for s in sys.argv[1].split(",")]
fams = sys.argv[2].split(",") if sys.argv[2] else []
gb = Planner.from_pretrained("gbfs-ppm", safeguard=False)
LEVELS = [50, 20, 10, 5, 3]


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
    P = gb.predict(grids, S, G)
    rows = {"gbfs-ppm": gb.plan_batch(grids, S, G, maps=P)}
    for q in LEVELS:
        rows[f"q{q}"] = gb.plan_batch(grids, S, G, maps=[
            (np.floor(np.clip(m, 0, 1) * q) / q).astype(np.float32) for m in P])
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
