"""The fixed set (session 15's `fixed_set/run.sh`, planners astar,wastar,focal-ppm,
focal-ppm-paper,gbfs-ppm / astar,jps,wastar,focal-ppm,focal-ppm-paper,gbfs-ppm) on session
16's code against session 15's old-code tables: every row but focal-ppm (changed on
purpose), with focal-ppm-paper compared to the old focal-ppm; time columns left out."""
import re
from pathlib import Path

HERE = Path(__file__).parent
OLD = HERE.parent.parent / "session15" / "fixed_set"


def suite_rows(path):
    d, sec = {}, None
    for line in open(path):
        if line.startswith("#"):
            sec = line.strip("# \n")
        m = re.match(r"\| (\S+) \| (.*)\|$", line.strip())
        if m and sec and m.group(1) not in ("planner",) and not m.group(1).startswith("-"):
            d[(sec, m.group(1))] = m.group(2)
    return d


def ma_rows(path):
    d, sec = {}, None
    for line in open(path):
        if line.startswith("#"):
            sec = line.strip("# \n")
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if sec and len(cells) > 5 and cells[0] != "Planner" and not cells[0].startswith("-"):
            d[(sec, cells[0])] = cells[1:6]  # optimal, cost, expansions, bounds, fallbacks
    return d


for name, reader, old in (("suite.md", suite_rows, "suite_old.md"), ("ma.md", ma_rows, "ma_old.md")):
    o, n = reader(OLD / old), reader(HERE / name)
    same, diff = 0, []
    for (sec, p), v in n.items():
        q = "focal-ppm" if p == "focal-ppm-paper" else (None if p == "focal-ppm" else p)
        if q is None or (sec, q) not in o or sec.startswith("End to end"):
            continue
        (diff.append((sec, p)) if o[(sec, q)] != v else None)
        same += o[(sec, q)] == v
    print(f"{name}: {same} rows identical, {len(diff)} differ {diff}")
