import sys, numpy as np, torch
torch.set_num_threads(1)
from transpath.evaluate.suite import MOVINGAI_CLASSES, family_tasks, movingai_tasks
from transpath.planning.planners import Planner
from transpath.search import search_batch
seed = int(sys.argv[1])
cf = Planner.from_pretrained("wastar-cf", safeguard=False)
cfg = Planner.from_pretrained("wastar-cf", safeguard=True)
hl = Planner.from_pretrained("astar-hl", safeguard=False)
wa = Planner.from_pretrained("wastar", safeguard=False)
for fam in sys.argv[2].split(","):
    tasks = movingai_tasks(MOVINGAI_CLASSES[fam[9:]], 64, 24, seed=seed)[0] if fam.startswith("movingai") else family_tasks(fam, 64, 4, 6, seed=seed)
    grids = [t.grid for t in tasks]; S = np.array([t.start for t in tasks]); G = np.array([t.goal for t in tasks])
    A = search_batch("astar", grids, S, G, None)
    P = cf.predict(grids, S, G)
    H = hl.predict(grids, S, G)
    R1 = cf.plan_batch(grids, S, G); R2 = hl.plan_batch(grids, S, G); R3 = wa.plan_batch(grids, S, G); R4 = cfg.plan_batch(grids, S, G)
    for i, t in enumerate(tasks):
        a = A[i].expansions
        print(fam, i, f"hard {t.hardness:.2f} est {1/max(P[i][tuple(S[i])],1e-3):.2f} hlest {H[i][tuple(S[i])]/max(A[i].cost/t.hardness,1):.2f} cf {R1[i].expansions/a*100:.0f}/{R1[i].cost/A[i].cost*100:.1f} guarded {R4[i].expansions/a*100:.0f}/{R4[i].cost/A[i].cost*100:.1f}{'F' if R4[i].fallback else ''} hl {R2[i].expansions/a*100:.0f}/{R2[i].cost/A[i].cost*100:.1f} wa {R3[i].expansions/a*100:.0f}/{R3[i].cost/A[i].cost*100:.1f}")
