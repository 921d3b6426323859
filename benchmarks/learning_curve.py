"""Learning curve: planning quality of a training run's snapshots against training time.

Every checkpoint of ``transpath train`` also writes
``RUN/snapshots/step_XXXXXXXX.safetensors`` (samples seen and wall time in its
metadata). This script evaluates each snapshot (or every k-th) with the planners
that use its mode, against A*, on the same fixed validation tasks (hardness >=
1.05), and writes ``curve.csv``, ``curve.md`` and ``curve.png`` to ``--out``.

    python benchmarks/learning_curve.py runs/ppm --data data/tmp --tasks 500 --out out/curve_ppm

Columns: snapshot step, samples seen, wall minutes, and per planner the mean
expansions ratio (%), mean cost ratio (%) and optimal-found share (%).
"""

from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path

import numpy as np

PLANNERS = {"ppm": ["gbfs-ppm", "focal-ppm"], "cf": ["wastar-cf"], "h": ["astar-hl"],
            "field": ["wastar-cf", "astar-hl"], "cost": ["neural-astar"]}


def snapshot_points(run: Path, every: int = 1) -> list[tuple[Path, dict]]:
    """(path, metadata) of the run's snapshots, oldest first, every ``every``-th + the last."""
    from transpath.nn.weights import read_metadata

    snaps = sorted((run / "snapshots").glob("step_*.safetensors"))
    if not snaps:
        raise SystemExit(f"error: no snapshots in {run / 'snapshots'}")
    keep = snaps[::every]
    if keep[-1] != snaps[-1]:
        keep.append(snaps[-1])
    return [(p, read_metadata(p)) for p in keep]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run", type=Path)
    ap.add_argument("--data", type=Path, required=True)
    ap.add_argument("--split", default="val")
    ap.add_argument("--tasks", type=int, default=500)
    ap.add_argument("--every", type=int, default=1)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--out", type=Path, required=True)
    args = ap.parse_args()

    import torch

    from transpath.data import open_dataset
    from transpath.evaluate import LazyTasks, build_planners, evaluate_planners, select_tasks

    torch.set_num_threads(args.threads)
    ds = open_dataset(args.data, args.split)
    hardness = np.asarray(ds.tasks["hardness"], dtype=np.float64)
    tasks = LazyTasks(ds, select_tasks(hardness, limit=args.tasks))
    # rows already measured on the same number of tasks (an earlier call with the same
    # --out) are reused, so extending a curve after more training costs only the new points
    done: dict[int, dict] = {}
    old_md = args.out / "curve.md"
    if (args.out / "curve.csv").is_file() and old_md.is_file() and \
            f" on {len(tasks)} {args.split} tasks" in old_md.read_text():
        with open(args.out / "curve.csv", newline="") as f:
            for r in csv.DictReader(f):
                done[int(r["step"])] = {k: (float(v) if "." in v else int(v))
                                        for k, v in r.items()}
    rows = []
    for path, md in snapshot_points(args.run, args.every):
        if int(md["global_step"]) in done:
            rows.append(done[int(md["global_step"])])
            continue
        mode = json.loads(md["config"])["mode"]
        labels = ["astar"] + [f"{p}@{path}" for p in PLANNERS[mode]]
        # the dataset's move rule (a set built with --no-corner-cutting is planned without)
        planners, _ = build_planners(labels, corner_cutting=bool(ds.corner_cutting))
        ev = evaluate_planners(tasks, planners, n_examples=0, progress=False)
        summ = ev.summary()
        row = {"step": int(md["global_step"]), "samples": int(md["samples_seen"]),
               "wall_min": round(float(md["wall_time_s"]) / 60, 1)}
        for label, s in summ.items():
            if label == "astar":
                continue
            name = label.split("@")[0]
            row[f"{name}_exp"] = round(s["expansions_ratio_mean_pct"], 2)
            row[f"{name}_cost"] = round(s["cost_ratio_mean_pct"], 3)
            row[f"{name}_opt"] = round(s["optimal_found_pct"], 1)
        rows.append(row)
        print(row, flush=True)

    args.out.mkdir(parents=True, exist_ok=True)
    keys = list(rows[0])
    with open(args.out / "curve.csv", "w", newline="") as f:
        w = csv.DictWriter(f, keys)
        w.writeheader()
        w.writerows(rows)
    lines = ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    lines += ["| " + " | ".join(str(r[k]) for k in keys) + " |" for r in rows]
    (args.out / "curve.md").write_text(
        f"Learning curve of {args.run} on {len(tasks)} {args.split} tasks (hardness >= 1.05); "
        "_exp = expansions ratio vs A* (%), _cost = cost ratio (%), _opt = optimal found (%).\n\n"
        + "\n".join(lines) + "\n")

    from matplotlib.figure import Figure

    fig = Figure(figsize=(6, 4))
    ax = fig.add_subplot()
    for k in keys:
        if k.endswith("_exp"):
            ax.plot([r["wall_min"] for r in rows], [r[k] for r in rows], marker="o", label=k[:-4])
    ax.set_xlabel("training wall minutes")
    ax.set_ylabel("expansions, % of A*")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(args.out / "curve.png", dpi=110)
    print(f"wrote {args.out}/curve.csv, curve.md, curve.png")


if __name__ == "__main__":
    main()
