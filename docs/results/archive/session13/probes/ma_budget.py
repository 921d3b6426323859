"""Probe: WA*+PPM's safeguard factor on MovingAI maps at native size (no corner cutting)."""
import sys
from pathlib import Path
import numpy as np, torch
torch.set_num_threads(1)
from transpath.evaluate.movingai import scen_tasks
from transpath.planning import safeguard
from transpath.planning.planners import Planner
from transpath.search import search_batch

D = Path("/work/shared/data/movingai")
maps = sys.argv[1].split(",")
factors = [float(x) for x in sys.argv[2].split(",")]
p = Planner.from_pretrained("wastar-ppm", corner_cutting=False)
for name in maps:
    tasks = scen_tasks(D / "maps" / f"{name}.map", D / "scen" / f"{name}.map.scen", min_hardness=1.05)
    grids = [t.grid for t in tasks]; S = np.array([t.start for t in tasks]); G = np.array([t.goal for t in tasks])
    A = search_batch("astar", grids, S, G, None, corner_cutting=False)
    ae = np.array([a.expansions for a in A]); opt = np.array([a.cost for a in A])
    maps_, _, guide = p.predict_timed(grids, S, G)
    out = []
    for f in factors:
        safeguard.RULES["wastar-ppm"] = safeguard.BudgetRule("estimate", f)
        R = p.plan_batch(grids, S, G, maps=maps_, guide_expansions=guide)
        e = np.array([r.expansions for r in R]) / ae; c = np.array([r.cost for r in R]) / opt
        out.append(f"k{f:g} {100*e.mean():.1f}/{100*c.mean():.2f} fb{sum(r.fallback for r in R)}")
    print(name, len(tasks), " ".join(out), flush=True)
