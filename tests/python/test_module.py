"""The Python module reproduces the golden vectors of both reference versions through its own
entry points (rollout, loss and gradients, sub-modules), at the C++ tests' tolerances; its files,
errors and version behave as the CLI's do."""
import json
import os

import numpy as np
import pytest

import cwm
from conftest import CASES, ROLLOUT_OUTPUTS, assert_close, golden_path


@pytest.mark.parametrize("case", CASES)
def test_rollout_reproduces_golden(case, golden_io):
    io = golden_io(case)
    model = cwm.Model.load(golden_path(case, "weights"))
    out = model.rollout(io["input.z0"], io["input.actions"], io["input.rw0"], noise=io["input.noise"])
    for name in ROLLOUT_OUTPUTS:
        assert out[name].shape == io["output." + name].shape, name
        assert_close(out[name], io["output." + name], what=f"{case} {name}")
    assert out["jumped"].dtype == np.uint8
    np.testing.assert_array_equal(out["jumped"], io["output.jumped"])
    assert model.reference_version == ("49f8c782" if case.startswith("v2/") else "ce47b52f")


@pytest.mark.parametrize("case", ["tiny", "v2/lift"])
def test_model_from_state_dict_equals_model_from_file(case, golden_io):
    io = golden_io(case)
    sd = cwm.load(golden_path(case, "weights"))
    config = json.loads(cwm.metadata(golden_path(case, "weights"))["config"])
    a = cwm.Model(sd, config).rollout(io["input.z0"], io["input.actions"], io["input.rw0"], noise=io["input.noise"])
    b = cwm.Model.load(golden_path(case, "weights")).rollout(io["input.z0"], io["input.actions"], io["input.rw0"],
                                                             noise=io["input.noise"])
    for k in a:
        np.testing.assert_array_equal(a[k], b[k])
    assert cwm.Model(sd, json.dumps(config)).config == cwm.Model(sd, config).config


@pytest.mark.parametrize("case", CASES)
def test_loss_and_gradients_reproduce_golden(case, golden_io):
    io = golden_io(case)
    model = cwm.Model.load(golden_path(case, "weights"))
    inputs = {k: v for k, v in io.items() if k.startswith("input.") or k.startswith("loss.input.")}
    loss_config = json.loads(cwm.metadata(golden_path(case, "io"))["loss_config"])
    out = model.loss(inputs, loss_config=loss_config)
    checked = 0
    for name, value in out.items():
        if name in io:
            assert_close(value, io[name], tol=1e-8 if name.startswith("grad.") else 1e-10, what=f"{case} {name}")
            checked += 1
    assert checked > 10
    assert any(k.startswith("grad.phase2.") for k in out)


@pytest.mark.parametrize("case", ["tiny", "default", "boundary", "v2/default", "v2/lift"])
def test_submodules_reproduce_the_probes(case, golden_io):
    io = golden_io(case)
    model = cwm.Model.load(golden_path(case, "weights"))
    z, a, rw = io["probe.z"], io["probe.action"], io["probe.rw"]
    pot = model.potential(z, rw)
    assert_close(pot["force"], io["probe.potential.force"], what="force")
    assert_close(pot["phi"], io["probe.potential.phi"], what="phi")
    assert_close(pot["forward"], io["probe.potential.forward"], what="forward")
    control = io["probe.control_lift"] if case.startswith("v2/") else io["probe.control"]
    assert_close(model.control(z, a, rw), control, what="control")
    if model.config["use_boris"]:
        assert_close(model.curl(z, a), io["probe.curl"], what="curl")
    assert_close(model.chart_logits(z, a, rw), io["probe.chart_logits"], what="chart_logits")
    assert_close(model.momentum_init(z), io["probe.momentum_init"], what="momentum_init")
    assert_close(model.boltzmann_logits(z, rw), io["probe.boltzmann_logits"], what="boltzmann_logits")


def test_check_judges_outputs(golden_io):
    io = golden_io("default")
    model = cwm.Model.load(golden_path("default", "weights"))
    inputs = {k: v for k, v in io.items() if k.startswith("input.")}
    outputs = {k: v for k, v in io.items() if k.startswith("output.")}
    ok = cwm.check(model, inputs, outputs)
    assert ok["passed"] and ok["first_departure"] is None
    assert "verdict: AGREE" in ok["report"]
    bad = dict(outputs)
    z = outputs["output.z_trajectory"].copy()
    z[1, 2, 0] += 1e-6
    bad["output.z_trajectory"] = z
    for stepwise in (False, True):
        r = cwm.check(model, inputs, bad, dtype="float64", stepwise=stepwise)
        assert not r["passed"]
        assert r["first_departure"]["step"] == 2
        assert r["first_departure"]["tensor"] == "z_trajectory"
        assert r["first_departure"]["at"] == "b=1 t=2 i=0"


def test_bad_input_raises_the_clis_message(golden_io):
    io = golden_io("tiny")
    model = cwm.Model.load(golden_path("tiny", "weights"))
    z0 = io["input.z0"].copy()
    z0[0, 0] = 1.0
    with pytest.raises(cwm.InputError, match="outside the ball"):
        model.rollout(z0, io["input.actions"], io["input.rw0"], noise=io["input.noise"])
    with pytest.raises(ValueError, match="input.z0 has D = 5"):
        model.rollout(np.zeros((2, 5)), io["input.actions"][:2], io["input.rw0"][:2])
    with pytest.raises(cwm.InputError, match="contains NaN or Inf"):
        model.momentum_init(np.full((1, model.config["latent_dim"]), np.nan))
    with pytest.raises(cwm.InputError, match="unsupported dtype"):
        model.momentum_init(np.zeros((1, model.config["latent_dim"]), dtype=np.complex128))
    with pytest.raises(cwm.InputError, match="float16"):
        cwm.check(model, {k: v for k, v in io.items() if k.startswith("input.")},
                  {k: v for k, v in io.items() if k.startswith("output.")}, dtype="float16")
    with pytest.raises(cwm.InputError):
        cwm.load("/nonexistent/file.safetensors")


def test_save_and_load_round_trip(tmp_path):
    tensors = {"a": np.arange(6, dtype=np.float64).reshape(2, 3), "b": np.array([1, 0, 1], dtype=np.uint8),
               "c": np.arange(4, dtype=np.float32)[::2]}  # not contiguous: copied once
    path = str(tmp_path / "t.safetensors")
    cwm.save(path, tensors, {"note": "x"})
    back = cwm.load(path)
    for k, v in tensors.items():
        assert back[k].dtype == v.dtype
        np.testing.assert_array_equal(back[k], v)
    assert cwm.metadata(path)["note"] == "x"
    assert not [p for p in os.listdir(tmp_path) if ".tmp" in p]


def test_version_and_schemes():
    assert cwm.__version__ == "0.1.0"
    assert cwm.reference_versions == ("ce47b52f", "49f8c782")
    schemes = cwm.schemes()
    assert "seed" in schemes and "BAOAB" in schemes
