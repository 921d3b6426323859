"""Per-class table of an evaluate-suite / evaluate-ood report: expansions / cost (tasks worse
than A*) of the named planners side by side. Usage: per_class.py TABLE.md PLANNER..."""
import re
import sys

txt = open(sys.argv[1]).read()
names = sys.argv[2:]
print("| class | " + " | ".join(names) + " |")
print("|---" * (len(names) + 1) + "|")
for block in re.split(r"\n##+ ", txt)[1:]:
    title = block.split("\n")[0]
    rows = {}
    for line in block.split("\n"):
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) >= 4 and cells[0] in names:
            rows[cells[0]] = cells
    if len(rows) < len(names):
        continue
    out = []
    for n in names:
        c = rows[n]
        if "±" in line or "±" in c[2]:  # evaluate-ood layout: optimal, cost, expansions
            out.append(f"{c[3].split()[0]} / {c[2].split()[0]}")
        else:  # suite layout: expansions, cost, optimal, worse
            out.append(f"{c[1]} / {c[2]} ({c[4]})")
    print(f"| {title} | " + " | ".join(out) + " |")
