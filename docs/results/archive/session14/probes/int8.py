"""Probe (session 14): post-training int8 of the shipped ppm on ONNX Runtime (static QDQ,
per-channel weights, MinMax calibration on procedural maps), speed and planning quality.

Speed: maps/s at 64x64, batch 64, 1 thread: torch fp32, ORT fp32, ORT int8 (convs only;
every op). Quality: GBFS+PPM and FS+PPM expansions / cost vs A* (% per-task mean, safeguard
on) on the generalisation suite's 64x64 tasks (families + MovingAI classes), same tasks for
every engine.

    OMP_NUM_THREADS=1 python docs/results/archive/session14/probes/int8.py
"""
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

torch.set_num_threads(1)
import onnxruntime as ort  # noqa: E402
from onnxruntime.quantization import (CalibrationDataReader, CalibrationMethod,  # noqa: E402
                                      QuantFormat, QuantType, quantize_static)

import transpath.nn.engines as E  # noqa: E402
from transpath.data.families import FAMILIES, TRAIN_FAMILIES, family_map  # noqa: E402
from transpath.evaluate.suite import suite_task_sets  # noqa: E402
from transpath.nn.model import make_input  # noqa: E402
from transpath.planning.network import load_planner_model  # noqa: E402
from transpath.planning.planners import Planner  # noqa: E402
from transpath.search import search_batch  # noqa: E402

TMP = Path(tempfile.mkdtemp())


def calib_inputs(n_batches=8, b=16, size=64, seed=1234):
    """Network inputs on the training families' maps (split 'train': never a benchmark map)
    with a random free start and goal."""
    rng = np.random.default_rng(seed)
    fams = TRAIN_FAMILIES
    out = []
    for i in range(n_batches):
        grids, s, t = [], [], []
        for j in range(b):
            g = family_map(fams[(i * b + j) % len(fams)], size, seed, i * b + j, split="train")
            free = np.argwhere(~g)
            a, c = free[rng.integers(len(free), size=2)]
            grids.append(g), s.append(a), t.append(c)
        out.append(make_input(np.stack(grids), np.array(s), np.array(t), "ppm").numpy())
    return out


class Reader(CalibrationDataReader):
    def __init__(self, xs):
        self.it = iter([{"x": x} for x in xs])

    def get_next(self):
        return next(self.it, None)


def quantised(model, ops):
    fp = TMP / "fp.onnx"
    fp.write_bytes(E._onnx_bytes(model))
    out = TMP / f"q_{'all' if ops is None else '_'.join(ops)}.onnx"
    kw = dict(quant_format=QuantFormat.QDQ, per_channel=True, activation_type=QuantType.QUInt8,
              weight_type=QuantType.QInt8, calibrate_method=CalibrationMethod.MinMax)
    if ops:
        kw["op_types_to_quantize"] = ops
    t0 = time.perf_counter()
    quantize_static(str(fp), str(out), Reader(calib_inputs()), **kw)
    print(f"quantised ({ops or 'all ops'}) in {time.perf_counter() - t0:.1f} s", flush=True)
    return out


def session(path):
    o = ort.SessionOptions()
    o.intra_op_num_threads = 1
    o.inter_op_num_threads = 1
    s = ort.InferenceSession(str(path), o, providers=["CPUExecutionProvider"])
    return lambda x: s.run(None, {"x": np.ascontiguousarray(x, np.float32)})[0]


def speed(fn, x, repeats=7):
    fn(x)
    fn(x)
    ts = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn(x)
        ts.append(time.perf_counter() - t0)
    return x.shape[0] / statistics.median(ts)


model = load_planner_model("ppm")[0].eval()
variants = {"ort-int8-conv": quantised(model, ["Conv"]), "ort-int8-all": quantised(model, None)}
x = calib_inputs(1, 64, seed=7)[0]


def torch_fn(a):
    with torch.no_grad():
        return model(torch.from_numpy(a)).numpy()


ref = torch_fn(x)
rates = {"torch-fp32": speed(torch_fn, x)}
ort_fp = session(TMP / "fp.onnx")
rates["ort-fp32"] = speed(ort_fp, x)
for k, p in variants.items():
    rates[k] = speed(session(p), x)
for k, r in rates.items():
    print(f"speed {k:14s} {r:7.1f} maps/s  {r / rates['torch-fp32']:.2f}x torch fp32  "
          f"{r / rates['ort-fp32']:.2f}x ORT fp32", flush=True)
for k, p in variants.items():
    y = session(p)(x)
    print(f"ppm diff {k}: max {abs(y - ref).max():.3f} mean {abs(y - ref).mean():.4f}")

# quality on the suite's 64x64 tasks
sets = suite_task_sets(families=sorted(FAMILIES), movingai=["city", "maze", "game", "random",
                       "room"], sizes=[64], maps_per_family=4, tasks_per_map=6,
                       movingai_tasks_per_class=24, seed=0, corner_cutting=True,
                       log=lambda m: print(m, file=sys.stderr))
engines = {"ort-fp32": None, **variants}
real_make_runner = E.make_runner
rows = {}
for name, path in engines.items():
    E.make_runner = (real_make_runner if path is None else
                     (lambda model, engine, precision="fp32", threads=None, _p=path: session(_p)))
    for pname in ("gbfs-ppm", "focal-ppm"):
        pl = Planner.from_pretrained(pname, engine="onnxruntime", precision="fp32")
        agg = []
        for kind, label, tasks in sets:
            grids = np.stack([t.grid for t in tasks])
            s = np.array([t.start for t in tasks])
            g = np.array([t.goal for t in tasks])
            ref_a = search_batch("astar", grids, s, g)
            res = pl.plan_batch(grids, s, g)
            e = [r.expansions / a.expansions for r, a in zip(res, ref_a, strict=True)]
            c = [r.cost / a.cost for r, a in zip(res, ref_a, strict=True)]
            agg += list(zip(e, c, [label] * len(e), strict=True))
            rows.setdefault((pname, label), {})[name] = (100 * np.mean(e), 100 * np.mean(c))
        e_all = 100 * np.mean([a[0] for a in agg])
        c_all = 100 * np.mean([a[1] for a in agg])
        rows.setdefault((pname, "ALL"), {})[name] = (e_all, c_all)
        print(f"{pname} {name}: {e_all:.2f}% expansions, {c_all:.2f}% cost, n={len(agg)}",
              flush=True)
E.make_runner = real_make_runner
for (pname, label), d in rows.items():
    print(pname, label, "  ".join(f"{k} {e:.1f}/{c:.2f}" for k, (e, c) in d.items()))
