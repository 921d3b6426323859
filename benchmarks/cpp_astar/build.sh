#!/bin/sh
# Build the C++ A* reference (astar.cpp) into $CPP_ASTAR_LIBS (default /tmp/cpp_astar_exact)
# as libastar.so: g++ -O3 -march=native -ffp-contract=off (the counts' g and f must be the
# same doubles as numba's mul + add: no FMA contraction).
set -e
OUT=${CPP_ASTAR_LIBS:-/tmp/cpp_astar_exact}; mkdir -p "$OUT"; cd "$(dirname "$0")"
g++ -std=c++17 -O3 -march=native -ffp-contract=off -fPIC -shared -o "$OUT/libastar.so" astar.cpp
g++ --version | head -1
