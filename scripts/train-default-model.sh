#!/usr/bin/env bash
# Reproduces the shipped default model, results/model/default.weights.safetensors: the
# default-configuration world model (results/model/default.config.json: D=16, A=6, K=8,
# d_model=128) trained in Phase 2 (rollout loss, chart centers bound and frozen, jumps off) on
# synthetic latent sequences from a known teacher dynamics. Everything is deterministic given the
# seeds below on one ISA level (x86-64-v3 builds): the data are regenerated here rather than
# stored, and the weights' __metadata__.training records the data fingerprint.
#
# Teacher (data/teacher.hpp): the analytic hyperbolic drive of the model's own potential
# (alpha = 0.5), a harmonic restoring potential (omega = 2) and a three-plane constant curl
# (strength 2), plus a control linear in the action (gain 2), integrated with the reference
# BAOAB step and the configuration's constants (h = 0.01, 3 steps per frame, T_c = 0.1); 4096
# sequences of 9 frames (8 horizon steps), chart jumps with probability 0.01 per frame between 8
# random centers at radius 0.5, labels from the nearest center, router weights
# softmax(-d / 0.25).
#
# Usage: scripts/train-default-model.sh [--version v2]   (build dir: $CWM_BUILD_DIR or build)
#          --version v2 trains the shipped v2 default model (reference version 49f8c782) instead:
#          results/model/v2.config.json, the same configuration with control_dim = 6 (no control
#          net; the canonical action of 6 components is lifted by one SpectralLinear), on the same
#          teacher data with the same seed, epochs and optimiser; outputs results/model/v2.*.
#        scripts/train-default-model.sh --data-only OUT [MAKE-DATA OPTION...]
#          regenerates only the training data, with the cwm at $CWM_EXE (default
#          $BUILD/lib/cwm, not rebuilt); tests/train/shipped_model_data_test.cpp checks that its
#          fingerprint is the one recorded in the shipped weights. Options after OUT are added to
#          the make-data call (scripts/train-learned-curl.sh makes the T_c = 0 data with
#          --temperature 0).
# Outputs: results/model/default.weights.safetensors, results/model/default.train.csv; the data
# and the checkpoint stay in $BUILD/default-model/ ($BUILD/v2-model/ for v2). About 10 minutes on
# one core.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${CWM_BUILD_DIR:-build}
NAME=default
if [[ "${1:-}" == "--version" ]]; then
  case "${2:-}" in
    v1) NAME=default ;;
    v2) NAME=v2 ;;
    *) echo "$0: --version takes v1 or v2, not '${2:-}'" >&2; exit 2 ;;
  esac
  shift 2
fi
CONFIG=results/model/$NAME.config.json
# The teacher data are the v1 default model's for either version: make-data reads only the
# constants and the action width (6 in both configurations) from the configuration.
DATA_CONFIG=results/model/default.config.json
TEACHER="hyperbolic-drive:alpha=0.5+harmonic:omega=2+multiplane-curl:s=2"

make_data() {
  "$CWM" make-data --teacher "$TEACHER" --config "$DATA_CONFIG" \
    --sequences 4096 --length 9 --seed 20260517 \
    --jump-probability 0.01 --center-radius 0.5 --start-spread 0.1 --velocity-scale 1 --control-gain 2 \
    --action-correlation 0.8 --router-temperature 0.25 \
    --out "$1" "${@:2}"
}

if [[ "${1:-}" == "--data-only" ]]; then
  [[ $# -ge 2 ]] || { echo "usage: $0 --data-only OUT [MAKE-DATA OPTION...]" >&2; exit 2; }
  CWM=${CWM_EXE:-$BUILD/lib/cwm}
  make_data "$2" "${@:3}"
  exit 0
fi

cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$BUILD" --target cwm
CWM="$BUILD/lib/cwm"
WORK="$BUILD/$NAME-model"
mkdir -p "$WORK"
make_data "$WORK/data.safetensors"

"$CWM" train --data "$WORK/data.safetensors" --config "$CONFIG" --mode rollout \
  --epochs 80 --batch 64 --lr 0.003 --clip 1 --seed 20261212 \
  --checkpoint "$WORK/$NAME.ckpt.safetensors" --log "$WORK/$NAME.train.csv" \
  --out "$WORK/$NAME.weights.safetensors"

cp "$WORK/$NAME.weights.safetensors" results/model/$NAME.weights.safetensors
cp "$WORK/$NAME.train.csv" results/model/$NAME.train.csv
"$CWM" info results/model/$NAME.weights.safetensors | tail -2
