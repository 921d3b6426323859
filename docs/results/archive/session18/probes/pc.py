import csv, sys, collections
rows = list(csv.DictReader(open(sys.argv[1])))
pl = sys.argv[2].split(",")
d = collections.defaultdict(lambda: collections.defaultdict(list))
for r in rows:
    d[r["group"]][r["planner"]].append((float(r["expansions_ratio_pct"]), float(r["cost_ratio_pct"])))
print("class n " + " ".join(pl))
for g, v in d.items():
    out = []
    for p in pl:
        x = v[p]; e = sum(a for a, _ in x) / len(x); c = sum(b for _, b in x) / len(x)
        out.append(f"{e:.1f}/{c:.2f}")
    print(g, len(v[pl[0]]), " ".join(out))
