"""Where numba caches the search kernels, and the one-line notice on a cold compile."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

import transpath
from transpath.search import _jit

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = Path(transpath.__file__).resolve().parent

# compiles (or loads) one tiny kernel only, then runs the batch of one algorithm
_SNIPPET = """
import sys
from transpath.search import _kernels as K
assert K.heap_capacity(10) == 28
print(K.heap_capacity.stats.cache_hits and 'hit' or 'miss')
"""


def _env(cache: Path) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env.update(TRANSPATH_CACHE=str(cache), PYTHONPATH=str(ROOT / "src"),
               OMP_NUM_THREADS="1", NUMBA_NUM_THREADS="1")
    return env


def test_cache_dir_is_a_user_folder_outside_the_package(monkeypatch, tmp_path):
    monkeypatch.setattr(_jit.config, "CACHE_DIR", "")
    monkeypatch.delenv("TRANSPATH_CACHE", raising=False)
    monkeypatch.delenv("XDG_CACHE_HOME", raising=False)
    d = _jit.cache_dir()
    assert d == Path.home() / ".cache" / "transpath" / "numba"
    assert PACKAGE not in d.parents and d != PACKAGE
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert _jit.cache_dir() == tmp_path / "xdg" / "transpath" / "numba"
    monkeypatch.setenv("TRANSPATH_CACHE", str(tmp_path / "tc"))
    assert _jit.cache_dir() == tmp_path / "tc" / "numba"
    # numba's own setting wins
    monkeypatch.setattr(_jit.config, "CACHE_DIR", str(tmp_path / "nb"))
    assert _jit.cache_dir() == tmp_path / "nb"


def test_the_kernels_use_the_transpath_locator():
    from transpath.search import _kernels as K

    assert _jit.LOCATOR_INSTALLED
    impl = K.best_first_for(K.Q_ASTAR, K.H_OCTILE)._cache._impl
    path = Path(impl.locator.get_cache_path())
    if not _jit.config.CACHE_DIR:
        assert type(impl.locator).__module__ == _jit.__name__
        assert _jit.cache_dir() in path.parents
    assert PACKAGE not in path.parents


def test_a_cold_compile_prints_one_line_and_a_warm_run_none(tmp_path):
    """A fresh process with an empty cache folder compiles, says so once on stderr and
    writes the cache there (not into the package); the next process loads it silently."""
    cache = tmp_path / "cache"
    runs = [subprocess.run([sys.executable, "-c", _SNIPPET], capture_output=True, text=True,
                           env=_env(cache), timeout=300) for _ in range(2)]
    for r in runs:
        assert r.returncode == 0, r.stderr[-2000:]
    first, second = runs
    assert first.stdout.strip() == "miss" and second.stdout.strip() == "hit"
    lines = [ln for ln in first.stderr.splitlines() if ln.startswith("transpath:")]
    assert lines == [_jit.notice_line().replace(str(_jit.cache_dir()), str(cache / "numba"))]
    assert "compiling search kernels" in lines[0]
    assert "transpath:" not in second.stderr
    assert any((cache / "numba").rglob("*.nbi"))


@pytest.mark.usefixtures("search_warm")  # the cache holds every kernel: loads are quick
@pytest.mark.parametrize("name", ["gbfs", "astar"])
def test_one_algorithm_compiles_only_its_own_kernels(name):
    """search_batch of one algorithm touches its own batch kernel only: in a fresh process
    no other variant gets a signature (compiled or loaded from the cache)."""
    code = f"""
import numpy as np
from transpath.search import _kernels as K, search_batch
g = np.zeros((4, 4), bool)
search_batch({name!r}, g[None], np.array([[0, 0]]), np.array([[3, 3]]),
             None if {name!r} == 'astar' else np.ones((1, 4, 4)))
used = sorted(k for k, b in K._BATCHES.items() if b.signatures)
var = sorted(k for k, v in K._SPECIALIZED.items() if v.signatures)
print(used, var, bool(K.best_first.signatures), bool(K.best_first_batch.signatures),
      bool(K.theta_star.signatures), bool(K.dijkstra_into.signatures))
"""
    env = {k: v for k, v in os.environ.items()}
    env.update(PYTHONPATH=str(ROOT / "src"), OMP_NUM_THREADS="1", NUMBA_NUM_THREADS="1")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                       timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    from transpath.search import _kernels as K

    pair = {"gbfs": (K.Q_GBFS, K.H_OCTILE), "astar": (K.Q_ASTAR, K.H_OCTILE)}[name]
    used, var = r.stdout.split("] ", 2)[:2]
    # its batch kernel; its single-call variant at most (a batch loaded from the cache
    # links the variant's code without loading the variant's dispatcher)
    assert used == f"[{pair}" and var in (f"[{pair}", "[")
    assert r.stdout.strip().endswith("False False False False")


def test_no_kernel_closes_over_another_kernel():
    """numba keys a cached function on its closure's pickled contents, and a dispatcher
    pickles with a per-process id: a kernel closing over one would miss its cache in every
    new process (as the batch kernels did until session 14). Factories bind such names as
    globals (``_jit.bind_globals``)."""
    from numba.core.dispatcher import Dispatcher

    from transpath.search import _jps, _kernels

    kernels = [v for mod in (_kernels, _jps) for x in vars(mod).values()
               for v in (x.values() if isinstance(x, dict) else [x])
               if isinstance(v, Dispatcher)]
    assert len(kernels) > 20
    for k in kernels:
        for cell in k.py_func.__closure__ or ():
            assert isinstance(cell.cell_contents, (bool, int, float, str)), \
                (k.py_func.__qualname__, type(cell.cell_contents))
    with pytest.raises(ValueError, match="closure"):
        _jit.bind_globals((lambda y: (lambda: y))(1), "x")


@pytest.mark.usefixtures("search_warm")  # this process compiled or loaded every kernel
def test_a_second_process_compiles_nothing():
    """After a warm-up, a fresh process running every algorithm, single calls and batches
    (``warmup()``), loads every kernel from the cache: no compile notice, no cache miss."""
    code = """
from numba.core.dispatcher import Dispatcher
from transpath.search import _jps, _kernels, warmup
warmup()
misses = sorted(v.py_func.__qualname__ for mod in (_kernels, _jps) for x in vars(mod).values()
                for v in (x.values() if isinstance(x, dict) else [x])
                if isinstance(v, Dispatcher) and sum(v.stats.cache_misses.values()))
print("MISSES", misses)
"""
    env = {k: v for k, v in os.environ.items()}
    env.update(PYTHONPATH=str(ROOT / "src"), OMP_NUM_THREADS="1", NUMBA_NUM_THREADS="1")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                       timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "MISSES []" in r.stdout, r.stdout
    assert "transpath:" not in r.stderr, r.stderr
