"""Bad input through every door (issue 18 part 5): each class of bad_inputs.CLASSES, through the
CLI (`cwm rollout`, `cwm check`, `cwm simulate`, `cwm reference`) and the Python module (load,
Model, Model.load, rollout, loss, check, simulate, reference), gives one line (exit 1 and no
output file, no report on stdout, for the CLI; cwm.InputError for Python) with the same text:
the CLI's, with the door's name for arrays ("inputs", "state_dict", "init") where the CLI names
the file."""
import json
import os
import subprocess

import pytest

import cwm
from bad_inputs import CLASSES, file_of, golden_inputs
from conftest import golden_path

CWM = os.path.join(os.environ.get("CWM_BINARY_DIR", ""), "lib", "cwm")
WEIGHTS, IO = golden_path("tiny", "weights"), golden_path("tiny", "io")
SIMULATE = ["simulate", "--scheme", "BAOAB", "--field", "harmonic", "--dt", "0.05", "--steps", "5"]
REFERENCE = ["reference", "--model", "hamiltonian", "--solver", "cvode-adams", "--field", "harmonic", "--t-end", "1"]


def cli_failure(args, tmp_path, writes=True):
    """Runs cwm ARGS [--out FILE]; asserts the failure contract and returns the message line."""
    out = tmp_path / "out.safetensors"
    before = set(os.listdir(tmp_path))
    r = subprocess.run([CWM] + args + (["--out", str(out)] if writes else []), capture_output=True, text=True)
    assert r.returncode == 1, (args, r.returncode, r.stderr)
    assert r.stderr.startswith("cwm: ") and r.stderr.count("\n") == 1, r.stderr
    assert r.stdout == "", r.stdout  # no partial report
    assert not out.exists() and set(os.listdir(tmp_path)) == before  # no output, no temporary
    return r.stderr[len("cwm: "):-1]


def python_failure(call):
    with pytest.raises(cwm.InputError) as e:
        call()
    assert "\n" not in str(e.value)
    return str(e.value)


def outputs():
    io = cwm.load(IO)
    return {k: v for k, v in io.items() if k.startswith("output.")}


def loss_inputs(inputs):
    io = cwm.load(IO)
    return dict({k: v for k, v in io.items() if k.startswith("loss.input.")}, **inputs)


def readable(path):
    try:
        return cwm.load(path)
    except cwm.InputError:
        return None


@pytest.mark.parametrize("c", [c for c in CLASSES if c.kind == "inputs"], ids=repr)
def test_bad_inputs(c, tmp_path):
    path = file_of(c, tmp_path)
    msg = cli_failure(["rollout", "--weights", WEIGHTS, "--inputs", path], tmp_path)
    assert c.needle in msg
    assert cli_failure(["check", "--weights", WEIGHTS, "--inputs", path, "--outputs", IO], tmp_path, writes=False) == msg
    model = cwm.Model.load(WEIGHTS)
    inputs = readable(path)
    if inputs is None:  # not a safetensors file: the reader's message, through cwm.load
        assert python_failure(lambda: cwm.load(path)) == msg
        return
    named = msg.replace(path, "inputs")
    assert python_failure(lambda: cwm.check(model, inputs, outputs())) == named
    assert python_failure(lambda: model.loss(loss_inputs(inputs))) == named
    if all(k in inputs for k in ("input.z0", "input.actions", "input.rw0")):
        assert python_failure(lambda: model.rollout(inputs["input.z0"], inputs["input.actions"], inputs["input.rw0"],
                                                    noise=inputs.get("input.noise"))) == named


@pytest.mark.parametrize("c", [c for c in CLASSES if c.kind == "weights"], ids=repr)
def test_bad_weights(c, tmp_path):
    path = file_of(c, tmp_path)
    inputs = golden_path("v2/tiny" if "v2" in c.name else "tiny", "io")
    msg = cli_failure(["rollout", "--weights", path, "--inputs", inputs], tmp_path)
    assert c.needle in msg
    assert cli_failure(["check", "--weights", path, "--inputs", inputs, "--outputs", inputs], tmp_path, writes=False) == msg
    assert python_failure(lambda: cwm.Model.load(path)) == msg
    sd = readable(path)
    if sd is not None:
        config = json.loads(cwm.metadata(path)["config"])
        assert python_failure(lambda: cwm.Model(sd, config)) == msg.replace(path, "state_dict")


@pytest.mark.parametrize("c", [c for c in CLASSES if c.kind == "config"], ids=repr)
def test_bad_config(c, tmp_path):
    path = file_of(c, tmp_path)
    msg = cli_failure(["rollout", "--weights", WEIGHTS, "--config", path, "--inputs", IO], tmp_path)
    assert c.needle in msg
    assert cli_failure(["check", "--weights", WEIGHTS, "--config", path, "--inputs", IO, "--outputs", IO], tmp_path,
                       writes=False) == msg
    text = open(path).read()
    assert python_failure(lambda: cwm.Model.load(WEIGHTS, config=text)) == msg
    assert python_failure(lambda: cwm.Model(cwm.load(WEIGHTS), text)) == msg.replace(WEIGHTS, "state_dict")


@pytest.mark.parametrize("c", [c for c in CLASSES if c.kind == "init"], ids=repr)
def test_bad_initial_state(c, tmp_path):
    path = file_of(c, tmp_path)
    msg = cli_failure(SIMULATE + ["--init", path], tmp_path)
    assert c.needle in msg
    assert cli_failure(REFERENCE + ["--init", path], tmp_path) == msg
    assert python_failure(lambda: cwm.simulate("BAOAB", "harmonic", dt=0.05, steps=5, init=path)) == msg
    assert python_failure(lambda: cwm.reference("hamiltonian", "cvode-adams", "harmonic", 1.0, init=path)) == msg
    state = readable(path)
    if state is not None:
        named = msg.replace(path, "init")
        assert python_failure(lambda: cwm.simulate("BAOAB", "harmonic", dt=0.05, steps=5, init=state)) == named
        assert python_failure(lambda: cwm.reference("hamiltonian", "cvode-adams", "harmonic", 1.0, init=state)) == named


@pytest.mark.parametrize("c", [c for c in CLASSES if c.kind == "option"], ids=repr)
def test_bad_option(c, tmp_path):
    flag, value = c.make
    check = ["check", "--weights", WEIGHTS, "--inputs", IO, "--outputs", IO, flag, value]
    msg = cli_failure(check, tmp_path, writes=False)
    assert c.needle in msg
    model = cwm.Model.load(WEIGHTS)
    io = golden_inputs()
    if flag == "--dtype":
        assert python_failure(lambda: cwm.check(model, io, outputs(), dtype=value)) == msg
    else:
        assert cli_failure(["rollout", "--weights", WEIGHTS, "--inputs", IO, flag, value], tmp_path) == msg
        assert python_failure(lambda: cwm.Model.load(WEIGHTS, reference_version=value)) == msg
        assert python_failure(lambda: cwm.Model(cwm.load(WEIGHTS), json.loads(cwm.metadata(WEIGHTS)["config"]),
                                                reference_version=value)) == msg


def test_every_kind_has_classes():
    kinds = {c.kind for c in CLASSES}
    assert kinds == {"inputs", "weights", "config", "init", "option"}
    assert len({c.name for c in CLASSES}) == len(CLASSES)
