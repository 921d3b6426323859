#!/usr/bin/env bash
# Session-9 generalisation data (see docs/results): whole-map procedural families + diverse2;
# NOCC=1 adds the no-corner-cutting sets of session 11.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
W=${WORKERS:-1}
.venv/bin/transpath data build --source families --base-maps 2500 --out data/families --workers "$W" --no-progress
.venv/bin/transpath data build --source diverse --classes caves,city,lines,maze,noise,rooms,shapes \
    --base-maps 1000 --out data/diverse2 --workers "$W" --no-progress
# Session 12: the same families at 128x128, for the ppm's 128x128 stage (ppm_n128 in
# scripts/train_general.sh; about 12 min at 2 workers).
.venv/bin/transpath data build --source families --map-size 128 --base-maps 1000 \
    --out data/families128 --workers "$W" --no-progress
# Session 11 (NOCC=1): the same families and a 1000-base-map TMP, both without corner cutting,
# for the ppm_nocc_g1 stage of scripts/train_general.sh (NOCC=1; about 5 min at 2 workers).
if [ "${NOCC:-0}" = 1 ]; then
    .venv/bin/transpath data build --source families --base-maps 1000 --no-corner-cutting \
        --out data/families_nocc --workers "$W" --no-progress
    .venv/bin/transpath data build --base-maps 1000 --no-corner-cutting --out data/tmp_nocc \
        --workers "$W" --no-progress
fi
