"""Shared test fixtures.

``SHARED_DATA`` points at the read-only development data (``../shared/data``
relative to the project root, or ``$TRANSPATH_SHARED_DATA``). Tests that need
it call :func:`require_shared` and skip cleanly with a message when it is absent.
"""

from __future__ import annotations

import os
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
