#!/usr/bin/env bash
# The test command: installs the Debian packages, builds everything, runs the whole suite.
set -euo pipefail
cd "$(dirname "$0")/.."
CWM_WITH_PAPER=0 bash scripts/install-deps.sh
BUILD=${CWM_BUILD_DIR:-build}
cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build "$BUILD" -j"$(nproc)"
ctest --test-dir "$BUILD" --output-on-failure -j"$(nproc)"
