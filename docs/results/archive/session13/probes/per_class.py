import json, sys
d = json.load(open(sys.argv[1]))
P = ["wastar", "wastar-cf", "wastar-ppm", "focal-ppm", "gbfs-ppm", "astar-hl"]
print("| class (tasks) | " + " | ".join(P) + " |")
print("|---|" + "---:|" * len(P))
for c, v in d.items():
    def f(p):
        e, co = v[p]["expansions_ratio_mean_pct"], v[p]["cost_ratio_mean_pct"]
        s = f"{e:.1f} ({co:.1f})"
        return f"**{s}**" if e > 100 else s
    print(f"| {c} ({v['astar']['n']}) | " + " | ".join(f(p) for p in P) + " |")
