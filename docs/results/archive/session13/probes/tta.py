"""Probe: test-time augmentation (dihedral transforms, PPM averaged) for GBFS+PPM / FS+PPM."""
import sys
import numpy as np, torch
torch.set_num_threads(1)
from transpath.evaluate.suite import family_tasks, movingai_tasks, MOVINGAI_CLASSES
from transpath.data.families import FAMILIES, HELDOUT_FAMILIES
from transpath.planning.planners import Planner
from transpath.search import search_batch

def tf(a, k, f):
    a = np.rot90(a, k, axes=(-2, -1))
    return np.flip(a, -1) if f else a
def itf(a, k, f):
    if f: a = np.flip(a, -1)
    return np.rot90(a, -k, axes=(-2, -1))
def cells(shape, pts, k, f):
    out = []
    for p in pts:
        m = np.zeros(shape, bool); m[p[0], p[1]] = True
        m = tf(m, k, f); out.append(np.argwhere(m)[0])
    return np.array(out)

TR = {1: [(0, 0)], 2: [(0, 0), (2, 1)], 4: [(0, 0), (1, 0), (2, 0), (3, 0)], "4f": [(0,0),(2,0),(0,1),(2,1)],
      8: [(k, f) for k in range(4) for f in (0, 1)]}
sizes = [int(s) for s in sys.argv[1].split(",")]
fams = sys.argv[2].split(",")
modes = sys.argv[3].split(",") if len(sys.argv) > 3 else ["1", "2", "4", "8"]
planners = {n: Planner.from_pretrained(n) for n in ("gbfs-ppm", "focal-ppm")}
net = planners["gbfs-ppm"]
for size in sizes:
    for fam in fams:
        if fam.startswith("movingai-"):
            tasks, _ = movingai_tasks(MOVINGAI_CLASSES[fam[9:]], size, 24)
        else:
            tasks = family_tasks(fam, size, 4, 6)
        grids = np.stack([t.grid for t in tasks])
        S = np.array([t.start for t in tasks]); G = np.array([t.goal for t in tasks])
        A = search_batch("astar", list(grids), S, G, None)
        ae = np.array([a.expansions for a in A]); opt = np.array([t.optimal_cost for t in tasks])
        preds = {}
        for k, f in TR[8]:
            if not any((k, f) in TR[int(m) if m.isdigit() else m] for m in modes):
                continue
            g2 = np.ascontiguousarray(tf(grids, k, f))
            m = net.predict(g2, cells(grids.shape[1:], S, k, f), cells(grids.shape[1:], G, k, f))
            preds[(k, f)] = np.ascontiguousarray(itf(m, k, f))
        out = []
        for m in modes:
            trs = TR[int(m) if m.isdigit() else m]
            for agg in (["mean"] if m == "1" else ["mean", "max"]):
                P = np.stack([preds[t] for t in trs])
                M = P.mean(0) if agg == "mean" else P.max(0)
                for name, p in planners.items():
                    R = p.plan_batch(list(grids), S, G, maps=list(M))
                    e = np.mean([r.expansions for r in R] / ae) * 100
                    c = np.mean([r.cost for r in R] / opt) * 100
                    out.append(f"{name[:4]}{m}{agg[:2]} {e:.1f}/{c:.2f}")
        print(f"{fam}@{size} n={len(tasks)} " + " ".join(out), flush=True)
