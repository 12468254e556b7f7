#!/usr/bin/env bash
# The test command: installs the Debian packages, builds everything, runs the whole suite.
set -euo pipefail
cd "$(dirname "$0")/.."
CWM_WITH_PAPER=0 bash scripts/install-deps.sh
BUILD=${CWM_BUILD_DIR:-build}
cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build "$BUILD" -j"$(nproc)"
ctest --test-dir "$BUILD" --output-on-failure -j"$(nproc)"
# The parsers under libFuzzer with ASan and UBSan (clang, build-fuzz/): each of the six targets
# for CWM_FUZZ_SECONDS (default 10 s, a minute in all), so that a new parser bug fails the build.
# CWM_FUZZ_SECONDS=0 skips it.
if [ "${CWM_FUZZ_SECONDS:-10}" != "0" ]; then
  bash scripts/fuzz.sh "${CWM_FUZZ_SECONDS:-10}"
fi
