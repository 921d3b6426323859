"""Several learning curves in one plot and one table (configurations side by side).

Takes ``LABEL=DIR`` pairs, each ``DIR`` written by ``benchmarks/learning_curve.py``
(its ``curve.csv``; ``LABEL=DIR1,DIR2`` joins a run and its warm-started
continuation, shifting the second one's samples and minutes by the first one's end), and writes ``curves.png`` (expansions ratio vs training samples
and vs training wall minutes, one line per configuration and planner) and ``curves.md``
(every row of every curve) to ``--out``:

    python benchmarks/compare_curves.py "ppm compact=out/curve_ppm" \\
        "ppm cnn=out/curve_ppm_cnn" "cf compact=out/curve_cf" --out docs/results/archive/curves
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path


def read_curve(path: Path) -> list[dict[str, float]]:
    """Rows of ``path/curve.csv`` with numeric values."""
    with open(path / "curve.csv", newline="") as f:
        return [{k: float(v) for k, v in r.items()} for r in csv.DictReader(f)]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("curves", nargs="+", help="LABEL=DIR (DIR holds curve.csv)")
    ap.add_argument("--out", type=Path, required=True)
    args = ap.parse_args()

    curves: list[tuple[str, list[dict[str, float]]]] = []
    for item in args.curves:
        label, sep, dirs = item.partition("=")
        if not sep:
            raise SystemExit(f"error: {item!r}: expected LABEL=DIR")
        rows: list[dict[str, float]] = []
        for d in dirs.split(","):
            if not (Path(d) / "curve.csv").is_file():
                raise SystemExit(f"error: {item!r}: {Path(d) / 'curve.csv'} is missing")
            part = read_curve(Path(d))
            if rows:  # a run warm-started from the previous one: continue its axes
                off_s, off_m = rows[-1]["samples"], rows[-1]["wall_min"]
                part = [{**r, "samples": r["samples"] + off_s, "wall_min": r["wall_min"] + off_m}
                        for r in part]
            rows += part
        curves.append((label, rows))

    from matplotlib.figure import Figure

    fig = Figure(figsize=(11, 4.2))
    axes = [fig.add_subplot(1, 2, i + 1) for i in range(2)]
    lines = []
    for label, rows in curves:
        planners = [k[:-4] for k in rows[0] if k.endswith("_exp")]
        for p in planners:
            for ax, x in zip(axes, ("samples", "wall_min"), strict=True):
                ax.plot([r[x] for r in rows], [r[f"{p}_exp"] for r in rows], marker="o",
                        ms=3, label=f"{label}: {p}")
        lines.append(f"\n## {label}\n")
        head = ["step", "samples", "wall_min"] + [f"{p}_{m}" for p in planners
                                                   for m in ("exp", "cost", "opt")]
        lines.append("| " + " | ".join(head) + " |")
        lines.append("|" + "---|" * len(head))
        for r in rows:
            cells = [f"{int(r['step'])}", f"{int(r['samples'])}", f"{r['wall_min']:.1f}"]
            cells += [f"{r[k]:.2f}" for k in head[3:]]
            lines.append("| " + " | ".join(cells) + " |")
    for ax, xl in zip(axes, ("training samples seen", "training wall minutes (1 CPU thread)"), strict=True):
        ax.set_xlabel(xl)
        ax.set_ylabel("expansions, % of A* (validation)")
        ax.set_yscale("log")
        ax.grid(alpha=0.3, which="both")
    axes[1].legend(fontsize=7)
    fig.tight_layout()
    args.out.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out / "curves.png", dpi=110)
    (args.out / "curves.md").write_text(
        "Learning curves side by side; _exp = expansions ratio vs A* (%), _cost = cost ratio "
        "(%), _opt = optimal found (%), each on the validation tasks named in its own "
        "curve.md.\n" + "\n".join(lines) + "\n")
    print(f"wrote {args.out}/curves.png, curves.md")


if __name__ == "__main__":
    main()
