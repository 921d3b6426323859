"""Load on the playground's ``POST /plan``: requests/s, latency, failures, memory.

Starts ``transpath serve`` in its own process on 127.0.0.1 (a free port), then runs
``--clients`` concurrent clients (threads, one HTTP connection each) that send
``--requests`` plan requests per grid size, bounded by ``--max-seconds`` per size.
Each request runs the page's default planners (A*, WA*+CF, FS+PPM, GBFS+PPM) on one
task. Prints requests/s, p50/p95/max latency and the failures, and the server's
resident memory (VmRSS) after a warm-up and then every 200 requests: flat memory
means no growth beyond noise. Exits 1 if any request failed.

    python benchmarks/web_load.py [--sizes 64 256] [--requests 1000] [--clients 8]
"""

from __future__ import annotations

import argparse
import os
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import httpx2 as httpx
import numpy as np

from transpath.search import astar
from transpath.web.service import grid_to_rows

PLANNERS = ["astar", "wastar-cf", "focal-ppm", "gbfs-ppm"]


def rss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    return float("nan")


def task_body(size: int, seed: int) -> dict:
    """A random grid (25% blocked) with a reachable far-apart task."""
    rng = np.random.default_rng(seed)
    while True:
        g = rng.random((size, size)) < 0.25
        s, t = (1, 1), (size - 2, size - 2)
        g[s] = g[t] = False
        if astar(g, s, t).found:
            return {"grid": grid_to_rows(g), "start": list(s), "goal": list(t),
                    "planners": PLANNERS}


def run_size(url: str, pid: int, size: int, n: int, clients: int, max_s: float) -> bool:
    bodies = [task_body(size, k) for k in range(8)]
    lat: list[float] = []
    fails: list[str] = []
    lock = threading.Lock()
    counter = iter(range(n))
    rss_marks: list[tuple[int, float]] = []
    t_end = time.perf_counter() + max_s

    def client() -> None:
        with httpx.Client(base_url=url, timeout=120.0) as c:
            while time.perf_counter() < t_end:
                with lock:
                    k = next(counter, None)
                if k is None:
                    return
                t0 = time.perf_counter()
                try:
                    r = c.post("/plan", json=bodies[k % len(bodies)])
                    ok = r.status_code == 200 and len(r.json()["results"]) == len(PLANNERS)
                    err = None if ok else f"{r.status_code} {r.text[:120]}"
                except Exception as e:  # noqa: BLE001 - a failed request is a result here
                    err = f"{type(e).__name__}: {e}"
                dt = time.perf_counter() - t0
                with lock:
                    lat.append(dt)
                    if err:
                        fails.append(err)
                    done = len(lat)
                    if done % 200 == 0:
                        rss_marks.append((done, rss_mb(pid)))

    # warm-up: networks loaded, kernels compiled, allocator settled
    with httpx.Client(base_url=url, timeout=300.0) as c:
        for b in bodies:
            c.post("/plan", json=b).raise_for_status()
    rss0 = rss_mb(pid)
    t0 = time.perf_counter()
    threads = [threading.Thread(target=client) for _ in range(clients)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    wall = time.perf_counter() - t0
    a = np.sort(np.asarray(lat)) * 1000.0
    done = len(a)
    print(f"\n{size} x {size}, {clients} clients, {done} requests in {wall:.1f} s"
          f"{' (stopped at --max-seconds)' if done < n else ''}")
    print(f"  requests/s {done / wall:.2f}   latency ms: p50 {np.percentile(a, 50):.0f}  "
          f"p95 {np.percentile(a, 95):.0f}  max {a[-1]:.0f}")
    print(f"  failed: {len(fails)}" + (f" (first: {fails[0]})" if fails else ""))
    marks = "  ".join(f"{k}: {m:.0f}" for k, m in rss_marks)
    print(f"  server RSS MB: after warm-up {rss0:.0f}; by requests done {marks}; "
          f"end {rss_mb(pid):.0f}")
    return not fails


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[64, 256])
    ap.add_argument("--requests", type=int, default=1000, help="requests per size")
    ap.add_argument("--clients", type=int, default=8)
    ap.add_argument("--max-seconds", type=float, default=300.0, help="time bound per size")
    ap.add_argument("--threads", type=int, default=2, help="the server's torch threads")
    args = ap.parse_args()

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    exe = Path(sys.executable).with_name("transpath")
    cmd = [str(exe), "serve", "--host", "127.0.0.1", "--port", str(port),
           "--threads", str(args.threads)]
    server = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    url = f"http://127.0.0.1:{port}"
    try:
        deadline = time.time() + 120
        while True:
            try:
                if httpx.get(url + "/health", timeout=2).status_code == 200:
                    break
            except httpx.HTTPError:
                pass
            if server.poll() is not None or time.time() > deadline:
                print("server did not start:", server.stderr.read() if server.stderr else "")
                return 1
            time.sleep(0.2)
        print(f"transpath serve on {url} (pid {server.pid}, {args.threads} torch threads), "
              f"planners per request: {', '.join(PLANNERS)}; machine: {os.cpu_count()} CPUs")
        ok = all([run_size(url, server.pid, size, args.requests, args.clients, args.max_seconds)
                  for size in args.sizes])
    finally:
        server.terminate()
        server.wait(10)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
