#!/bin/bash
export OMP_NUM_THREADS=1 NUMBA_NUM_THREADS=1 MKL_NUM_THREADS=1
PY=/work/main/.venv/bin/python
rm -rf /tmp/inl/cache_c; mkdir -p /tmp/inl/cache_c
echo "== c compile (cold)"; TRANSPATH_CACHE=/tmp/inl/cache_c PYTHONPATH=/tmp/inl_c/src $PY /tmp/inl/compile.py
for r in 1 2 3; do for v in a b c; do
  echo -n "== $v speed run $r: "; TRANSPATH_CACHE=/tmp/inl/cache_$v PYTHONPATH=/tmp/inl_$v/src $PY /tmp/inl/speed.py
done; done
