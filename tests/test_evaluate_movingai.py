"""transpath evaluate-movingai: learned planners on MovingAI maps at native size."""

import json
import shutil
import subprocess
import sys

import numpy as np
import pytest

from conftest import require_shared
from transpath.errors import TranspathError
from transpath.evaluate.movingai import map_class, run_evaluation_movingai, scen_tasks


def test_map_classes():
    assert map_class("Berlin_1_256") == "city"
    assert map_class("maps/Paris_1_256.map") == "city"
    assert map_class("maze512-32-0") == "maze"
    assert map_class("random512-25-0") == "random"
    assert map_class("8room_000") == "room"
    assert [map_class(m) for m in ("brc202d", "AR0011SR", "BigGameHunters", "arena")] == \
        ["game"] * 4


def _arena(tmp_path):
    src = require_shared("movingai", "maps", "arena.map")
    scen = require_shared("movingai", "scen", "arena.map.scen")
    (tmp_path / "maps").mkdir()
    (tmp_path / "scen").mkdir()
    shutil.copy(src, tmp_path / "maps" / "arena.map")
    shutil.copy(scen, tmp_path / "scen" / "arena.map.scen")
    return tmp_path / "maps" / "arena.map", tmp_path / "scen" / "arena.map.scen"


def test_scen_tasks_pick_the_longest_buckets(tmp_path):
    m, s = _arena(tmp_path)
    tasks = scen_tasks(m, s, buckets=2, per_bucket=3)
    assert [t.bucket for t in tasks] == [14, 14, 14, 15, 15, 15]
    assert all(t.hardness >= 1.0 - 1e-3 and not t.grid[t.start] and not t.grid[t.goal] for t in tasks)
    assert len(scen_tasks(m, s, buckets=0, per_bucket=1)) == 16  # buckets 0..15


def test_scen_tasks_keep_only_hard_enough_tasks(tmp_path):
    m, s = _arena(tmp_path)
    every = scen_tasks(m, s, buckets=0, per_bucket=None)
    hard = scen_tasks(m, s, buckets=0, per_bucket=None, min_hardness=1.05)
    assert 0 < len(hard) < len(every)
    assert all(t.hardness >= 1.05 for t in hard)
    assert sum(t.hardness >= 1.05 for t in every) == len(hard)
    # per_bucket counts the tasks kept, in file order
    two = scen_tasks(m, s, buckets=0, per_bucket=2, min_hardness=1.05)
    for b in {t.bucket for t in two}:
        assert [t.entry for t in two if t.bucket == b] == \
            [t.entry for t in hard if t.bucket == b][:2]


def test_report_and_astar_check(tmp_path):
    m, s = _arena(tmp_path)
    # arena's longest buckets are straight lines (hardness 1): left out by default
    with pytest.raises(TranspathError, match="no task has hardness >= 1.05"):
        run_evaluation_movingai(tmp_path / "out0", [str(m)], buckets=1, progress=False)
    ev, files = run_evaluation_movingai(tmp_path / "out", [str(m)], buckets=1, per_bucket=4,
                                        min_hardness=1.0, progress=False)
    assert ev.n == 4 and set(ev.labels) == {"astar", "jps", "focal-ppm", "gbfs-ppm"}
    np.testing.assert_allclose(ev.cost["jps"], ev.astar_cost, rtol=0, atol=1e-9)
    table = files["table.md"].read_text()
    for part in ("## Overall", "## class game", "## arena", "## arena bucket 15",
                 "## End to end", "Total / A*"):
        assert part in table
    summary = json.loads(files["summary.json"].read_text())
    assert summary["arena bucket 15"]["astar"]["n"] == 4
    meta = json.loads(files["meta.json"].read_text())
    assert meta["min_hardness"] == 1.0 and meta["left_out"] == []
    assert set(meta["pyramid"]) == {"focal-ppm", "gbfs-ppm"}
    assert meta["pyramid"]["gbfs-ppm"]["tube"] == 0.45
    # a .scen whose optimal lengths disagree with A* stops the run in one line
    lines = s.read_text().splitlines()
    bad = [lines[0]] + [ln.rsplit("\t", 1)[0] + "\t1.0" for ln in lines[1:]]
    (tmp_path / "bad.scen").write_text("\n".join(bad) + "\n")
    with pytest.raises(TranspathError, match="differs from the file's optimal length"):
        run_evaluation_movingai(tmp_path / "out2", [str(m)], scens=[tmp_path / "bad.scen"],
                                buckets=1, per_bucket=1, min_hardness=1.0, planners=["astar"],
                                progress=False)


def test_cli_errors_are_one_line(tmp_path):
    r = subprocess.run([sys.executable, "-m", "transpath.cli", "evaluate-movingai", "--maps",
                        "Nowhere", "--out", str(tmp_path / "o")], capture_output=True, text=True)
    assert r.returncode == 2 and r.stderr.startswith("error:") and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
