#!/usr/bin/env bash
# The test command: installs the Debian packages, builds everything, runs the whole suite, then
# runs each libFuzzer target for 10 s (scripts/fuzz.sh: clang 14 with ASan and UBSan, in
# build-fuzz/, about a minute of fuzzing in all), so that a new parser bug fails the build.
set -euo pipefail
cd "$(dirname "$0")/.."
CWM_WITH_PAPER=0 bash scripts/install-deps.sh
BUILD=${CWM_BUILD_DIR:-build}
cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build "$BUILD" -j"$(nproc)"
ctest --test-dir "$BUILD" --output-on-failure -j"$(nproc)"
start=$(date +%s)
bash scripts/fuzz.sh "${CWM_FUZZ_SECONDS:-10}"
echo "test.sh: fuzz targets built and run in $(( $(date +%s) - start )) s"
