"""Shared test fixtures.

``SHARED_DATA`` points at the read-only development data (``../shared/data``
relative to the project root, or ``$TRANSPATH_SHARED_DATA``). Tests that need
it call :func:`require_shared` and skip cleanly with a message when it is absent.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
SHARED_DATA = Path(os.environ.get("TRANSPATH_SHARED_DATA", ROOT.parent / "shared" / "data"))
# the product finds MovingAI maps by name only through $TRANSPATH_MOVINGAI_DIR or its own
# cache; the tests point it at the development data (never at a user's cache)
if (SHARED_DATA / "movingai" / "maps").is_dir() and not os.environ.get("TRANSPATH_MOVINGAI_DIR"):
    os.environ["TRANSPATH_MOVINGAI_DIR"] = str(SHARED_DATA / "movingai" / "maps")


def require_shared(*parts: str) -> Path:
    """Path under the shared data folder; skip the test if it does not exist."""
    p = SHARED_DATA.joinpath(*parts)
    if not p.exists():
        pytest.skip(f"shared data not found: {p} (set TRANSPATH_SHARED_DATA)")
    return p


def grid_graph(grid: np.ndarray, cc: bool):  # -> scipy.sparse.csr_matrix
    """Independent reference: the explicit 8-connected graph of ``grid`` (edges from
    ``transpath.grid.can_move`` under the rule ``cc``), as a scipy sparse matrix."""
    from scipy.sparse import csr_matrix

    from transpath.grid import MOVES, SQRT2, can_move

    h, w = grid.shape
    rows, cols, vals = [], [], []
    for r in range(h):
        for c in range(w):
            if grid[r, c]:
                continue
            for dr, dc in MOVES:
                b = (r + int(dr), c + int(dc))
                if can_move(grid, (r, c), b, cc):
                    rows.append(r * w + c)
                    cols.append(b[0] * w + b[1])
                    vals.append(SQRT2 if dr and dc else 1.0)
    return csr_matrix((vals, (rows, cols)), shape=(h * w, h * w))


def scipy_dist(grid: np.ndarray, source, cc: bool) -> np.ndarray:
    """Independent reference: scipy's Dijkstra from ``source`` on :func:`grid_graph`;
    (H, W) float64, inf where unreachable or blocked."""
    from scipy.sparse.csgraph import dijkstra

    h, w = grid.shape
    d = dijkstra(grid_graph(grid, cc), indices=source[0] * w + source[1])
    d[grid.reshape(-1)] = np.inf
    return d.reshape(h, w)


@pytest.fixture(scope="session")
def search_warm() -> None:
    """Compile (or load from numba's cache) every search kernel once per session."""
    from transpath.search import warmup

    warmup()


@pytest.fixture(scope="session")
def tiny_data(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A tiny procedural TMP dataset (20 base maps, 2 tasks per map), built once per session
    for the training tests (test_evaluate.py has its own, smaller one)."""
    from transpath.data.build import BuildConfig, build_dataset

    out = tmp_path_factory.mktemp("data") / "tiny"
    build_dataset(out, BuildConfig(source="procedural", base_maps=20, tasks_per_map=2, seed=3),
                  progress=False)
    return out


# -----------------------------------------------------------------------------
# Kernels that only tests use take minutes to compile on a cold numba cache (a fresh clone:
# CI): the benchmarks' guided-JPS kernels (tests/test_guided_jps.py, ~2 minutes) and the
# generic search kernel with its modes at run time (tests/test_search.py, ~15 s). The suite
# runs on one core most of the time, so when those tests are selected a background process
# compiles the kernels into their caches on the other core from the start of the run, and
# the tests wait for it (fixture ``background_kernels``). Nothing depends on it but time: if
# it failed, the tests would compile the kernels themselves.
BACKGROUND_COMPILE = """
import sys
import numpy as np
from transpath.search import _kernels as K
if "search" in sys.argv[2:]:  # the generic kernel, with test_search.py's argument types
    h, w = 4, 4
    hw = h * w
    moves = np.empty(hw, np.uint8)
    K.legal_moves(np.zeros(hw, bool), h, w, True, moves)
    K.best_first(moves, h, w, 0, hw - 1, K.Q_ASTAR, K.H_OCTILE, 1.0, 1.0, np.zeros(1),
                 np.zeros(1), 1e-3, True, np.empty(hw), np.empty(hw), np.empty(hw, np.int64),
                 np.empty(hw, np.int64), np.zeros(hw + 1, np.uint32), np.zeros(0, np.bool_),
                 np.empty(hw, np.int64), np.empty((K.heap_capacity(hw), 3), np.uint64),
                 np.empty((1, 3), np.uint64), np.empty((1, 4), np.uint64))
if "guided_jps" in sys.argv[2:]:
    sys.path.insert(0, sys.argv[1])
    from guided_jps_lib import GUIDED, guided_jps_batch
    grid = np.zeros((4, 4), bool)
    for alg in GUIDED:
        guided_jps_batch(alg, [grid], np.array([(0, 0)]), np.array([(3, 3)]),
                         None if alg == "jps" else [np.ones((4, 4))])
"""
#: test file -> what the background process compiles for it
BACKGROUND_FOR = {"test_guided_jps.py": "guided_jps", "test_search.py": "search"}
_background: subprocess.Popen | None = None


def pytest_collection_finish(session: pytest.Session) -> None:
    global _background
    wanted = sorted({BACKGROUND_FOR[item.path.name] for item in session.items
                     if item.path.name in BACKGROUND_FOR})
    if wanted:
        env = {**os.environ, "NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
        _background = subprocess.Popen(
            [sys.executable, "-c", BACKGROUND_COMPILE, str(ROOT / "benchmarks"), *wanted],
            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def pytest_sessionfinish(session: pytest.Session, exitstatus: int) -> None:
    if _background is not None and _background.poll() is None:
        _background.kill()
        _background.wait()


@pytest.fixture(scope="session")
def background_kernels() -> None:
    """Wait (at most 10 minutes) for the background compile of the test-only kernels."""
    if _background is not None:
        try:
            _background.wait(timeout=600)
        except subprocess.TimeoutExpired:
            _background.kill()
            _background.wait()
