#!/usr/bin/env bash
# docs/train_on_your_maps.md's measured example: fine-tune the (session-8) shipped ppm on
# three MovingAI game maps, then compare on two held-out game maps.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
M=${MAPS:-$HOME/.cache/transpath/movingai}
T=${THREADS:-1}
[ -f data/game_own/manifest.json ] || .venv/bin/transpath data build --source maps \
    --maps "$M/brc202d.map,$M/den001d.map,$M/AR0011SR.map" --base-maps 400 --out data/game_own --workers 2
[ -d runs/ppm_game ] && R=--resume || R=
if [ -n "$R" ]; then .venv/bin/transpath train --resume --out runs/ppm_game --threads "$T" --workers 0 || true
else .venv/bin/transpath train --mode ppm --preset compact --data data/game_own \
    --init "${INIT:-out/general/ppm_s8.safetensors}" --ppm-floor 0.95 --epochs 1 --samples-per-epoch 12000 \
    --lr 3e-4 --grad-clip 1.0 --mask-blocked --train-min-hardness 1.02 --no-channels-last \
    --out runs/ppm_game --threads "$T" --workers 0 --checkpoint-minutes 4 --no-progress; fi
.venv/bin/transpath export runs/ppm_game --out out/general/ppm_game.safetensors --dtype fp16
