"""Probe: the shipped WA*+CF (both heads, the hard-task rule) at small weights, TMP; the
stretch target's 33% with 89% optimal. Safeguard off. Usage: meanw.py TMP_DIR SPLIT N"""
import sys
import numpy as np
import torch
torch.set_num_threads(1)
from transpath.data.dataset import open_dataset
from transpath.planning.planners import Planner
from transpath.search import search_batch
ds = open_dataset(sys.argv[1], sys.argv[2]); n = int(sys.argv[3])
idx = np.linspace(0, len(ds) - 1, 4 * n).astype(int)
tasks = [t for t in (ds[i] for i in idx) if t.hardness >= 1.05][:n]
grids = [t.grid for t in tasks]; S = np.array([t.start for t in tasks]); G = np.array([t.goal for t in tasks])
A = search_batch("astar", grids, S, G, None); ae = np.array([a.expansions for a in A], float)
ac = np.array([a.cost for a in A])
out = []
for w in (1.0, 1.02, 1.03, 1.05, 1.1, 1.3):
    q = Planner.from_pretrained(f"wastar-cf-w{w:g}", safeguard=False)
    R = q.plan_batch(grids, S, G)
    e = np.array([r.expansions for r in R]) / ae; c = np.array([r.cost for r in R]) / ac
    out.append(f"w{w:g} {100*e.mean():.2f}/{100*c.mean():.3f}/{100*np.mean(np.abs(c-1)<=1e-6):.1f}")
print(sys.argv[2], len(tasks), " ".join(out), flush=True)
