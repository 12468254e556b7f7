#!/usr/bin/env bash
# The whole test suite under AddressSanitizer + UndefinedBehaviorSanitizer: a full build with the
# top-level CMakeLists.txt's sanitizer flags (CWM_SANITIZE=ON: -fsanitize=address,undefined,
# -fno-sanitize-recover=undefined, -ffp-contract=off) in its own build directory, then every ctest
# test — unit and golden tests, the study smoke tests, the figure and README tests, the CLI, the
# Python module (run with libasan preloaded, lib/python/CMakeLists.txt) and the CMake package test.
# Usage: scripts/sanitize.sh [ctest args...]   (env: CWM_SANITIZE_BUILD_DIR, default build-asan;
#        CWM_JOBS, default 2). Exit status: nonzero if the build or any test fails.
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

start=$(date +%s)
cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release -DCWM_SANITIZE=ON "${launcher[@]}"
cmake --build "$BUILD" -j"$JOBS"
built=$(date +%s)
echo "sanitize.sh: build took $((built - start)) s"
status=0
ctest --test-dir "$BUILD" -j"$JOBS" --output-on-failure "$@" || status=$?
echo "sanitize.sh: tests took $(( $(date +%s) - built )) s (exit $status)"
exit $status
