#!/bin/bash
# the fixed evaluation set, on the new (working tree) and the old (a82d131) code
set -e
cd /work/main
export TRANSPATH_MOVINGAI_DIR=/work/shared/data/movingai/maps OMP_NUM_THREADS=1 NUMBA_NUM_THREADS=1
for code in new old; do
  if [ $code = old ]; then export PYTHONPATH=/tmp/wt_old/src; else unset PYTHONPATH; fi
  rm -rf /tmp/fixed/$code; mkdir -p /tmp/fixed/$code
  /usr/bin/time -f "%e s" .venv/bin/transpath evaluate-suite --out /tmp/fixed/$code/suite --sizes 64 \
     --maps-per-family 1 --tasks-per-map 4 --movingai-tasks 4 --threads 1 --no-progress
  /usr/bin/time -f "%e s" .venv/bin/transpath evaluate-movingai --out /tmp/fixed/$code/ma \
     --maps brc202d maze512-8-0 Berlin_1_256 --buckets 1 --per-bucket 3 \
     --planners astar,jps,wastar,focal-ppm,gbfs-ppm --threads 1 --no-progress
done
echo DONE
