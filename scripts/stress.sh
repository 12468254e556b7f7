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
# 105000 requested so that at least 10^5 are run: the rollouts are spread evenly over the 6720
# (model, preset, variants) cells, and the 168 cells the rollout refuses by name (the risk-adaptive
# metric has no geodesic drift) run none.
"$BUILD/tests/stress/boundary_stress" --rollouts "${1:-105000}"
