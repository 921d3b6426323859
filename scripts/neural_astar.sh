#!/usr/bin/env bash
# Neural A* and the training-mode study (the paper's appendix "Different Modes of Training").
#
#   bash scripts/neural_astar.sh train      # the three runs below (1 torch thread each;
#                                           # cf_direct and cf_diff ran side by side)
#   bash scripts/neural_astar.sh appendix   # the appendix table + figure: both cf models,
#                                           # WA*+CF, side by side on the TMP test split
#   bash scripts/neural_astar.sh evaluate   # the neural-astar row on the test split and OOD
#
# Needs data/tmp (`bash scripts/train_shipped.sh data`). Re-running a stage after an
# interruption resumes it. TP and OUT can be overridden. Results: docs/results/archive/README.md.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
TP=${TP:-.venv/bin/transpath}
OUT=${OUT:-out/neural_astar}
COMMON=(--preset compact --data data/tmp --grad-clip 1.0 --train-min-hardness 1.02
        --threads 1 --workers 0 --no-channels-last --lr 1e-3 --checkpoint-minutes 6)

stage() {  # stage RUN_DIR WEIGHTS ARGS...: train (or resume) RUN_DIR, export WEIGHTS
    local run=$1 weights=$2; shift 2
    if [ -f "$weights" ]; then
        echo "neural_astar: $weights exists, skipping $run" >&2
        return
    fi
    if [ -f "$run/checkpoints/last.ckpt" ]; then
        "$TP" train --resume --out "$run"
    else
        "$TP" train --out "$run" "$@"
    fi
    "$TP" export "$run" --out "$weights"
}

case "${1:-}" in
train)
    mkdir -p "$OUT"
    # cf by direct supervision vs cf through differentiable A*: the same budget
    # (--plan-minutes 40 each, 1 thread each, run side by side)
    stage runs/cf_direct "$OUT/cf_direct.safetensors" --mode cf --mask-blocked \
        --batch-size 64 --val-samples 1024 --plan-minutes 40 "${COMMON[@]}" &
    stage runs/cf_diff "$OUT/cf_diff.safetensors" --mode cf --objective diff-astar \
        --batch-size 16 --val-samples 256 --plan-minutes 40 "${COMMON[@]}" &
    wait
    # Neural A*: the cost map through differentiable A* (L1 on the expanded cells)
    stage runs/neural_astar "$OUT/neural_astar.safetensors" --mode cost \
        --objective diff-astar --batch-size 16 --val-samples 256 --plan-minutes 25 \
        "${COMMON[@]}"
    ;;
appendix)
    "$TP" evaluate --data data/tmp --split test --limit 2000 --threads "${THREADS:-2}" --examples 3 \
        --planners "astar,wastar-cf@$OUT/cf_direct.safetensors,wastar-cf@$OUT/cf_diff.safetensors,oracle-wastar-cf" \
        --out "$OUT/appendix"
    ;;
evaluate)
    "$TP" evaluate --data data/tmp --split test --limit 5000 --threads "${THREADS:-2}" \
        --planners "astar,neural-astar@$OUT/neural_astar.safetensors,focal-ppm,gbfs-ppm,wastar-cf" \
        --out "$OUT/test"
    M=${MOVINGAI:-../shared/data/movingai/maps}
    "$TP" evaluate-ood --maps "$M/Berlin_1_256.map" "$M/maze512-32-0.map" \
        "$M/BigGameHunters.map" src/transpath/assets/example.map \
        docs/results/archive/session4_ood_maps/random25_64.map docs/results/archive/session4_ood_maps/rings_64.map \
        --sizes 64 128 --tasks 150 --threads "${THREADS:-2}" \
        --planners "astar,wastar,neural-astar@$OUT/neural_astar.safetensors,focal-ppm,gbfs-ppm,wastar-cf" \
        --out "$OUT/ood"
    ;;
*)
    echo "usage: bash scripts/neural_astar.sh train|appendix|evaluate" >&2
    exit 2
    ;;
esac
