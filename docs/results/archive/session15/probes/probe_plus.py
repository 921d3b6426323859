"""Issue 26, D1/D2/D4: the refactored kernels against the old ones (copies of _jps.py and
_kernels.py before the change, in this folder), side by side in one process: identical
outputs, then CPU time per call (median of rotating reps)."""
import gc
import importlib.util
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from transpath.io.movingai import read_map, read_scen  # noqa: E402
from transpath.search import _jps as NJ  # noqa: E402
from transpath.search import _kernels as NK  # noqa: E402

spec = importlib.util.spec_from_file_location("old_kernels", Path(__file__).parent / "old_kernels.py")
OK = importlib.util.module_from_spec(spec)
spec.loader.exec_module(OK)
import old_jps as OJ  # noqa: E402

SHARED = Path("/work/shared/data/movingai")
rng = np.random.default_rng(0)


def cpu(fns, reps):
    t = {k: [] for k in fns}
    for r in range(reps):
        for k in (list(fns) if r % 2 == 0 else list(fns)[::-1]):
            gc.collect()
            gc.disable()
            t0 = time.process_time()
            fns[k]()
            t[k].append(time.process_time() - t0)
            gc.enable()
    return {k: statistics.median(v) for k, v in t.items()}


# ---- D1/D4: JPS and JPS+ batches on MovingAI maps, both rules
for name in ("Berlin_1_256", "Paris_1_256", "AR0011SR", "BigGameHunters", "brc202d",
             "maze512-8-0"):
    grid = read_map(SHARED / "maps" / f"{name}.map")
    H, W = grid.shape
    rows_ = read_scen(SHARED / "scen" / f"{name}.map.scen")
    top = rows_[-40:]
    st = np.array([r.start[0] * W + r.start[1] for r in top], np.int64)
    go = np.array([r.goal[0] * W + r.goal[1] for r in top], np.int64)
    n = st.shape[0]
    flat = grid.ravel()[None]
    gi = np.zeros(n, np.int64)
    P = (H + 2) * (W + 2)
    nw = NJ.line_words(H, W)
    for cc in (False, True):
        def bufs():
            return (np.empty(P), np.empty(P, np.int64), np.empty(P, np.int64),
                    np.zeros(P + 1, np.int64), np.empty(P, np.int64),
                    np.empty((NK.heap_capacity(P), 3), np.uint64))

        bn, bo = bufs(), bufs()
        enc_n = (np.empty((1, P), np.uint8), np.empty((1, H + 2, nw), np.uint64),
                 np.empty((1, W + 2, nw), np.uint64))
        enc_o = tuple(x.copy() for x in enc_n)

        def jn():
            return NJ.jps_batch(flat, gi, H, W, st, go, cc, False, *bn[:5], bn[4], bn[5], *enc_n) \
                if False else NJ.jps_batch(flat, gi, H, W, st, go, cc, False, bn[0], bn[1], bn[2],
                                           bn[3], bn[4], bn[5], *enc_n)

        def jo():
            return OJ.jps_batch(flat, gi, H, W, st, go, cc, False, bo[0], bo[1], bo[2], bo[3],
                                bo[4], bo[5], *enc_o)

        rn, ro = jn(), jo()
        for x, y in zip(rn, ro):
            assert np.array_equal(x, y), name
        pg = np.empty((1, P), np.uint8)
        NJ.pad_grid(grid.ravel(), H, W, pg[0])
        dist = np.empty((1, P, 8), np.int32)
        NJ.jump_table(pg[0], H, W, cc, dist[0])

        def pn():
            return NJ.jps_plus_batch(pg, dist, gi, H, W, st, go, cc, False, bn[0], bn[1], bn[2],
                                     bn[3], bn[4], bn[5])

        def po():
            return OJ.jps_plus_batch(pg, dist, gi, H, W, st, go, cc, False, bo[0], bo[1], bo[2],
                                     bo[3], bo[4], bo[5])

        rn, ro = pn(), po()
        for x, y in zip(rn, ro):
            assert np.array_equal(x, y), name
        t = cpu({"jps old": jo, "jps new": jn, "jps+ old": po, "jps+ new": pn}, 25)
        print(f"{name} cc={cc} {n} tasks (identical): JPS old {t['jps old'] * 1e3:.2f} ms new "
              f"{t['jps new'] * 1e3:.2f} ms new/old {t['jps new'] / t['jps old']:.3f} | JPS+ old "
              f"{t['jps+ old'] * 1e3:.2f} new {t['jps+ new'] * 1e3:.2f} new/old "
              f"{t['jps+ new'] / t['jps+ old']:.3f}", flush=True)
