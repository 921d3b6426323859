"""Probe (issue 26): follow a planner name from `transpath solve --planner NAME` down to the
search kernel and back. A profile hook records every call into a `transpath` module made
from another module (the entry into a module); the output is the sequence of entries and,
per module, how many separate stretches of the trace it occupies on the way down and up.
Usage: trace_name.py NAME  (runs `solve` in-process on a small generated map)."""
import sys
from collections import Counter

import numpy as np

from transpath.cli import app  # noqa: E402

name = sys.argv[1] if len(sys.argv) > 1 else "wastar-ppm"
rng = np.random.default_rng(0)
grid = rng.random((64, 64)) < 0.2
grid[0, 0] = grid[63, 63] = False
path = "/tmp/trace_map.map"
with open(path, "w") as f:
    f.write("type octile\nheight 64\nwidth 64\nmap\n")
    f.write("\n".join("".join("@" if b else "." for b in row) for row in grid) + "\n")

stack: list[str] = []
entries: list[tuple[str, str]] = []


def mod_of(frame) -> str | None:
    m = frame.f_globals.get("__name__", "")
    return m if m.startswith("transpath") else None


def hook(frame, event, arg):
    if event != "call":
        return
    callee = mod_of(frame)
    if callee is None:
        return
    caller = frame.f_back
    while caller is not None and mod_of(caller) is None:
        caller = caller.f_back
    src = mod_of(caller) if caller is not None else None
    if frame.f_code.co_name.startswith("<"):  # module bodies (imports), lambdas, comprehensions
        return
    if src != callee and src is not None:
        entries.append((src, f"{callee}.{frame.f_code.co_qualname}"))


sys.setprofile(hook)
try:
    app(["solve", path, "--start", "0,0", "--goal", "63,63", "--planner", name,
         "--plot", "/tmp/trace_plot.png"], standalone_mode=False)
finally:
    sys.setprofile(None)
seen = []
for src, dst in entries:
    if not seen or seen[-1] != (src, dst):
        seen.append((src, dst))
print("calls across modules after the imports (caller module -> callee function), in order,"
      " consecutive repeats folded:")
for src, dst in seen:
    print(f"  {src} -> {dst}")
solve_calls = Counter(dst for src, dst in seen if src == "transpath.cli.solve")
print("what cli.solve calls, and how often:", dict(solve_calls))
