#!/usr/bin/env bash
# Session-9 generalisation data (see docs/results): whole-map procedural families + diverse2.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
W=${WORKERS:-1}
.venv/bin/transpath data build --source families --base-maps 2500 --out data/families --workers "$W" --no-progress
.venv/bin/transpath data build --source diverse --classes caves,city,lines,maze,noise,rooms,shapes \
    --base-maps 1000 --out data/diverse2 --workers "$W" --no-progress
