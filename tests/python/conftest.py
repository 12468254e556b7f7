"""Shared helpers of the Python module's tests: the golden cases and their comparison rule
(|mine - golden| <= tol * max(1, |golden|), as in ../shared/golden/README.md)."""
import json
import os

import numpy as np
import pytest

GOLDEN = os.environ.get("CWM_GOLDEN_DIR", os.path.join(os.path.dirname(__file__), "../../../shared/golden"))
CASES = ["tiny", "default", "plain", "boundary",
         "v2/tiny", "v2/default", "v2/plain", "v2/boundary", "v2/lift", "v2/identity",
         "risk/risk", "risk/risk-plain", "v2/risk", "v2/risk-plain"]
ROLLOUT_OUTPUTS = ["z_trajectory", "momenta", "chart_logits", "phi_eff", "router_weights_final", "energy_var",
                   "hodge_conservative_ratio", "hodge_solenoidal_ratio", "hodge_harmonic_ratio", "hodge_harmonic_forces"]


def golden_path(case, kind):
    folder, _, stem = case.rpartition("/")
    base = {"": GOLDEN, "v2": GOLDEN + "-v2", "risk": GOLDEN + "-risk"}[folder]
    return os.path.join(base, f"{stem}.{kind}.safetensors")


def assert_close(mine, golden, tol=1e-10, what=""):
    mine, golden = np.asarray(mine, dtype=np.float64), np.asarray(golden, dtype=np.float64)
    assert mine.size == golden.size, f"{what}: size {mine.size} vs golden {golden.size}"
    err = np.abs(mine.reshape(-1) - golden.reshape(-1)) / np.maximum(1.0, np.abs(golden.reshape(-1)))
    assert np.all(err <= tol), f"{what}: worst scaled error {err.max():.3e} > {tol:g}"


@pytest.fixture(scope="module")
def golden_io():
    import cwm
    cache = {}

    def get(case):
        if case not in cache:
            cache[case] = cwm.load(golden_path(case, "io"))
        return cache[case]
    return get
