#!/usr/bin/env bash
# The full boundary stress (issue 18 part 3): 10^5 rollouts of the shipped and fresh models from
# starts up to |z| = 0.999 with large actions and extreme router weights, over every scheme preset
# and every combination of sub-step variants (tests/stress/boundary_stress.cpp). ctest runs a
# quick size of the same program.
# Usage: scripts/stress.sh [rollouts]   (env: CWM_BUILD_DIR, default build; CWM_JOBS, default 2)
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${CWM_BUILD_DIR:-build}
cmake --build "$BUILD" -j"${CWM_JOBS:-2}" --target boundary_stress
"$BUILD/tests/stress/boundary_stress" --rollouts "${1:-100000}"
