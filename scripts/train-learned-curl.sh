#!/usr/bin/env bash
# The training sweep of the learned_curl study (issue 14): Phase-2 training as the object of
# study. Every run trains the default-configuration world model as scripts/train-default-model.sh
# does (rollout loss, chart centers bound and frozen, jumps off, Adam lr 0.003, gradient clip 1,
# batch 64, 80 epochs = 5120 optimiser steps on 4096 sequences) and writes, besides its per-epoch
# log, the evaluation log of `cwm train --eval-every 16` (train/eval_log.hpp): every loss term,
# the rollout instruments and the curl instruments (|T|, turn angle, |p+|/|p-|, friction,
# reflections of every R sub-step; train/curl_instruments.hpp) on the first 256 sequences with
# the fixed evaluation noise, at step 0, every 16 steps and the last step.
#
# Configurations (3 seeds each; run <config>-s<k>):
#   d128-ref      d_model 128, boris-reference R sub-step, data T_c = 0.1: the default model's settings
#   d32-ref       d_model 32, else the same
#   d128-cayley   the R sub-step in training (and in the evaluation rollouts) is the Cayley map
#   d128-exp      ... is exp(2T), the exact flow of the frozen curl
#   d128-tc0      data made with `make-data --temperature 0` and a model configuration with T_c = 0
#   d128-penalty  the curl-size penalty on: loss term curl_size = mean ||T||_F^2 over samples, steps
#                 and R sub-steps, weight w_curl_size = W_CURL (below), the reference's loss otherwise
# The penalty's weight, W_CURL = 1, was chosen by the probe `--probe-penalty 1 100 10000`
# (PROBE_EPOCHS = 5 epochs of d128 at seed s1 each): the median |T| of the evaluation log at the
# probe's last step was 3.5e-3 (w 1), 5.3e-5 (w 100) and 2.0e-6 (w 10000), the largest over the
# probe 0.040, 1.2e-3 and 1.3e-5, and the eval geodesic loss 0.1785 for all three. w = 1 is the
# weakest of them that holds the median at the scale the sweep aims for (1e-3 .. 1e-2; the teacher's
# own |T| is 2e-4 .. 4e-4); without the penalty the median is 0.1 after one epoch and 56 after 80.
# Seeds: s1 = 20261212, the shipped default model's, so d128-ref-s1 is the default model's run
# itself and its weights must equal results/model/default.weights.safetensors byte for byte
# (checked below by sha256 of the tensor bytes and the header; the shipped file predates the
# header key reference_version, which is left out of the comparison). This shows that the
# evaluation log does not disturb training. s2 =
# 20261213 and s3 = 20261214 change the initialisation, the batch order and the thermostat draws
# (all from --seed); the data are the same for every seed.
#
# Data: the T_c = 0.1 data are made by `scripts/train-default-model.sh --data-only`, at the path
# that script uses ($BUILD/default-model/data.safetensors; the weights' metadata records the data
# path, so byte-for-byte reproduction needs BUILD=build), the T_c = 0 data by the same call with
# --temperature 0. Everything is deterministic given these seeds on one ISA level (x86-64-v3).
#
# Usage: scripts/train-learned-curl.sh [CONFIG|RUN ...]    (default: every configuration)
#          e.g. scripts/train-learned-curl.sh d32-ref d128-tc0-s2
#        scripts/train-learned-curl.sh --probe-penalty W...  (the probe that chose W_CURL)
#        Build dir: $CWM_BUILD_DIR or build; cwm: $CWM_EXE or $BUILD/lib/cwm (not rebuilt here).
#        A run whose checkpoint exists in $BUILD/learned-curl/ resumes from it (cwm train
#        --resume); delete the checkpoint to start over.
# Outputs: results/learned_curl/runs/<run>.train.csv and <run>.eval.csv (logs only; the weights
# stay in $BUILD/learned-curl/ except the shipped ones listed below) and
# results/learned_curl/runs/manifest.csv (columns run, config, d_model, rotation, temperature,
# w_curl, seed, epochs, steps, eval_every, weights: the path of the shipped weights or empty),
# rewritten after every invocation with every run whose logs are present.
# Time: about 3-4 minutes per d_model-128 run on an idle core (the evaluation log adds ~15 %).
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${CWM_BUILD_DIR:-build}
CWM=${CWM_EXE:-$BUILD/lib/cwm}
WORK="$BUILD/learned-curl"
RUNS=results/learned_curl/runs
EPOCHS=80
EVAL_EVERY=16
SEEDS=(20261212 20261213 20261214)
ALL_CONFIGS=(d128-ref d32-ref d128-cayley d128-exp d128-tc0 d128-penalty)
W_CURL=1  # the curl-size penalty's weight (header: how it was chosen)
PROBE_EPOCHS=5
DATA_TC01="$BUILD/default-model/data.safetensors"
DATA_TC0="$WORK/data-tc0.safetensors"
mkdir -p "$WORK" "$RUNS"

# config -> "d_model rotation temperature w_curl"
describe() {
  case "$1" in
    d128-ref) echo "128 boris-reference 0.1 0" ;;
    d32-ref) echo "32 boris-reference 0.1 0" ;;
    d128-cayley) echo "128 cayley 0.1 0" ;;
    d128-exp) echo "128 exp 0.1 0" ;;
    d128-tc0) echo "128 boris-reference 0 0" ;;
    d128-penalty) echo "128 boris-reference 0.1 $W_CURL" ;;
    *) echo "unknown configuration '$1' (known: ${ALL_CONFIGS[*]})" >&2; exit 2 ;;
  esac
}

# The name under which a run's weights ship in results/model/ (models.json), or nothing.
shipped_name() {
  case "$1" in
    d128-penalty-s1) echo curl-penalty ;;
    d128-tc0-s1) echo tc0 ;;
    *) echo "" ;;
  esac
}
shipped_weights() {  # run -> its shipped weights' path relative to the source tree, or nothing
  local name
  name=$(shipped_name "$1")
  [[ -z "$name" ]] || echo "results/model/$name.weights.safetensors"
}

model_config() {  # config -> model configuration file
  case "$1" in
    d32-ref) jq '.d_model = 32' results/model/default.config.json > "$WORK/d32.config.json"; echo "$WORK/d32.config.json" ;;
    d128-tc0) jq '.T_c = 0' results/model/default.config.json > "$WORK/tc0.config.json"; echo "$WORK/tc0.config.json" ;;
    *) echo results/model/default.config.json ;;
  esac
}

penalty_config() {  # weight -> loss configuration file: the reference's weights plus w_curl_size
  echo "{\"w_curl_size\": $1}" >"$WORK/penalty-$1.loss.json"
  echo "$WORK/penalty-$1.loss.json"
}

# The penalty probe: PROBE_EPOCHS epochs of d128 training at each weight; prints the median |T|
# (curl_T_q50) of the evaluation log at the probe's last step and its largest over the probe.
probe_penalty() {
  local data
  data=$(data_for d128-ref)
  for w in "$@"; do
    "$CWM" train --data "$data" --config results/model/default.config.json --mode rollout \
      --epochs "$PROBE_EPOCHS" --batch 64 --lr 0.003 --clip 1 --seed "${SEEDS[0]}" \
      --eval-every "$EVAL_EVERY" --eval-sequences 256 --loss-config "$(penalty_config "$w")" \
      --checkpoint "$WORK/probe-$w.ckpt.safetensors" --log "$WORK/probe-$w.train.csv" --eval-log "$WORK/probe-$w.eval.csv" \
      --out "$WORK/probe-$w.weights.safetensors" --no-progress --quiet
    awk -F, -v w="$w" '/^#/ {next} !h {for (i = 1; i <= NF; i++) c[$i] = i; h = 1; next}
      {t = $c["curl_T_q50"]; if (t > m) m = t; g = $c["eval_geodesic"]}
      END {printf "w_curl_size %s: |T| median %.3g at the last step, largest %.3g; eval geodesic %.4f\n", w, t, m, g}' \
      "$WORK/probe-$w.eval.csv"
  done
}

data_for() {  # config -> data file, made if missing
  if [[ "$1" == d128-tc0 ]]; then
    [[ -f "$DATA_TC0" ]] || CWM_EXE="$CWM" scripts/train-default-model.sh --data-only "$DATA_TC0" --temperature 0 >/dev/null
    echo "$DATA_TC0"
  else
    [[ -f "$DATA_TC01" ]] || { mkdir -p "$(dirname "$DATA_TC01")"; CWM_EXE="$CWM" scripts/train-default-model.sh --data-only "$DATA_TC01" >/dev/null; }
    echo "$DATA_TC01"
  fi
}

# sha256 of a weights file's tensor bytes (the data after the safetensors header) and of its
# header without __metadata__.reference_version: the shipped default weights were written before
# cwm recorded that key (commit e321608), so the whole files differ by it alone, and the
# reproduction is checked on everything else.
weights_digest() {
  python3 - "$1" <<'PY'
import hashlib, json, struct, sys
with open(sys.argv[1], "rb") as f:
    n = struct.unpack("<Q", f.read(8))[0]
    header = json.loads(f.read(n))
    payload = f.read()
header.get("__metadata__", {}).pop("reference_version", None)
print(hashlib.sha256(json.dumps(header, sort_keys=True).encode() + payload).hexdigest())
PY
}

train_run() {  # config, seed index 1..3
  local config=$1 k=$2 run="$1-s$2" seed=${SEEDS[$(($2 - 1))]}
  read -r d_model rotation temperature w_curl <<<"$(describe "$config")"
  local data cfg
  data=$(data_for "$config")
  cfg=$(model_config "$config")
  local args=(train --data "$data" --config "$cfg" --mode rollout
    --epochs "$EPOCHS" --batch 64 --lr 0.003 --clip 1 --seed "$seed"
    --eval-every "$EVAL_EVERY" --eval-sequences 256
    --checkpoint "$WORK/$run.ckpt.safetensors" --log "$WORK/$run.train.csv" --eval-log "$WORK/$run.eval.csv"
    --out "$WORK/$run.weights.safetensors" --no-progress --quiet)
  [[ "$rotation" == boris-reference ]] || args+=(--rotation "$rotation")
  [[ "$w_curl" == 0 ]] || args+=(--loss-config "$(penalty_config "$w_curl")")
  [[ -f "$WORK/$run.ckpt.safetensors" ]] && args+=(--resume "$WORK/$run.ckpt.safetensors")
  local t0=$SECONDS
  "$CWM" "${args[@]}"
  echo "$run: trained in $((SECONDS - t0)) s"
  cp "$WORK/$run.train.csv" "$WORK/$run.eval.csv" "$RUNS/"
  local name
  name=$(shipped_name "$run")
  if [[ -n "$name" ]]; then
    cp "$WORK/$run.weights.safetensors" "results/model/$name.weights.safetensors"
    cp "$cfg" "results/model/$name.config.json"
    cp "$WORK/$run.train.csv" "results/model/$name.train.csv"
    echo "$run: shipped as results/model/$name.weights.safetensors"
  fi
  if [[ "$run" == d128-ref-s1 ]]; then
    if [[ "$(weights_digest "$WORK/$run.weights.safetensors")" == "$(weights_digest results/model/default.weights.safetensors)" ]]; then
      echo "$run: tensors and metadata equal results/model/default.weights.safetensors byte for byte" \
        "(sha256 $(weights_digest "$WORK/$run.weights.safetensors"))"
    else
      echo "$run: weights DIFFER from results/model/default.weights.safetensors" >&2
      exit 1
    fi
  fi
}

write_manifest() {
  local tmp="$RUNS/manifest.csv.tmp"
  echo "run,config,d_model,rotation,temperature,w_curl,seed,epochs,steps,eval_every,weights" >"$tmp"
  for config in "${ALL_CONFIGS[@]}"; do
    read -r d_model rotation temperature w_curl <<<"$(describe "$config")"
    for k in 1 2 3; do
      local run="$config-s$k"
      [[ -f "$RUNS/$run.eval.csv" && -f "$RUNS/$run.train.csv" ]] || continue
      local steps
      steps=$(tail -n 1 "$RUNS/$run.eval.csv" | cut -d, -f1)
      echo "$run,$config,$d_model,$rotation,$temperature,$w_curl,${SEEDS[$((k - 1))]},$EPOCHS,$steps,$EVAL_EVERY,$(shipped_weights "$run")" >>"$tmp"
    done
  done
  mv "$tmp" "$RUNS/manifest.csv"
}

main() {
  if [[ "${1:-}" == --probe-penalty ]]; then
    shift
    probe_penalty "$@"
    return
  fi
  local selected=("$@")
  [[ ${#selected[@]} -gt 0 ]] || selected=("${ALL_CONFIGS[@]}")
  for item in "${selected[@]}"; do  # validated before anything runs
    if [[ "$item" =~ ^(.+)-s([123])$ ]]; then describe "${BASH_REMATCH[1]}" >/dev/null; else describe "$item" >/dev/null; fi
  done
  for item in "${selected[@]}"; do  # the manifest after every run, so a batch cut short keeps it current
    if [[ "$item" =~ ^(.+)-s([123])$ ]]; then
      train_run "${BASH_REMATCH[1]}" "${BASH_REMATCH[2]}"
      write_manifest
    else
      for k in 1 2 3; do
        train_run "$item" "$k"
        write_manifest
      done
    fi
  done
  write_manifest  # also when nothing ran
}

# One line, read whole before it runs: editing this file during a sweep cannot derail it.
main "$@"; exit $?
