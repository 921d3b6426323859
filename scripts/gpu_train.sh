#!/usr/bin/env bash
# Build the MP TMP dataset and train TransPath models on a GPU machine, then copy the
# exported weights (+ learning curves) to $OUT.
#
# Every stage is resumable: rerun the script (same settings) after a time-out or a
# crash and it continues -- the dataset build reuses finished chunks, a run with a
# checkpoint is resumed with --resume, an exported model is not retrained.
#
# Settings (environment variables):
#   OUT              where the results go                  [default: ./out]
#   MP_DIR           folder with the 8 MP *_032_moore_c8.npz files
#                    [default: first of ../shared/data/mp, shared/data/mp, data/mp]
#   DATA             dataset folder                         [default: data/tmp_mp]
#   RUNS             run folders                            [default: runs/gpu]
#   BASE_MAPS        TMP base maps (x16 maps, x10 tasks)   [default: 4000, the paper's]
#   BUILD_WORKERS    dataset build processes                [default: 16]
#   MODES            what to learn (field = cf + h heads)   [default: "ppm field"]
#   PRESETS          networks                               [default: "paper compact"]
#   MINUTES          training budget per model (the one-cycle schedule is sized to it
#                    with --plan-minutes; --max-minutes stops it at MINUTES + 2)
#                                                           [default: 20]
#   BATCH            batch size                             [default: 256, the paper's]
#   LOADER_WORKERS   DataLoader workers                     [default: 8]
#   PYTHON           interpreter with torch (CUDA), lightning, numba...  [default: python3,
#                    or .venv/bin/python if present]
#   DRY_RUN=1        CPU smoke test: tiny procedural dataset, compact only, 0.3 min each
#
# Example (one model, 6 minutes):  MODES=ppm PRESETS=paper MINUTES=6 scripts/gpu_train.sh
set -euo pipefail
cd "$(dirname "$0")/.."

OUT=${OUT:-$PWD/out}
DATA=${DATA:-data/tmp_mp}
RUNS=${RUNS:-runs/gpu}
BASE_MAPS=${BASE_MAPS:-4000}
BUILD_WORKERS=${BUILD_WORKERS:-16}
MODES=${MODES:-"ppm field"}
PRESETS=${PRESETS:-"paper compact"}
MINUTES=${MINUTES:-20}
BATCH=${BATCH:-256}
LOADER_WORKERS=${LOADER_WORKERS:-8}
DRY_RUN=${DRY_RUN:-0}
if [[ -z "${PYTHON:-}" ]]; then
  if [[ -x .venv/bin/python ]]; then PYTHON=.venv/bin/python; else PYTHON=python3; fi
fi
export PYTHONPATH="$PWD/src${PYTHONPATH:+:$PYTHONPATH}"
TP=("$PYTHON" -m transpath.cli)

log() { echo "[gpu_train $(date +%H:%M:%S)] $*" >&2; }

# --- preflight: the libraries are there, and what hardware we have --------------
"$PYTHON" - <<'EOF'
import importlib.util, sys
missing = [m for m in ("numpy", "scipy", "numba", "torch", "lightning", "safetensors",
                       "typer", "rich", "tqdm") if importlib.util.find_spec(m) is None]
if missing:
    sys.exit(f"gpu_train: missing Python packages: {' '.join(missing)} (pip install them, "
             "or set PYTHON to an interpreter that has them)")
import torch
print(f"[gpu_train] torch {torch.__version__}, cuda available: {torch.cuda.is_available()}"
      + (f" ({torch.cuda.get_device_name(0)} x{torch.cuda.device_count()})"
         if torch.cuda.is_available() else ""), file=sys.stderr)
EOF

if [[ "$DRY_RUN" == 1 ]]; then
  DATA=${DRY_DATA:-runs/dry/data}; RUNS=runs/dry/runs; OUT=${OUT%/}/dry
  PRESETS=${DRY_PRESETS:-compact}; MINUTES=0.3; BATCH=16; LOADER_WORKERS=0
  BUILD=(--source procedural --base-maps 20 --tasks-per-map 2)
  EXTRA=(--threads 2 --val-samples 64)
else
  if [[ -z "${MP_DIR:-}" ]]; then
    for d in ../shared/data/mp shared/data/mp data/mp; do
      if [[ -d "$d" ]]; then MP_DIR=$d; break; fi
    done
  fi
  if [[ -z "${MP_DIR:-}" || ! -d "$MP_DIR" ]]; then
    echo "gpu_train: no MP maps found; set MP_DIR (or run: transpath data fetch-mp)" >&2
    exit 2
  fi
  BUILD=(--source mp --mp-dir "$MP_DIR" --base-maps "$BASE_MAPS")
  EXTRA=()
fi
mkdir -p "$OUT" "$RUNS"

# --- 1. dataset (resumable, deterministic) ----------------------------------------
if [[ -f "$DATA/manifest.json" ]]; then
  log "dataset $DATA already built"
else
  log "building dataset $DATA (${BUILD[*]}, $BUILD_WORKERS workers)"
  t0=$SECONDS
  "${TP[@]}" data build "${BUILD[@]}" --out "$DATA" --workers "$BUILD_WORKERS"
  log "dataset built in $((SECONDS - t0)) s"
fi
cp "$DATA/manifest.json" "$OUT/data_manifest.json"

# --- 2. train + export each model ---------------------------------------------------
stop_after=$(awk -v m="$MINUTES" 'BEGIN { print m + 2 }')
for preset in $PRESETS; do
  for mode in $MODES; do
    name="${preset}_${mode}"
    run="$RUNS/$name"
    weights="$OUT/$name.safetensors"
    if [[ -f "$weights" ]]; then log "$name: $weights exists, skipping"; continue; fi
    t0=$SECONDS
    if [[ -f "$run/checkpoints/last.ckpt" ]]; then
      log "$name: resuming $run"
      "${TP[@]}" train --resume --out "$run" --max-minutes "$stop_after" --no-progress \
        --workers "$LOADER_WORKERS" "${EXTRA[@]}" > "$OUT/$name.train.json"
    else
      log "$name: training for ~$MINUTES min"
      "${TP[@]}" train --data "$DATA" --out "$run" --mode "$mode" --preset "$preset" \
        --batch-size "$BATCH" --plan-minutes "$MINUTES" --max-minutes "$stop_after" \
        --workers "$LOADER_WORKERS" --no-progress "${EXTRA[@]}" > "$OUT/$name.train.json"
    fi
    if grep -q '"stopped_on_time": true' "$OUT/$name.train.json"; then
      log "$name: stopped on time before the schedule ended; rerun to finish it"
      continue
    fi
    "${TP[@]}" export "$run" --out "$weights"
    cp "$run/val_history.jsonl" "$OUT/$name.val_history.jsonl"
    cp "$run/train_config.json" "$OUT/$name.train_config.json"
    log "$name: done in $((SECONDS - t0)) s -> $weights"
  done
done
log "results in $OUT:"
ls -la "$OUT" >&2
