"""Ray's overhead on a dataset build: the local pool vs Ray with the same number of workers.

Runs the same ``transpath data build`` (the CLI, in fresh processes) alternately:

* ``local``: ``--workers W`` (the local process pool; one worker: in the process);
* ``ray-new``: ``--executor ray --workers W``: starts and stops a local Ray instance
  of W CPUs inside the command (what a one-off ``--executor ray`` costs);
* ``ray-up``: ``--executor ray --address ADDR`` on a W-CPU Ray instance started once
  before the timings (what a build costs on a cluster that is already up);
* ``ray-shared``: the same with ``--shared-out`` (workers write their chunk files to the
  output folder themselves, as on a cluster with a shared file system).

Prints each wall time, the median per mode and its ratio to ``local``, and checks that
every build wrote the same files (sha256). Timings from a loaded machine say so.

Usage: OMP_NUM_THREADS=1 python benchmarks/executor_overhead.py [--workers 1]
       [--base-maps 100] [--tasks-per-map 10] [--repeat 2] [--source procedural]
"""

from __future__ import annotations

import argparse
import hashlib
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HEAD = """
import sys, ray
ray.init(num_cpus=int(sys.argv[1]), include_dashboard=False, logging_level="WARNING")
print("ADDRESS", ray.get_runtime_context().gcs_address, flush=True)
sys.stdin.read()
ray.shutdown()
"""


def _files(folder: Path) -> str:
    h = hashlib.sha256()
    for f in sorted(folder.rglob("*")):
        if f.is_file():
            h.update(str(f.relative_to(folder)).encode() + f.read_bytes())
    return h.hexdigest()


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--base-maps", type=int, default=100)
    ap.add_argument("--tasks-per-map", type=int, default=10)
    ap.add_argument("--source", default="procedural")
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--modes", default="local,ray-new,ray-up")
    args = ap.parse_args()
    modes = args.modes.split(",")
    env = {**os.environ, "RAY_DISABLE_USAGE_STATS": "1"}
    tmp = Path(tempfile.mkdtemp(prefix="tp_exec_"))
    head = None
    address = None
    if "ray-up" in modes or "ray-shared" in modes:
        t = time.perf_counter()
        head = subprocess.Popen([sys.executable, "-c", HEAD, str(args.workers)],
                                stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
                                env=env, start_new_session=True)
        address = head.stdout.readline().split()[1]
        print(f"ray instance of {args.workers} CPU(s) up at {address} after "
              f"{time.perf_counter() - t:.1f} s", flush=True)
    base = [sys.executable, "-m", "transpath.cli", "data", "build", "--source", args.source,
            "--base-maps", str(args.base_maps), "--tasks-per-map", str(args.tasks_per_map),
            "--workers", str(args.workers), "--no-progress"]
    extra = {"local": [], "ray-new": ["--executor", "ray"],
             "ray-up": ["--executor", "ray", "--address", str(address)],
             "ray-shared": ["--executor", "ray", "--address", str(address), "--shared-out"]}
    times: dict[str, list[float]] = {m: [] for m in modes}
    digests = set()
    n_tasks = args.base_maps * 16 * args.tasks_per_map
    print(f"build: {args.source}, {args.base_maps} base maps, {n_tasks} tasks, "
          f"{args.workers} worker(s); {os.cpu_count()} CPUs, load average "
          f"{os.getloadavg()[0]:.1f}", flush=True)
    try:
        for r in range(args.repeat):
            order = modes if r % 2 == 0 else modes[::-1]
            for m in order:
                out = tmp / f"{m}-{r}"
                t = time.perf_counter()
                subprocess.run([*base, "--out", str(out), *extra[m]], env=env, check=True,
                               stdout=subprocess.DEVNULL)
                wall = time.perf_counter() - t
                times[m].append(wall)
                digests.add(_files(out))
                shutil.rmtree(out)
                print(f"  run {r + 1} {m:8s} {wall:7.1f} s  (load average "
                      f"{os.getloadavg()[0]:.1f})", flush=True)
    finally:
        if head is not None:
            head.stdin.close()
            head.wait(timeout=120)
        shutil.rmtree(tmp, ignore_errors=True)
    ref = statistics.median(times["local"]) if "local" in times else None
    for m in modes:
        med = statistics.median(times[m])
        ratio = f"  {med / ref:.3f}x local ({100 * (med / ref - 1):+.1f}%)" if ref else ""
        print(f"median {m:8s} {med:7.1f} s{ratio}")
    print("same files in every build: " + ("yes" if len(digests) == 1 else "NO"))
    if len(digests) != 1:
        sys.exit(1)


if __name__ == "__main__":
    main()
