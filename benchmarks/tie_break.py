"""A*'s expansions on fixed task sets: the measurement behind exact tie-breaking (issue 25).

Prints A*'s (``transpath.search.search_batch("astar")``) total and mean expansions and
mean cost on:

* the built-in example map's 12 tasks (``transpath.assets``), no corner cutting;
* every MovingAI map of the development data (``movingai/maps``), its last ``--scen``
  (default 20) ``.scen`` tasks, no corner cutting (MovingAI's rule), costs checked against
  the ``.scen`` optimum;
* the test split of a TMP dataset folder (``--tmp``, default ``../main/data/tmp`` next to
  the project; skipped when it has no complete manifest), with the dataset's corner rule.

Old and new behaviour cannot live in one process (the kernels are one module): run it
once per checkout, ``PYTHONPATH=OTHER/src``, and compare the two outputs (``--json FILE``
keeps every task's expansions).

    OMP_NUM_THREADS=1 NUMBA_NUM_THREADS=1 taskset -c 0 python benchmarks/tie_break.py
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

import numpy as np

import transpath.search as S
from transpath.assets import example_map, example_scen
from transpath.io.movingai import read_map, read_scen

ROOT = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("TRANSPATH_SHARED_DATA", ROOT.parent / "shared" / "data"))


def run_scen(grid: np.ndarray, tasks, label: str) -> dict:
    """A* (no corner cutting) on ``.scen`` tasks; every cost must match the file's optimum."""
    res = S.search_batch("astar", grid, np.array([t.start for t in tasks], np.int64),
                         np.array([t.goal for t in tasks], np.int64), corner_cutting=False)
    bad = [i for i, (t, r) in enumerate(zip(tasks, res, strict=True)) if not t.matches(r.cost)]
    if bad:
        raise SystemExit(f"{label}: {len(bad)} costs differ from the .scen optimum: {bad[:5]}")
    return {"n": len(res), "expansions": [r.expansions for r in res],
            "mean_cost": float(np.mean([r.cost for r in res]))}


def movingai_sets(k: int) -> dict[str, dict]:
    out = {}
    maps = SHARED / "movingai" / "maps"
    for mp in sorted(maps.glob("*.map")) if maps.is_dir() else []:
        scen = SHARED / "movingai" / "scen" / f"{mp.name}.scen"
        if not scen.is_file():
            continue
        out[mp.stem] = run_scen(read_map(mp), read_scen(scen)[-k:], mp.stem)
    return out


def tmp_set(folder: Path) -> dict | None:
    from transpath.data.dataset import open_dataset
    from transpath.errors import TranspathError

    try:
        ds = open_dataset(folder, "test")
    except (TranspathError, OSError) as e:
        print(f"TMP test split: skipped ({e})")
        return None
    maps = np.asarray(ds.maps)
    t = ds.tasks
    grids = [maps[int(m)] for m in t["map"]]
    r = run_list(grids, t["start"], t["goal"], ds.corner_cutting, t["optimal_cost"])
    r["corner_cutting"] = ds.corner_cutting
    return r


def run_list(grids, starts, goals, cc, opt) -> dict:
    res = S.search_batch("astar", grids, np.asarray(starts, np.int64),
                         np.asarray(goals, np.int64), corner_cutting=cc)
    cost = np.array([r.cost for r in res])
    bad = np.abs(cost - np.asarray(opt)) > 1e-6 * np.maximum(1.0, cost)
    if bad.any():
        raise SystemExit(f"{int(bad.sum())} costs differ from the dataset's optimum")
    return {"n": len(res), "expansions": [r.expansions for r in res],
            "mean_cost": float(cost.mean())}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scen", type=int, default=20, help="last N .scen tasks per MovingAI map")
    ap.add_argument("--tmp", type=Path, default=ROOT.parent / "main" / "data" / "tmp")
    ap.add_argument("--sets", default="example,movingai,tmp",
                    help="comma-separated: example, movingai, tmp (default: all)")
    ap.add_argument("--json", type=Path)
    args = ap.parse_args()
    which = set(args.sets.split(","))
    print(f"transpath.search from {Path(S.__file__).parent}")
    sets: dict[str, dict] = {}
    if "example" in which:
        sets["example map (12 tasks)"] = run_scen(read_map(example_map()),
                                                  read_scen(example_scen()), "example")
    if "movingai" in which:
        for name, r in movingai_sets(args.scen).items():
            sets[f"{name} (last {args.scen})"] = r
    tmp = tmp_set(args.tmp) if "tmp" in which else None
    if tmp is not None:
        sets[f"TMP test split (cc={tmp['corner_cutting']})"] = tmp
    print(f"\n{'task set':<34} {'tasks':>6} {'expansions':>12} {'mean':>10} {'mean cost':>10}")
    for name, r in sets.items():
        e = np.asarray(r["expansions"])
        print(f"{name:<34} {r['n']:6d} {int(e.sum()):12d} {e.mean():10.1f} {r['mean_cost']:10.3f}")
    if args.json:
        args.json.write_text(json.dumps(sets))
        print("wrote", args.json)


if __name__ == "__main__":
    main()
