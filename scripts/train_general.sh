#!/usr/bin/env bash
# The generalisation stages of the shipped networks: warm restarts on TMP + diverse2 +
# whole-map procedural families (data: scripts/gen_data.sh), starting from the outputs of
# scripts/train_shipped.sh (out/shipped/{ppm,field}.safetensors; PPM_INIT / FIELD_INIT
# override). ppm: stage 3 (ppm_g1, session 9) and stage 4 (ppm_n128, session 12). field (PPM_ONLY=0): stages 2 and 3
# (field_g1, session 9; field_g2, session 10). Resumable: rerun after an interruption
# (each stage resumes its run folder).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
T=${THREADS:-1}
stage() {  # name, then train args
    local name=$1; shift
    if [ -f "runs/$name/last.ckpt" ] || [ -d "runs/$name/checkpoints" ]; then
        .venv/bin/transpath train --resume --out "runs/$name" --threads "$T" --workers 0 || true
    else
        .venv/bin/transpath train --out "runs/$name" --threads "$T" --workers 0 "$@"
    fi
    .venv/bin/transpath export "runs/$name" --out "out/general/$name.safetensors" --dtype fp16
}
mkdir -p out/general
stage ppm_g1 --mode ppm --preset compact --data data/tmp --extra-data data/diverse2 \
    --extra-data data/families --init "${PPM_INIT:-out/shipped/ppm.safetensors}" --ppm-floor 0.95 \
    --epochs 2 --samples-per-epoch 24000 --lr 5e-4 --grad-clip 1.0 --mask-blocked \
    --train-min-hardness 1.02 --no-channels-last --checkpoint-minutes 5 --no-progress
# Session 12: the ppm's fourth stage, from ppm_g1, adding whole 128x128 family maps
# (data/families128, listed twice: twice its share of the batches; each batch holds maps of
# one size). 50.0 min at 1 thread. The export records train_map_sizes [64, 128], and
# GBFS+PPM then guides maps up to 128x128 with one network call (transpath.planning.pyramid).
stage ppm_n128 --mode ppm --preset compact --data data/tmp --extra-data data/diverse2 \
    --extra-data data/families --extra-data data/families128 --extra-data data/families128 \
    --init out/general/ppm_g1.safetensors --ppm-floor 0.95 \
    --epochs 2 --samples-per-epoch 14016 --lr 3e-4 --grad-clip 1.0 --mask-blocked \
    --train-min-hardness 1.02 --no-channels-last --checkpoint-minutes 5 --no-progress
# Session 11: the no-corner-cutting ppm (MovingAI/GPPC rule) from ppm_g1, on TMP and the
# whole-map families both built without corner cutting (NOCC=1 bash scripts/gen_data.sh);
# NOCC=1. 64.5 min at 1 thread; measured against the shipped ppm_nocc on MovingAI at native
# size and not shipped (docs/results, session 11).
if [ "${NOCC:-0}" = 1 ]; then
    stage ppm_nocc_g1 --mode ppm --preset compact --data data/tmp_nocc \
        --extra-data data/families_nocc --init out/general/ppm_g1.safetensors --ppm-floor 0.95 \
        --epochs 3 --samples-per-epoch 40000 --lr 5e-4 --grad-clip 1.0 --mask-blocked \
        --train-min-hardness 1.02 --no-channels-last --checkpoint-minutes 5 --no-progress
    exit 0
fi
[ "${PPM_ONLY:-1}" = 1 ] && exit 0
stage field_g1 --mode field --preset compact --data data/tmp --extra-data data/diverse2 \
    --extra-data data/families --init "${FIELD_INIT:-out/shipped/field.safetensors}" \
    --epochs 2 --samples-per-epoch 24000 --lr 5e-4 --grad-clip 1.0 --mask-blocked \
    --train-min-hardness 1.02 --no-channels-last --checkpoint-minutes 5 --no-progress
# Session 10: the field network's second warm restart, from field_g1, 3 x 32,000 samples
# (75.8 min at 1 thread on the loaded machine); this is the shipped field.safetensors.
stage field_g2 --mode field --preset compact --data data/tmp --extra-data data/diverse2 \
    --extra-data data/families --init out/general/field_g1.safetensors \
    --epochs 3 --samples-per-epoch 32000 --lr 3e-4 --grad-clip 1.0 --mask-blocked \
    --train-min-hardness 1.02 --no-channels-last --checkpoint-minutes 5 --no-progress
