"""A* (corner_cutting=False) against the optimal lengths of the MovingAI benchmark,
and Jump Point Search against A* on the same lines.

The shared data holds 15 maps with 40,384 scenario lines in buckets of 10 (about
2.3 billion A* expansions in all, 15-30 minutes on one core; the three 512x512
mazes are 85% of it). By default each map is checked on at most ~60 buckets
spread over its whole length range (every ``ceil(buckets / 60)``-th bucket and
the last; all buckets of 2 of the 15 maps), one line per bucket (the one at
position ``bucket % 10``): 753 lines (CI then checks every line). Set ``TRANSPATH_MOVINGAI_FULL=1`` to
check every line of every map.

JPS must give A*'s cost on every checked line (to 1e-9), without corner cutting (the
scen rule) on every checked line and with corner cutting on the sampled lines (A* with
corner cutting on all 40,384 lines would double the full check's time).
"""

from __future__ import annotations

import os

import numpy as np
import pytest

from conftest import require_shared
from transpath.io.movingai import read_map, read_scen
from transpath.search import search_batch

FULL = os.environ.get("TRANSPATH_MOVINGAI_FULL") == "1"
MAX_BUCKETS = 60


def _scen_files() -> list[str]:
    root = require_shared("movingai")
    files = sorted(p.name for p in (root / "scen").glob("*.map.scen"))
    if not files:
        pytest.skip(f"no .map.scen files under {root / 'scen'}")
    return files


def _sample(entries: list) -> list:
    """The sampled lines: one per kept bucket, rotating its position (module docstring)."""
    buckets = sorted({e.bucket for e in entries})
    keep = set(buckets[::-(-len(buckets) // MAX_BUCKETS)]) | {buckets[-1]}
    seen: dict[int, int] = {}
    picked = []
    for e in entries:
        k = seen.get(e.bucket, 0)
        seen[e.bucket] = k + 1
        if e.bucket in keep and k == e.bucket % 10:
            picked.append(e)
    return picked


def _mismatches(a: list, b: list) -> list:
    return [(i, x.cost, y.cost) for i, (x, y) in enumerate(zip(a, b, strict=True))
            if x.found != y.found or not abs(x.cost - y.cost) <= 1e-9]


@pytest.mark.usefixtures("search_warm")
def test_astar_matches_movingai_optimal_lengths():
    """A* equals the scen optimum, JPS equals A* (both rules; see the module docstring)."""
    root = require_shared("movingai")
    checked = 0
    for name in _scen_files():
        entries = read_scen(root / "scen" / name)
        grid = read_map(root / "maps" / os.path.basename(entries[0].map))
        sample = _sample(entries)
        if not FULL:
            entries = sample
        starts = np.array([e.start for e in entries])
        goals = np.array([e.goal for e in entries])
        results = search_batch("astar", grid, starts, goals, corner_cutting=False)
        bad = [(i, e.optimal_length, r.cost) for i, (e, r) in
               enumerate(zip(entries, results, strict=True)) if not e.matches(r.cost)]
        assert not bad, f"{name}: {len(bad)} mismatches (index, optimal, ours): {bad[:5]}"
        bad = _mismatches(results, search_batch("jps", grid, starts, goals,
                                                corner_cutting=False))
        assert not bad, f"{name}: JPS differs from A* (index, A*, JPS): {bad[:5]}"
        s2 = np.array([e.start for e in sample])
        g2 = np.array([e.goal for e in sample])
        bad = _mismatches(search_batch("astar", grid, s2, g2, corner_cutting=True),
                          search_batch("jps", grid, s2, g2, corner_cutting=True))
        assert not bad, f"{name}: JPS differs from A* with corner cutting: {bad[:5]}"
        checked += len(entries)
    assert checked > 0
