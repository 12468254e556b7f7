#!/usr/bin/env bash
# The whole test suite under AddressSanitizer + UndefinedBehaviorSanitizer: a full build with the
# top-level CMakeLists.txt's sanitizer flags (CWM_SANITIZE=ON: -fsanitize=address,undefined,
# -fno-sanitize-recover=undefined, -ffp-contract=off) in its own build directory, then every ctest
# test — unit and golden tests, the study smoke tests, the figure and README tests, the CLI, the
# Python module (run with libasan preloaded, lib/python/CMakeLists.txt) and the CMake package test.
# Usage: scripts/sanitize.sh [ctest args...]   (env: CWM_SANITIZE_BUILD_DIR, default build-asan;
#        CWM_JOBS, default 2). Exit status: nonzero if the build or any test fails.
# What it ran is recorded in <build>/sanitize-summary.txt (commit, jobs, load, build steps and
# time, test count, failures, test time; also printed at the end) and the ctest output in
# <build>/sanitize-ctest.log. The build time counts only the steps this run did: a rerun over an
# existing build directory is not a cold build, and the summary says how many steps ran.
# Not part of CI: on 2 cores the sanitized build from cold takes longer than CI allows (README).
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${CWM_SANITIZE_BUILD_DIR:-build-asan}
JOBS=${CWM_JOBS:-2}

launcher=()
if command -v ccache >/dev/null; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi

# Any report is a failure: UBSan aborts at the first finding (-fno-sanitize-recover), ASan exits
# nonzero on an error or a leak; both print the stack.
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=0:strict_string_checks=1:detect_stack_use_after_return=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}

load() { cut -d' ' -f1-3 /proc/loadavg; }
summary=$BUILD/sanitize-summary.txt
mkdir -p "$BUILD"
{
  echo "sanitize.sh $(date -u '+%Y-%m-%d %H:%M:%S UTC') commit $(git rev-parse --short HEAD 2>/dev/null || echo unknown)$(git diff --quiet HEAD 2>/dev/null || echo ' (with uncommitted changes)')"
  echo "jobs $JOBS on $(nproc) cores; load average at start $(load)"
  echo "ASAN_OPTIONS=$ASAN_OPTIONS UBSAN_OPTIONS=$UBSAN_OPTIONS"
} > "$summary"

start=$(date +%s)
cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release -DCWM_SANITIZE=ON "${launcher[@]}"
# Ninja's "[k/n]" progress lines give the number of steps this run did.
if ! cmake --build "$BUILD" -j"$JOBS" | tee "$BUILD/sanitize-build.log"; then
  echo "build: FAILED after $(( $(date +%s) - start )) s" >> "$summary"
  cat "$summary"
  exit 1
fi
built=$(date +%s)
steps=$(grep -o '^\[[0-9]*/[0-9]*\]' "$BUILD/sanitize-build.log" | tail -n1 | tr -d '[]' | sed 's|/| of |' || true)
echo "build: $((built - start)) s, ${steps:-0} steps run; load average after $(load)" >> "$summary"

status=0
ctest --test-dir "$BUILD" -j"$JOBS" --output-on-failure "$@" 2>&1 | tee "$BUILD/sanitize-ctest.log" || status=$?
ended=$(date +%s)
# ctest's own tally ("98% tests passed, 3 tests failed out of 812") and its list of failures.
{
  echo "tests: $((ended - built)) s, exit $status; load average after $(load)"
  grep -E '^[0-9]+% tests passed' "$BUILD/sanitize-ctest.log" || echo "no ctest tally (ctest did not finish)"
  sed -n '/^The following tests FAILED:/,$p' "$BUILD/sanitize-ctest.log" | grep -E '^\s+[0-9]+ - ' || true
} >> "$summary"
echo "---- $summary"
cat "$summary"
exit $status
