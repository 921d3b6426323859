"""CPU inference engines for the shipped PPM network, side by side in one run.

Engines: torch eager fp32, torch eager bf16 autocast + channels_last (what planners use
on a CPU by default), torch.compile (bf16), ONNX Runtime (fp32, the exported model of
``transpath export --format onnx``), OpenVINO (the same ONNX file; fp32 and bf16
inference precision, bf16 running on AMX where the CPU has it). Optional engines that
are not installed are reported as such.

Cases: batch 1 and batch 64 at 64x64 (the planners' tiles), and one 512x512 map through
the network at native size. Prints maps/s per engine and case, the ratio to torch eager
fp32 and the largest absolute PPM difference to it (inputs: random maps, 30% blocked,
with a random start and goal).

    python benchmarks/inference_engines.py --threads 2 [--repeats 20]
"""

from __future__ import annotations

import argparse
import contextlib
import os
import statistics
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch

from transpath.nn.model import make_input
from transpath.planning.network import load_planner_model


def inputs(b: int, size: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    g = rng.random((b, size, size)) < 0.3
    s = rng.integers(0, size, (b, 2))
    t = rng.integers(0, size, (b, 2))
    g[np.arange(b), s[:, 0], s[:, 1]] = False
    g[np.arange(b), t[:, 0], t[:, 1]] = False
    return make_input(g, s, t, "ppm").numpy()


def timed(fn: Callable[[np.ndarray], np.ndarray], x: np.ndarray, repeats: int
          ) -> tuple[float, np.ndarray]:
    y = fn(x)  # warm-up (allocations, kernel selection, compilation)
    fn(x)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        y = fn(x)
        times.append(time.perf_counter() - t0)
    return statistics.median(times), y


def torch_engine(model: torch.nn.Module, bf16: bool, channels_last: bool,
                 compiled: bool = False) -> Callable[[np.ndarray], np.ndarray]:
    m = model
    if channels_last:
        m = m.to(memory_format=torch.channels_last)
    if compiled:
        m = torch.compile(m, dynamic=False)

    def run(x: np.ndarray) -> np.ndarray:
        t = torch.from_numpy(x)
        if channels_last:
            t = t.contiguous(memory_format=torch.channels_last)
        ctx = torch.autocast("cpu", dtype=torch.bfloat16) if bf16 else contextlib.nullcontext()
        with torch.no_grad(), ctx:
            return m(t).float().numpy()

    return run


def onnx_engine(path: Path, threads: int) -> Callable[[np.ndarray], np.ndarray]:
    import onnxruntime as ort

    opts = ort.SessionOptions()
    opts.intra_op_num_threads = threads
    opts.inter_op_num_threads = 1
    sess = ort.InferenceSession(str(path), opts, providers=["CPUExecutionProvider"])
    return lambda x: sess.run(None, {"x": x})[0]


def openvino_engine(path: Path, threads: int, precision: str
                    ) -> Callable[[np.ndarray], np.ndarray]:
    import openvino as ov

    core = ov.Core()
    model = core.read_model(str(path))
    cache: dict[tuple[int, ...], object] = {}

    def run(x: np.ndarray) -> np.ndarray:
        # one compiled model per input shape (static shapes are OpenVINO's fast path)
        if x.shape not in cache:
            m = model.clone()
            m.reshape({m.inputs[0]: list(x.shape)})
            cache[x.shape] = core.compile_model(m, "CPU", {
                "INFERENCE_NUM_THREADS": threads, "INFERENCE_PRECISION_HINT": precision,
                "PERFORMANCE_HINT": "LATENCY"})
        return cache[x.shape]([x])[0]  # type: ignore[operator]

    return run


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--repeats", type=int, default=20)
    ap.add_argument("--no-compile", action="store_true", help="skip torch.compile")
    ap.add_argument("--only", default=None,
                    help="comma-separated engine names to run (default: all), e.g. "
                         "'torch eager fp32,onnxruntime fp32'")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    from transpath.nn.onnx import export_onnx

    model, _, source = load_planner_model("ppm", None)
    model = model.float().eval()
    tmp = Path(tempfile.mkdtemp())
    onnx_path = tmp / "ppm.onnx"
    t0 = time.perf_counter()
    export_onnx(model, onnx_path)
    print(f"weights: {source}; ONNX export {time.perf_counter() - t0:.1f} s; torch "
          f"{torch.__version__}, {args.threads} thread(s), {os.cpu_count()} CPUs")
    engines: dict[str, Callable[[], Callable[[np.ndarray], np.ndarray]]] = {
        "torch eager fp32": lambda: torch_engine(model, False, False),
        "torch eager bf16 + channels_last": lambda: torch_engine(model, True, True),
        "torch.compile bf16 + channels_last": lambda: torch_engine(model, True, True, True),
        "onnxruntime fp32": lambda: onnx_engine(onnx_path, args.threads),
        "openvino fp32": lambda: openvino_engine(onnx_path, args.threads, "f32"),
        "openvino bf16": lambda: openvino_engine(onnx_path, args.threads, "bf16"),
    }
    if args.no_compile:
        engines.pop("torch.compile bf16 + channels_last")
    if args.only:
        keep = [x.strip() for x in args.only.split(",")]
        unknown = [k for k in keep if k not in engines]
        if unknown or "torch eager fp32" not in keep:
            raise SystemExit(f"--only: expected engine names including 'torch eager fp32' "
                             f"(the reference), from {', '.join(engines)}")
        engines = {k: v for k, v in engines.items() if k in keep}
    cases = {"64x64 batch 1": inputs(1, 64, 0), "64x64 batch 64": inputs(64, 64, 1),
             "512x512 batch 1": inputs(1, 512, 2)}
    reference: dict[str, tuple[float, np.ndarray]] = {}
    rows = []
    for name, make in engines.items():
        try:
            fn = make()
        except ImportError as e:
            print(f"{name}: not installed ({e})")
            continue
        for case, x in cases.items():
            reps = max(3, args.repeats // (8 if "512" in case else 1))
            sec, y = timed(fn, x, reps)
            if name == "torch eager fp32":
                reference[case] = (sec, y)
            ref_s, ref_y = reference[case]
            rows.append((name, case, x.shape[0] / sec, ref_s / sec,
                         float(np.abs(y - ref_y).max())))
            print(f"{name:36s} {case:16s} {x.shape[0] / sec:9.1f} maps/s  x{ref_s / sec:5.2f}  "
                  f"max |dPPM| {rows[-1][4]:.1e}", flush=True)
    print("\n| engine | case | maps/s | vs eager fp32 | max abs PPM diff |")
    print("|---|---|---:|---:|---:|")
    for name, case, mps, ratio, diff in rows:
        print(f"| {name} | {case} | {mps:.1f} | {ratio:.2f}x | {diff:.1e} |")


if __name__ == "__main__":
    main()
