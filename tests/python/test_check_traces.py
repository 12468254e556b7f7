"""cwm.check with sub-step traces (trace.z, trace.p [H, S, B, D]): a port that departs at one
sub-step is named down to it, whole and step-wise; without traces the report is today's."""
import numpy as np
import pytest

import cwm
from conftest import golden_path

SEED_LETTERS = "B R B A O A B".split()  # the seed scheme "B/2 R B/2 A/2 O A/2 B/2"


def port_outputs(case, golden_io):
    """The oracle's own outputs with traces, as a perfect float64 port would hand them over."""
    io = golden_io(case)
    model = cwm.Model.load(golden_path(case, "weights"))
    inputs = {k: v for k, v in io.items() if k.startswith("input.")}
    out = model.rollout(io["input.z0"], io["input.actions"], io["input.rw0"], noise=io["input.noise"], trace=True)
    return model, inputs, {("output." + k if not k.startswith("trace.") else k): v for k, v in out.items()}


@pytest.mark.parametrize("case", ["default", "v2/default"])
def test_traces_have_the_documented_layout(case, golden_io):
    model, inputs, outputs = port_outputs(case, golden_io)
    B, D = inputs["input.z0"].shape
    H = outputs["output.z_trajectory"].shape[1]
    N = model.config["n_refine_steps"]
    tz = outputs["trace.z"]
    assert tz.shape == (H, N * len(SEED_LETTERS), B, D)
    # The last sub-step of each horizon step is the step's output state.
    np.testing.assert_array_equal(tz[:, -1].transpose(1, 0, 2), outputs["output.z_trajectory"])
    np.testing.assert_array_equal(outputs["trace.p"][:, -1].transpose(1, 0, 2), outputs["output.momenta"])
    assert cwm.check(model, inputs, outputs)["passed"]


@pytest.mark.parametrize("stepwise", [False, True])
@pytest.mark.parametrize("t0,s0", [(2, 4), (1, 1), (3, 6)])
def test_a_departure_at_one_substep_is_named(golden_io, stepwise, t0, s0):
    model, inputs, outputs = port_outputs("default", golden_io)
    S = outputs["trace.p"].shape[1]
    tp = outputs["trace.p"].copy()
    tp[t0, s0:, 1, 0] += 1e-6  # the sub-step and everything after it in the step
    outputs["trace.p"] = tp
    mom = outputs["output.momenta"].copy()
    mom[1, t0, 0] += 1e-6
    outputs["output.momenta"] = mom
    r = cwm.check(model, inputs, outputs, stepwise=stepwise)
    assert not r["passed"]
    f = r["first_departure"]
    assert (f["step"], f["substep"], f["letter"], f["tensor"]) == (t0, s0, SEED_LETTERS[s0 % 7], "trace.p")
    assert f["at"] == f"b=1 t={t0} s={s0} i=0"
    assert f"first departure: horizon step {t0}, the integrator's sub-step {s0} ({SEED_LETTERS[s0 % 7]}" in r["report"]
    assert S == 7 * model.config["n_refine_steps"]


def test_without_traces_nothing_changes(golden_io):
    model, inputs, outputs = port_outputs("default", golden_io)
    plain = {k: v for k, v in outputs.items() if not k.startswith("trace.")}
    z = plain["output.z_trajectory"].copy()
    z[1, 2, 0] += 1e-6
    plain["output.z_trajectory"] = z
    r = cwm.check(model, inputs, plain)
    assert r["first_departure"]["substep"] is None and r["first_departure"]["letter"] is None
    assert r["first_departure"]["operation"] == "the integrator's sub-steps (z)"
    assert not [row for row in r["rows"] if row["name"].startswith("trace.")]
    half = dict(outputs)
    del half["trace.p"]
    with pytest.raises(cwm.InputError, match="sub-step traces need both trace.z and trace.p"):
        cwm.check(model, inputs, half)
