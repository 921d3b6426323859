"""Probe (issue 24): Focal Search whose FOCAL order is WA*+PPM's f.

FOCAL (the open nodes with f <= w x f_min, f = g + octile) goes in the order of
g + octile x (v - (v - 1) x PPM): weighted A*'s heuristic off the cells the network puts on
the path, A*'s on them. The cost bound is Focal Search's own (w = 2) whatever the order.
Needs the probe kernel: a copy of src/ (session 17, before the product's ``focal_fhat``) whose
two FOCAL pushes in ``search/_kernels.py`` key on ``sbits(f - score)`` instead of
``sbits(-score)``, run with PYTHONPATH=<copy>/src; so the score passed is -(v - 1) x (1 - PPM) x octile(c, goal). Beside it: WA* (w = 2), WA*+PPM
(unbounded focal, w = 2 and 3; its kernel is not touched) and FS+PPM with the paper's score
(probe kernel with score = -1e6 x PPM, i.e. the PPM decides, ties in f order: the paper's).
No safeguard; the PPM once per task. Usage: wfocal.py SIZES[w] FAMILIES [TMP_DIR N]"""
import os
import sys

import numpy as np
import torch

torch.set_num_threads(1)
from transpath.evaluate.suite import MOVINGAI_CLASSES, family_tasks, movingai_tasks  # noqa: E402
from transpath.planning.planners import Planner, detour_score  # noqa: E402
from transpath.search import search_batch  # noqa: E402

#: (v, c): FOCAL in the order of g + octile x (v - (v - 1) PPM) - c x L x (PPM - 0.05 detour),
#: L = octile(start, goal): c = 0 is WA*+PPM's f alone, large c the shipped score (PPM - 0.05 detour)
VC = [(2.0, 0.0), (3.0, 0.0), (2.0, 0.02), (2.0, 0.05), (2.0, 0.1), (2.0, 0.25), (2.0, 1.0)]
if os.environ.get("WFOCAL_C"):  # another sweep of c at v = 2, e.g. WFOCAL_C=0.1,0.15,0.2
    VC = [(2.0, float(c)) for c in os.environ["WFOCAL_C"].split(",")]
WHOLE = sys.argv[1].endswith("w")  # "128w": the PPM of the whole map, not the pyramid's
sizes = [int(s) for s in sys.argv[1].rstrip("w").split(",")]
fams = sys.argv[2].split(",") if sys.argv[2] else []
fs = Planner.from_pretrained("focal-ppm-paper", safeguard=False)
wa = Planner.from_pretrained("wastar", safeguard=False)
wp = {w: Planner.from_pretrained(f"wastar-ppm-w{w:g}", safeguard=False) for w in (2, 3)}


def octile(shape, r, c):
    rr, cc = np.indices(shape)
    dr, dc = np.abs(rr - r), np.abs(cc - c)
    return np.maximum(dr, dc) + (np.sqrt(2) - 1) * np.minimum(dr, dc)


def score(P, S, G, v, c=0.0):
    if v is None:  # the paper's: PPM first
        return [(np.float32(1e6) * np.asarray(m, np.float32)) for m in P]
    out = []
    for m, s, t in zip(P, S, G, strict=True):
        x = -(v - 1.0) * (1.0 - np.clip(m, 0, 1)) * octile(m.shape, *t)
        if c:
            L = max(octile(m.shape, *t)[tuple(s)], 1.0)
            x = x + c * L * detour_score(m, s, t)
        out.append(x.astype(np.float32))
    return out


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
    # over 64: the pyramid's PPM, whose coarse search's expansions count (as in the product)
    P, _, ge = fs.predict_timed(list(grids), S, G)
    if WHOLE and grids[0].shape[0] > 64:
        P, ge = wp[2].predict(grids, S, G), None  # WA*+PPM's: the whole map up to 128
    rows = {"wastar": wa.plan_batch(grids, S, G)}
    for w, p in wp.items():
        rows[f"wppm{w}"] = p.plan_batch(grids, S, G)
    rows["fs-paper"] = fs.plan_batch(grids, S, G, maps=score(P, S, G, None), guide_expansions=ge)
    rows["fs-detour"] = fs.plan_batch(grids, S, G, maps=score(P, S, G, 1.0, 1e6), guide_expansions=ge)
    for v, c in VC:
        rows[f"v{v:g}c{c:g}"] = fs.plan_batch(grids, S, G, maps=score(P, S, G, v, c), guide_expansions=ge)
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
