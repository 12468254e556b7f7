"""cwm.simulate and cwm.reference: the same runs as `cwm simulate` / `cwm reference` (the CLI's
files, read back, hold identical arrays and metadata), and bad input raising cwm.InputError with
the CLI's one-line message."""
import os
import subprocess

import numpy as np
import pytest

import cwm
from conftest import GOLDEN

CWM = os.path.join(os.environ.get("CWM_BINARY_DIR", ""), "lib", "cwm")
TINY = os.path.join(GOLDEN, "tiny.weights.safetensors")


def run_cli(args, tmp_path):
    """Runs `cwm ARGS --out FILE`; returns (tensors, metadata) of FILE."""
    out = str(tmp_path / "cli.safetensors")
    r = subprocess.run([CWM] + args + ["--out", out], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return cwm.load(out), cwm.metadata(out)


def assert_same_as_cli(py, cli_tensors, cli_metadata, skip_metadata=()):
    assert set(k for k in py if k != "metadata") == set(cli_tensors)
    for name, value in cli_tensors.items():
        assert py[name].dtype == value.dtype and py[name].shape == value.shape, name
        np.testing.assert_array_equal(py[name], value, err_msg=name)  # bit-identical
    for k, v in cli_metadata.items():
        if k not in skip_metadata:
            assert py["metadata"][k] == v, k


def init_state(tmp_path, B=3, D=3, seed=1):
    rng = np.random.default_rng(seed)
    z = rng.uniform(-0.3, 0.3, (B, D))
    p = rng.normal(0, 0.3, (B, D))
    path = str(tmp_path / "init.safetensors")
    cwm.save(path, {"z": z, "p": p})
    return path, {"z": z, "p": p}


SIMULATIONS = [
    ["--scheme", "BAOAB", "--metric", "flat", "--field", "harmonic:omega=2", "--dim", "3", "--temperature", "0.5",
     "--dt", "0.05", "--steps", "40", "--particles", "16", "--burn-in", "10", "--seed", "7"],
    ["--scheme", "seed", "--field", "hyperbolic-drive+rank2-curl:s=2", "--dim", "4", "--dt", "0.02", "--steps", "30",
     "--particles", "5", "--min-length", "0.1", "--noise", "philox-ziggurat"],
    ["--scheme", "A/2 B R A/2", "--rotation", "exp", "--drift", "seed", "--metric-factors", "reference",
     "--field", "world-model:chart=1", "--weights", TINY, "--dt", "0.05", "--steps", "12", "--particles", "3"],
]


def kwargs_of(args):
    """The CLI's flags as cwm.simulate's keywords (--burn-in -> burn_in, numbers as numbers)."""
    kw = {}
    for flag, value in zip(args[::2], args[1::2]):
        key = flag[2:].replace("-", "_")
        if key in ("dim", "steps", "particles", "burn_in", "seed"):
            value = int(value)
        elif key in ("dt", "temperature", "gamma", "min_length", "beta_curl"):
            value = float(value)
        kw[key] = value
    return kw


@pytest.mark.parametrize("args", SIMULATIONS, ids=["flat-harmonic", "seed-curl-squashed", "world-model"])
def test_simulate_equals_the_cli(args, tmp_path):
    tensors, metadata = run_cli(["simulate"] + args, tmp_path)
    py = cwm.simulate(**kwargs_of(args))
    assert_same_as_cli(py, tensors, metadata)
    assert py["z"].shape == (int(metadata["particles"]), py["mean_z2"].shape[0])


def test_simulate_from_an_initial_state_equals_the_cli(tmp_path):
    path, arrays = init_state(tmp_path)
    args = ["--scheme", "OBABO", "--field", "harmonic", "--dt", "0.05", "--steps", "20", "--seed", "3"]
    tensors, metadata = run_cli(["simulate"] + args + ["--init", path], tmp_path)
    from_path = cwm.simulate(**kwargs_of(args), init=path)
    assert_same_as_cli(from_path, tensors, metadata)
    from_arrays = cwm.simulate(**kwargs_of(args), init=arrays)
    assert_same_as_cli(from_arrays, tensors, metadata, skip_metadata=("init",))
    assert from_arrays["metadata"]["init"] == "init"


def test_simulate_warns_about_letter_totals():
    with pytest.warns(UserWarning, match="letter totals of scheme 'B A/2'"):
        cwm.simulate("B A/2", "harmonic", dt=0.05, steps=2, particles=1, dim=2)


REFERENCES = [
    ["--model", "hamiltonian", "--solver", "odeint-rk78", "--field", "harmonic+rank2-curl:s=2", "--gamma", "0.2",
     "--t-end", "0.7", "--rtol", "1e-11", "--atol", "1e-11"],
    ["--model", "stated", "--solver", "cvode-adams", "--field", "world-model:chart=1", "--weights", TINY,
     "--t-end", "0.3"],
]


@pytest.mark.parametrize("args", REFERENCES, ids=["odeint-curl", "cvode-world-model"])
def test_reference_equals_the_cli(args, tmp_path):
    D = 3 if "harmonic" in args[5] else int(cwm.Model.load(TINY).config["latent_dim"])
    path, arrays = init_state(tmp_path, B=2, D=D)
    tensors, metadata = run_cli(["reference"] + args + ["--init", path], tmp_path)
    kw = {flag[2:].replace("-", "_"): value for flag, value in zip(args[::2], args[1::2])}
    for key in ("gamma", "t_end", "rtol", "atol"):
        if key in kw:
            kw[key] = float(kw[key])
    assert_same_as_cli(cwm.reference(**kw, init=path), tensors, metadata)
    assert_same_as_cli(cwm.reference(**kw, init=arrays), tensors, metadata, skip_metadata=("init",))


# Bad input: each class once, with the CLI's message; the CLI's own one-liner is checked too.
SIMULATE_BAD = [
    ("unknown scheme", dict(scheme="QQ"), "QQ"),
    ("bad field spec", dict(field="no-such-field"), "no-such-field"),
    ("field option", dict(field="harmonic:omega=x"), "omega"),
    ("NaN dt", dict(dt=float("nan")), "--dt must be positive and finite"),
    ("negative steps", dict(steps=0), "--steps must be >= 1"),
    ("burn-in", dict(burn_in=20), "--burn-in must be in [0, steps)"),
    ("NaN temperature", dict(temperature=float("nan")), "--temperature must be >= 0"),
    ("Inf beta", dict(beta_curl=float("inf")), "--beta-curl must be finite"),
    ("no particles", dict(particles=0), "--particles must be >= 1"),
    ("rotation variant", dict(rotation="spin"), "spin"),
    ("noise stream", dict(noise="gauss"), "gauss"),
    ("metric", dict(metric="sphere"), "sphere"),
    ("world model without weights", dict(field="world-model"), "weights"),
]


@pytest.mark.parametrize("what,change,message", SIMULATE_BAD, ids=[c[0] for c in SIMULATE_BAD])
def test_simulate_bad_input_raises_the_clis_message(what, change, message, tmp_path):
    kw = dict(scheme="BAOAB", field="harmonic", dt=0.05, steps=10, particles=2, dim=2)
    kw.update(change)
    with pytest.raises(cwm.InputError) as e:
        cwm.simulate(**kw)
    assert message in str(e.value) and "\n" not in str(e.value)
    args = ["simulate"] + sum([["--" + k.replace("_", "-"), str(v)] for k, v in kw.items()], [])
    out = tmp_path / "o.safetensors"
    r = subprocess.run([CWM] + args + ["--out", str(out)], capture_output=True, text=True)
    assert r.returncode == 1 and r.stderr == "cwm: " + str(e.value) + "\n"
    assert not os.listdir(tmp_path)


def bad_states():
    good = {"z": np.full((2, 2), 0.1), "p": np.zeros((2, 2))}
    outside = {"z": np.array([[0.1, 0.0], [0.9, 0.9]]), "p": np.zeros((2, 2))}
    nan = {"z": np.array([[np.nan, 0.0], [0.1, 0.1]]), "p": np.zeros((2, 2))}
    return [("outside the ball", outside, "init: particle 1 is outside the ball (|z| = 1.272792)"),
            ("NaN", nan, "init: z or p is not finite"),
            ("wrong rank", {"z": np.zeros(2), "p": np.zeros(2)}, "init: tensor 'z' has shape [2], expected [B, D]"),
            ("missing p", {"z": good["z"]}, "p"),
            ("wrong dtype", {"z": good["z"].astype(np.complex128), "p": good["p"]}, "unsupported dtype complex128"),
            ("p shape", {"z": good["z"], "p": np.zeros((3, 2))}, "p")]


@pytest.mark.parametrize("what,state,message", bad_states(), ids=[s[0] for s in bad_states()])
def test_bad_initial_states_raise_through_both(what, state, message):
    for run in (lambda: cwm.simulate("BAOAB", "harmonic", dt=0.05, steps=5, init=state),
                lambda: cwm.reference("hamiltonian", "cvode-adams", "harmonic", 1.0, init=state)):
        with pytest.raises(cwm.InputError, match=None) as e:
            run()
        assert message in str(e.value), str(e.value)


REFERENCE_BAD = [
    ("unknown solver", dict(solver="rk4"), "unknown reference solver 'rk4'"),
    ("model kind", dict(model="lagrangian"), "lagrangian"),
    ("NaN t_end", dict(t_end=float("nan")), "--t-end must be positive and finite"),
    ("tolerance", dict(rtol=0.0), "--rtol and --atol must be positive"),
    ("gamma", dict(gamma=-1.0), "--gamma must be >= 0"),
    ("field spec", dict(field="harmonic+"), "harmonic+"),
]


@pytest.mark.parametrize("what,change,message", REFERENCE_BAD, ids=[c[0] for c in REFERENCE_BAD])
def test_reference_bad_input_raises_the_clis_message(what, change, message, tmp_path):
    path, _ = init_state(tmp_path, B=2, D=2)
    kw = dict(model="hamiltonian", solver="cvode-adams", field="harmonic", t_end=1.0)
    kw.update(change)
    with pytest.raises(cwm.InputError) as e:
        cwm.reference(**kw, init=path)
    assert message in str(e.value) and "\n" not in str(e.value)
    args = ["reference"] + sum([["--" + k.replace("_", "-"), str(v)] for k, v in kw.items()], [])
    out = tmp_path / "o.safetensors"
    r = subprocess.run([CWM] + args + ["--init", path, "--out", str(out)], capture_output=True, text=True)
    assert r.returncode == 1 and r.stderr == "cwm: " + str(e.value) + "\n"
    assert not out.exists()
