"""``import transpath``: the front door names resolve (lazily) and plan a path."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import transpath


def test_every_exported_name_is_its_home_module_object() -> None:
    from importlib import import_module

    for name in transpath.__all__:
        home = transpath._LAZY.get(name)
        if home is not None:  # the lazy names: the very object of the module named
            assert getattr(transpath, name) is getattr(import_module(home), name), name
    assert sorted(dir(transpath)) == sorted(transpath.__all__)
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        transpath.nope  # noqa: B018


def test_plan_in_one_line_matches_the_search_engine() -> None:
    grid = transpath.read_map(transpath.example_map())
    task = transpath.read_scen(transpath.example_scen())[3]
    r = transpath.plan(grid, task.start, task.goal, corner_cutting=False)
    ref = transpath.astar(grid, task.start, task.goal, corner_cutting=False)
    assert isinstance(r, transpath.PlanResult) and isinstance(ref, transpath.SearchResult)
    assert r.cost == pytest.approx(ref.cost) and r.expansions == ref.expansions
    assert task.matches(r.cost)
    learned = transpath.plan(grid, task.start, task.goal, planner="gbfs-ppm",
                             corner_cutting=False)
    assert learned.found and learned.cost >= ref.cost - 1e-9 and learned.predicted is not None
    assert transpath.plan(np.zeros((4, 4), bool), (0, 0), (3, 3)).cost == pytest.approx(
        3 * np.sqrt(2))


def test_import_stays_light() -> None:
    code = "import sys, transpath; print(int('torch' in sys.modules), int('numba' in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["0", "0"]
