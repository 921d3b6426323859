#!/usr/bin/env bash
# Reproduce the shipped weights from scratch on a 2-core CPU machine, one command per model:
#
#   bash scripts/train_shipped.sh data      # the datasets (TMP from the MP maps, diverse, diverse + lines)
#   bash scripts/train_shipped.sh ppm       # -> out/shipped/ppm.safetensors    (~90 training minutes)
#   bash scripts/train_shipped.sh field     # -> out/shipped/field.safetensors  (~82 training minutes)
#   bash scripts/train_shipped.sh ppm-nocc  # -> out/shipped/ppm_nocc.safetensors (data + ~44 min,
#                                           #    one thread; needs ppm.safetensors)
#
# The exact commands behind src/transpath/pretrained/ (docs/training.md explains each option;
# docs/results/archive/README.md has what each stage measured). Every stage is resumable: rerun the
# same command after an interruption. TP and OUT can be overridden.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
TP=${TP:-.venv/bin/transpath}
OUT=${OUT:-out/shipped}
MP_DIR_ARG=()
if [ -n "${MP_DIR:-}" ]; then MP_DIR_ARG=(--mp-dir "$MP_DIR"); fi
COMMON=(--preset compact --data data/tmp --grad-clip 1.0 --mask-blocked
        --train-min-hardness 1.02 --threads 2 --no-channels-last)

stage() {  # stage RUN_DIR WEIGHTS ARGS...: train (or resume) RUN_DIR, export WEIGHTS
    local run=$1 weights=$2; shift 2
    if [ -f "$weights" ]; then
        echo "train_shipped: $weights exists, skipping $run" >&2
        return
    fi
    if [ -f "$run/checkpoints/last.ckpt" ]; then
        "$TP" train --resume --out "$run"
    else
        "$TP" train --out "$run" "$@"
    fi
    "$TP" export "$run" --out "$weights" --dtype fp16
}

case "${1:-}" in
data)
    [ -n "${MP_DIR:-}" ] || "$TP" data fetch-mp
    "$TP" data build --out data/tmp --workers 2 "${MP_DIR_ARG[@]}"
    "$TP" data build --source diverse --base-maps 1000 --out data/diverse --workers 2
    "$TP" data build --source diverse --classes caves,city,lines,maze,noise,rooms,shapes \
        --base-maps 1000 --out data/diverse2 --workers 2
    ;;
ppm)
    mkdir -p "$OUT"
    # stage 1: 8 x 64k samples, MP + diverse (71.9 min here; the shipped run chose this
    # schedule with --plan-minutes 78)
    stage runs/ppm2 "$OUT/ppm_stage1.safetensors" --mode ppm "${COMMON[@]}" \
        --extra-data data/diverse --epochs 8 --samples-per-epoch 64000 --lr 1e-3 \
        --checkpoint-minutes 8
    # stage 2: a warm restart on the sharpened target (--ppm-floor) with walls at any angle
    # (diverse2); 4 x 32k samples, 18 min (--plan-minutes 28 chose it); its training_hours
    # include stage 1's
    stage runs/ppm3 "$OUT/ppm.safetensors" --mode ppm "${COMMON[@]}" \
        --init "$OUT/ppm_stage1.safetensors" --extra-data data/diverse2 --ppm-floor 0.95 \
        --epochs 4 --samples-per-epoch 32000 --lr 5e-4 --checkpoint-minutes 6
    ;;
field)
    mkdir -p "$OUT"
    # 8 x 64k samples (82.2 min here; --plan-minutes 80 chose it)
    stage runs/field2 "$OUT/field.safetensors" --mode field "${COMMON[@]}" \
        --extra-data data/diverse --epochs 8 --samples-per-epoch 64000 --lr 1e-3 \
        --checkpoint-minutes 10
    ;;
ppm-nocc)
    mkdir -p "$OUT"
    # the move rule of MovingAI/GPPC (no corner cutting): a TMP dataset built under it
    # (2000 base maps), then a warm restart of the shipped ppm on it, 1 x 182k samples at
    # one thread (--plan-minutes 45 chose it)
    [ -n "${MP_DIR:-}" ] || "$TP" data fetch-mp
    "$TP" data build --out data/tmp_nocc --base-maps 2000 --workers 1 --no-corner-cutting \
        "${MP_DIR_ARG[@]}"
    PPM=src/transpath/pretrained/ppm.safetensors
    [ ! -f "$OUT/ppm.safetensors" ] || PPM="$OUT/ppm.safetensors"
    stage runs/ppm_nocc "$OUT/ppm_nocc.safetensors" --mode ppm --preset compact \
        --data data/tmp_nocc --grad-clip 1.0 --mask-blocked --train-min-hardness 1.02 \
        --threads 1 --no-channels-last --init "$PPM" --ppm-floor 0.95 --lr 5e-4 \
        --plan-minutes 45 --checkpoint-minutes 6
    ;;
*)
    echo "usage: bash scripts/train_shipped.sh data|ppm|field|ppm-nocc" >&2
    exit 2
    ;;
esac
