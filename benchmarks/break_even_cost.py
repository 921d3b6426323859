"""Where learned guidance pays: the break-even by a per-expansion cost of c microseconds.

Many real planners pay per expansion (a collision check, a cost lookup, a lazy edge); on
an explicit grid an expansion costs A* ~0.2 us. This benchmark measures, per map size,
each planner's time and expansions side by side in one process, then adds a simulated
cost of c us per expansion:

    time(c) = guidance ms + search ms + c * expansions / 1000

and gives the c from which each learned planner is faster than A* and than JPS. Two
ways to charge JPS (and the learned planners over jump points, ``*-jps``): per jump
point expanded (``per expansion``: the cost is paid per node, e.g. a lazy edge or a
heuristic evaluation) or per cell its jumps scan (``per cell``: the cost is paid for
every cell a search looks at, e.g. a collision check; the cell planners are charged
per expansion in both). A* and the learned planners on cells are charged per expansion.

Sizes (as ``benchmarks/break_even.py`` picks its maps): 64 = tasks of the TMP test split
(``--tmp``, the dataset's rule: corner cutting; the network batched 64 maps a call);
256 / 512 / 1024 = Berlin_1_256's longest scen bucket (``--tasks`` tasks) with the map
scaled 1 / 2 / 4 times (every cell an f x f block; no corner cutting, the MovingAI rule).
Learned planners: the shipped weights, torch, ``--precision`` (default fp32: on the
loaded core of session 10 bf16 autocast ran the network ~7x slower than fp32, where a
quiet machine had it ~2.7x faster), ``--threads`` threads, the safeguard off unless
``--safeguard`` (the fallback to A* after an expansion budget); PPM planners
guide maps larger than 64 through the pyramid (its coarse routes' expansions counted).
Times are CPU ms of this process (``time.process_time``: on a shared core robust to
other jobs), per task: the guidance's best of ``--guide-reps`` passes (a warm process
that plans on the map again), every search the median of ``--reps`` passes.

``--verify C``: checks the model with a real busy-wait of C us per expansion inside the
JPS kernels of `benchmarks/guided_jps_lib.py` (plain JPS and GBFS+PPM over jump
points, at every size): measured against predicted time. A* and the cell planners
run the product kernels, which have no such hook: for them the line is the model.

    OMP_NUM_THREADS=1 NUMBA_NUM_THREADS=1 taskset -c 0 python benchmarks/break_even_cost.py \
        --out docs/results/archive/session10_break_even [--sizes 64,256,512,1024] [--verify 20]
"""

from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "NUMBA_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import argparse  # noqa: E402
import gc  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
LEARNED = ("gbfs-ppm", "focal-ppm", "wastar-cf", "astar-hl")
#: learned planner -> (guided_jps algorithm, map) of its version over jump points
ON_JUMP_POINTS = {"gbfs-ppm": "gbfs", "focal-ppm": "focal_search", "wastar-cf": "wastar_cf"}


def cpu_median(fn, reps: int) -> tuple[float, object]:
    """(median CPU seconds of ``fn()`` over ``reps`` calls after one untimed call (it
    compiles a kernel's specialisation for these argument types if numba has none), the
    last result)."""
    times = []
    out = fn()
    for _ in range(reps):
        gc.collect()
        gc.disable()
        t0 = time.process_time()
        out = fn()
        times.append(time.process_time() - t0)
        gc.enable()
    return statistics.median(times), out


def tmp_tasks(folder: Path, n: int) -> tuple[list[np.ndarray], np.ndarray, np.ndarray, bool]:
    """``n`` tasks of the TMP test split spread over it (every k-th task)."""
    from transpath.data.dataset import open_dataset

    ds = open_dataset(folder, "test")
    idx = np.linspace(0, len(ds) - 1, n).astype(np.int64)
    t = ds.tasks[idx]
    maps = np.asarray(ds.maps)
    grids = [np.array(maps[int(m)]) for m in t["map"]]
    return (grids, np.asarray(t["start"], np.int64), np.asarray(t["goal"], np.int64),
            ds.corner_cutting)


def scaled_tasks(map_name: str, factor: int, n: int
                 ) -> tuple[list[np.ndarray], np.ndarray, np.ndarray, bool]:
    """``benchmarks/break_even.py``'s tasks: the longest bucket, the map scaled by ``factor``."""
    from transpath.evaluate.movingai import resolve_scen, scen_tasks
    from transpath.evaluate.ood import resolve_map

    path = resolve_map(map_name)
    tasks = scen_tasks(path, resolve_scen(path), buckets=1, per_bucket=n)
    base = tasks[0].grid
    grid = np.kron(base, np.ones((factor, factor), bool)) if factor > 1 else base
    off = factor // 2
    s = np.array([[t.start[0] * factor + off, t.start[1] * factor + off] for t in tasks])
    g = np.array([[t.goal[0] * factor + off, t.goal[1] * factor + off] for t in tasks])
    return [grid] * len(tasks), s, g, False


def load_planners(cc: bool, names: tuple[str, ...], precision: str = "fp32",
                  safeguard: bool = False) -> dict:
    from transpath.planning.planners import Planner

    out = {}
    for name in names:
        p = Planner.from_pretrained(name, precision=precision, corner_cutting=cc,
                                    engine="torch", safeguard=safeguard)
        p.predict(np.zeros((2, 64, 64), bool), np.array([[0, 0]] * 2), np.array([[9, 9]] * 2))
        out[name] = p
    return out


def measure(grids: list[np.ndarray], s: np.ndarray, g: np.ndarray, cc: bool, planners: dict,
            reps: int, guide_reps: int, jps_variants: bool = True) -> dict[str, dict]:
    """Per planner: mean expansions (and scanned cells), mean cost / A*'s, guidance and
    search CPU ms per task; A*, JPS, the learned planners and (``jps_variants``) the
    learned maps over jump points. Every cost is checked against A*'s."""
    from guided_jps_lib import guided_jps_batch
    from transpath.search import search_batch

    n = len(grids)
    rows: dict[str, dict] = {}
    t_a, ref = cpu_median(lambda: search_batch("astar", grids, s, g, corner_cutting=cc), reps)
    a_cost = np.array([r.cost for r in ref])
    if not all(r.found for r in ref):
        raise SystemExit("A* found no path on some task")

    def row(name: str, res, guide_ms: float, search_s: float, extra_exp=None) -> None:
        cost = np.array([r.cost for r in res])
        exp = np.array([r.expansions for r in res], np.float64)
        if extra_exp is not None:
            exp = exp + extra_exp
        if not all(r.found for r in res) or np.any(cost < a_cost - 1e-6 * a_cost):
            raise SystemExit(f"{name}: a task without a path or below A*'s cost")
        sc = [r.scanned for r in res]
        rows[name] = {"expansions": float(exp.mean()),
                      "guide_expansions": 0.0 if extra_exp is None else float(np.mean(extra_exp)),
                      "scanned": float(np.mean(sc)) if sc[0] is not None else None,
                      "cost_pct": float(100 * np.mean(cost / a_cost)),
                      "guide_ms": guide_ms, "search_ms": 1000 * search_s / n}

    row("astar", ref, 0.0, t_a)
    t_j, res = cpu_median(lambda: search_batch("jps", grids, s, g, corner_cutting=cc), reps)
    if np.any(np.abs(np.array([r.cost for r in res]) - a_cost) > 1e-9 * a_cost):
        raise SystemExit("JPS: a cost differs from A*'s")
    row("jps", res, 0.0, t_j)
    for name, p in planners.items():
        best = math.inf
        for _ in range(guide_reps):
            gc.collect()
            t0 = time.process_time()
            maps, _, guide = p.predict_timed(grids, s, g)
            best = min(best, time.process_time() - t0)
        guide_ms = 1000 * best / n
        t_p, res = cpu_median(lambda p=p, maps=maps, guide=guide: p.plan_batch(
            grids, s, g, maps, guide_expansions=guide), reps)
        row(name, res, guide_ms, t_p)
        rows[name]["guide_expansions"] = float(np.mean(guide))
        if p.spec.bound is not None and any(
                r.cost > p.spec.bound * c * (1 + 1e-9) for r, c in zip(res, a_cost, strict=True)):
            raise SystemExit(f"{name}: a cost above its bound")
        alg = ON_JUMP_POINTS.get(name)
        if jps_variants and alg is not None:
            kw = {"weight": p.spec.weight} if alg == "focal_search" else {}
            t_v, res = cpu_median(lambda alg=alg, maps=maps, kw=kw: guided_jps_batch(
                alg, grids, s, g, maps, corner_cutting=cc, **kw), reps)
            row(f"{name}-jps", res, guide_ms, t_v, extra_exp=np.asarray(guide, np.float64))
            if alg == "focal_search" and any(
                    r.cost > p.spec.weight * c * (1 + 1e-9)
                    for r, c in zip(res, a_cost, strict=True)):
                raise SystemExit(f"{name}-jps: a cost above Focal's bound")
    return rows


def charged(r: dict, per_cell: bool) -> float:
    """The count a planner pays c for: expansions, or (``per_cell``, JPS family) scanned."""
    if per_cell and r["scanned"] is not None:
        return r["scanned"] + r["guide_expansions"]  # the pyramid's coarse routes: cells
    return r["expansions"]


def base_ms(r: dict) -> float:
    return r["guide_ms"] + r["search_ms"]


def break_even(p: dict, q: dict, per_cell: bool) -> float | None:
    """The c (us) from which ``p`` is faster than ``q`` (0: always; None: never)."""
    dp, dq = base_ms(p), base_ms(q)
    ep, eq = charged(p, per_cell), charged(q, per_cell)
    if dp <= dq and ep <= eq:
        return 0.0
    if ep >= eq:
        return None
    return 1000.0 * (dp - dq) / (eq - ep)


def fmt_c(c: float | None) -> str:
    if c is None:
        return "never"
    if c == 0:
        return "always"
    return f"{c:.3g}"


def verify(grids, s, g, cc, planners, rows, c_us: float, reps: int) -> list[dict]:
    """A real busy-wait of ``c_us`` per expansion in the guided JPS kernels against the model."""
    import guided_jps_kernels as GK
    from guided_jps_lib import guided_jps_batch

    GK.spin_alone(10, 10)
    reps_cal = 20000
    rounds = 1000
    t0 = time.process_time()
    GK.spin_alone(rounds, reps_cal)
    per_round_us = 1e6 * (time.process_time() - t0) / (rounds * reps_cal)
    spin = max(1, int(round(c_us / per_round_us)))
    c_real = spin * per_round_us
    n = len(grids)
    out = []
    maps = None
    if "gbfs-ppm" in planners:
        maps, _, _ = planners["gbfs-ppm"].predict_timed(grids, s, g)
    for label, alg, m in (("jps (guided kernel, A*'s order)", "jps", None),
                          ("gbfs-ppm-jps", "gbfs", maps)):
        if alg == "gbfs" and m is None:
            continue
        t_0, r0 = cpu_median(lambda alg=alg, m=m: guided_jps_batch(
            alg, grids, s, g, m, corner_cutting=cc), reps)
        t_c, _ = cpu_median(lambda alg=alg, m=m: guided_jps_batch(
            alg, grids, s, g, m, corner_cutting=cc, spin=spin), reps)
        e = float(np.mean([r.expansions for r in r0]))
        pred = 1000 * t_0 / n + c_real * e / 1000
        meas = 1000 * t_c / n
        out.append({"planner": label, "c_us": c_real, "expansions": e,
                    "search_ms": 1000 * t_0 / n, "predicted_ms": pred, "measured_ms": meas})
    return out


def summary(results: dict) -> None:
    """The break-even c (us) of every guided planner at every size, in one table."""
    sizes = list(results)
    names = [k for k in results[sizes[0]]["rows"] if k not in ("astar", "jps")]
    print("\n### Break-even c (us per expansion): vs A* / vs JPS charged per jump point / "
          "vs JPS charged per scanned cell\n")
    print("| planner | " + " | ".join(results[s]["label"].split(" (")[0] for s in sizes) + " |")
    print("|---|" + "---:|" * len(sizes))
    for name in names:
        cells = []
        for s in sizes:
            rows = results[s]["rows"]
            if name not in rows:
                cells.append("")
                continue
            r = rows[name]
            cells.append(" / ".join(fmt_c(break_even(r, rows[b], pc)) for b, pc in
                                    (("astar", False), ("jps", False), ("jps", True))))
        print(f"| {name} | " + " | ".join(cells) + " |")


def figure(results: dict, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from transpath import palette as pal

    colours = {"astar": pal.rgb01(pal.BLOCKED), "jps": (0.55, 0.55, 0.6),
               "gbfs-ppm": pal.rgb01(pal.OVERLAY), "focal-ppm": pal.rgb01(pal.START),
               "wastar-cf": pal.rgb01(pal.EXPANDED), "astar-hl": pal.rgb01(pal.PATH)}
    sizes = list(results)
    fig, axes = plt.subplots(2, len(sizes), figsize=(4.4 * len(sizes), 8.4), squeeze=False)
    c = np.logspace(-2, 3, 200)
    for k, per_cell in enumerate((False, True)):
        for ax, size in zip(axes[k], sizes, strict=True):
            rows = results[size]["rows"]
            for name, r in rows.items():
                base = name.removesuffix("-jps")
                style = ":" if name.endswith("-jps") else "-"
                lw = 2.6 if name in ("astar", "jps") else 1.6
                ax.plot(c, base_ms(r) + c * charged(r, per_cell) / 1000, style,
                        color=colours.get(base, (0.3, 0.3, 0.3)), lw=lw, label=name)
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_xlabel("simulated cost c (us) per " + ("cell visited" if per_cell
                                                          else "expansion"))
            ax.set_ylabel("time per query (ms)")
            ax.set_title(results[size]["label"] + ("\nJPS family: c per scanned cell"
                                                   if per_cell else
                                                   "\nJPS family: c per jump point"),
                         fontsize=9)
            ax.grid(True, which="major", alpha=0.3)
    axes[0][0].legend(fontsize=7, loc="upper left")
    fig.suptitle("Break-even by per-expansion cost: guidance + search + c x expansions "
                 "(one core, shared with other jobs)", fontsize=10)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", default="64,256,512,1024")
    ap.add_argument("--map", default="Berlin_1_256")
    ap.add_argument("--tasks", type=int, default=10, help="scen tasks at sizes >= 256")
    ap.add_argument("--tmp", type=Path, default=ROOT.parent / "main" / "data" / "tmp")
    ap.add_argument("--tmp-tasks", type=int, default=256)
    ap.add_argument("--planners", default=",".join(LEARNED))
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--guide-reps", type=int, default=2)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--precision", default="fp32", help="fp32 or bf16 (the network)")
    ap.add_argument("--safeguard", action="store_true",
                    help="the learned planners' safeguard on (off by default: session 10's "
                         "numbers were measured before it existed)")
    ap.add_argument("--verify", type=float, default=0.0, help="busy-wait check at C us")
    ap.add_argument("--no-jps-variants", action="store_true")
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument("--plot-from", default="",
                    help="comma-separated JSON files of earlier runs: only the summary and "
                         "the figure (into --out), from their sizes")
    args = ap.parse_args()
    if args.plot_from:
        results = {}
        for f in args.plot_from.split(","):
            results.update({int(k): v for k, v in json.loads(Path(f).read_text()).items()})
        results = dict(sorted(results.items()))
        summary(results)
        if args.out:
            args.out.mkdir(parents=True, exist_ok=True)
            figure(results, args.out / "break_even_cost.png")
        return
    import torch

    from transpath.search import warmup

    torch.set_num_threads(args.threads)
    warmup(("astar", "jps", "gbfs", "focal_search", "wastar_cf", "astar_heuristic"))
    names = tuple(x for x in args.planners.split(",") if x)
    results: dict = {}
    loaded: dict[bool, dict] = {}
    print(f"CPU ms per task (process time), {args.threads} thread(s), torch {args.precision}; "
          f"searches median of {args.reps}, guidance best of {args.guide_reps}")
    for size in (int(x) for x in args.sizes.split(",")):
        if size == 64:
            grids, s, g, cc = tmp_tasks(args.tmp, args.tmp_tasks)
            label = f"64 x 64 (TMP test, {len(grids)} tasks)"
        else:
            f = size // 256
            if f * 256 != size:
                raise SystemExit(f"--sizes: {size} is not 256 times a whole factor (or 64)")
            grids, s, g, cc = scaled_tasks(args.map, f, args.tasks)
            label = f"{size} x {size} ({args.map} x{f}, {len(grids)} tasks)"
        if cc not in loaded:
            loaded[cc] = load_planners(cc, names, args.precision, args.safeguard)
        t0 = time.perf_counter()
        rows = measure(grids, s, g, cc, loaded[cc], args.reps, args.guide_reps,
                       not args.no_jps_variants)
        results[size] = {"label": label, "rows": rows}
        if args.verify:
            results[size]["verify"] = verify(grids, s, g, cc, loaded[cc], rows, args.verify,
                                             args.reps)
        print(f"\n### {label} ({time.perf_counter() - t0:.0f} s)\n")
        print("| planner | expansions | of which coarse routes | scanned | cost % of A* | "
              "guidance ms | search ms | c* vs A* (us) | c* vs JPS, per expansion | "
              "c* vs JPS, per cell |")
        print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
        for name, r in rows.items():
            sc = "" if r["scanned"] is None else f"{r['scanned']:,.0f}"
            cs = ["", "", ""] if name in ("astar", "jps") else [
                fmt_c(break_even(r, rows["astar"], False)),
                fmt_c(break_even(r, rows["jps"], False)),
                fmt_c(break_even(r, rows["jps"], True))]
            print(f"| {name} | {r['expansions']:,.0f} | {r['guide_expansions']:,.0f} | {sc} | "
                  f"{r['cost_pct']:.2f} | "
                  f"{r['guide_ms']:.2f} | {r['search_ms']:.3f} | " + " | ".join(cs) + " |",
                  flush=True)
        for v in results[size].get("verify", []):
            print(f"\nbusy-wait check, {v['planner']}: c = {v['c_us']:.2f} us x "
                  f"{v['expansions']:,.0f} expansions; search alone {v['search_ms']:.3f} ms, "
                  f"predicted {v['predicted_ms']:.3f} ms, measured {v['measured_ms']:.3f} ms "
                  f"({v['measured_ms'] / v['predicted_ms']:.3f}x)")
    summary(results)
    if args.out:
        args.out.mkdir(parents=True, exist_ok=True)
        stem = "break_even_cost_" + "_".join(str(k) for k in results)
        (args.out / f"{stem}.json").write_text(json.dumps(
            {str(k): v for k, v in results.items()}, indent=1))
        figure(results, args.out / f"{stem}.png")
        print(f"\nwrote {args.out / stem}.json and .png")


if __name__ == "__main__":
    main()
