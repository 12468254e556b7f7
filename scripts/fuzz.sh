#!/usr/bin/env bash
# Builds the libFuzzer targets (tests/fuzz/) with clang, ASan and UBSan in a build dir of their own
# and runs each of them for SECONDS (default 10; the README's test command runs this default,
# about a minute in all). Usage: scripts/fuzz.sh [SECONDS]
#   CWM_FUZZ_BUILD_DIR  the build dir (default build-fuzz)
#   CWM_FUZZ_RUNS       stop each target after this many executions (or SECONDS, whichever comes first)
#   CWM_FUZZ_TARGETS    a subset, e.g. "scheme field_spec" (default: all six)
# The corpora grow in $BUILD/fuzz/corpus/<target> from run to run, seeded by scripts/fuzz-seeds.py
# and by the regression inputs. An input that crashes, leaks, trips a sanitizer or runs longer than
# 1 s is copied to tests/fuzz/regressions/<target>/ (the ordinary suite's fuzz_regressions_test
# then feeds it to the parser forever) and the script fails. One line per target reports the
# executions, their rate, the time, the coverage (libFuzzer's edge count "cov" and feature count
# "ft") and the corpus size (inputs).
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)
SECONDS_PER_TARGET=${1:-10}
BUILD=${CWM_FUZZ_BUILD_DIR:-build-fuzz}
TARGETS=${CWM_FUZZ_TARGETS:-"safetensors model_config loss_config scheme field_spec model_inputs"}
CXX_FUZZ=${CWM_FUZZ_CXX:-clang++-14}
LAUNCHER=()
if command -v ccache >/dev/null; then LAUNCHER=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi

# -O2 with assertions on (Eigen's bounds checks catch what ASan cannot see inside one allocation).
CXX=$CXX_FUZZ cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O2 -g" \
  -DCWM_FUZZ=ON -DCWM_SANITIZE=ON "${LAUNCHER[@]}" >/dev/null
cmake --build "$BUILD" -j"$(nproc)" --target fuzz_all

WORK=$BUILD/fuzz
rm -rf "$WORK/seeds"
python3 scripts/fuzz-seeds.py "$WORK/seeds"
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
failed=()
for t in $TARGETS; do
  corpus=$WORK/corpus/$t artifacts=$WORK/artifacts/$t regress=tests/fuzz/regressions/$t
  mkdir -p "$corpus" "$artifacts" "$regress"
  # Inputs up to 64 KiB (the seeds' cap, scripts/fuzz-seeds.py): longer corpus files, such as the
  # 200 KB regression inputs, are cut to that when loaded, so that a mutation stays cheap.
  limits=(-max_total_time="$SECONDS_PER_TARGET" -max_len=65536)
  if [ -n "${CWM_FUZZ_RUNS:-}" ]; then limits+=(-runs="$CWM_FUZZ_RUNS"); fi
  log=$WORK/$t.log
  start=$(date +%s)
  rc=0
  # -jobs=1 -workers=1: one fuzzing process (it writes fuzz-0.log in its working directory).
  (cd "$WORK" && "../tests/fuzz/fuzz_$t" -jobs=1 -workers=1 -timeout=1 -rss_limit_mb=2048 -print_final_stats=1 \
     -artifact_prefix="artifacts/$t/" "${limits[@]}" "corpus/$t" "seeds/$t" "$ROOT/$regress" \
     >/dev/null 2>&1) || rc=$?
  mv "$WORK/fuzz-0.log" "$log" 2>/dev/null || true
  elapsed=$(( $(date +%s) - start ))
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
  cov=$(grep -o 'cov: [0-9]* ft: [0-9]*' "$log" | tail -1)
  units=$(find "$corpus" -type f | wc -l)
  new=0
  for a in "$artifacts"/*; do
    [ -e "$a" ] || continue
    case $(basename "$a") in crash-*|leak-*|timeout-*|oom-*|slow-unit-*) ;; *) continue ;; esac
    [[ $(basename "$a") == slow-unit-* ]] && continue
    cp "$a" "$regress/" && new=$((new + 1))
    rm -f "$a"
  done
  printf 'fuzz_%-13s execs %-9s exec/s %-6s time %4ss  %s  corpus %s\n' "$t" "${execs:-?}" "${rate:-?}" \
    "$elapsed" "${cov:-cov: ?}" "$units"
  if [ "$rc" -ne 0 ] || [ "$new" -ne 0 ]; then
    failed+=("$t")
    echo "  FAILED (exit $rc, $new new input(s) in $regress); log: $log" >&2
    grep -m3 -E 'ERROR|runtime error|terminate|SUMMARY' "$log" >&2 || true
  fi
  rmdir "$regress" 2>/dev/null || true  # keep only directories that hold an input
done
if [ ${#failed[@]} -gt 0 ]; then
  echo "fuzzing failed: ${failed[*]}" >&2
  exit 1
fi
