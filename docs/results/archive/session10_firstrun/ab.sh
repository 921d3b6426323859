#!/bin/bash
# A/B of numba inline="always" on the heap functions: compile time and search speed
export OMP_NUM_THREADS=1 NUMBA_NUM_THREADS=1 MKL_NUM_THREADS=1
PY=/work/main/.venv/bin/python
for v in a b; do
  rm -rf /tmp/inl/cache_$v; mkdir -p /tmp/inl/cache_$v
  echo "== $v compile (cold)"; TRANSPATH_CACHE=/tmp/inl/cache_$v PYTHONPATH=/tmp/inl_$v/src $PY /tmp/inl/compile.py
done
for v in a b; do
  rm -rf /tmp/inl/pcache_$v; mkdir -p /tmp/inl/pcache_$v
  echo "== $v first plan (cold)"; TRANSPATH_CACHE=/tmp/inl/pcache_$v PYTHONPATH=/tmp/inl_$v/src $PY /tmp/inl/first_plan.py
done
for r in 1 2 3; do for v in a b; do
  echo -n "== $v speed run $r: "; TRANSPATH_CACHE=/tmp/inl/cache_$v PYTHONPATH=/tmp/inl_$v/src $PY /tmp/inl/speed.py
done; done
