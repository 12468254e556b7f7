"""The classes of bad input cwm rejects (issue 18 part 5), listed once. Each class writes the bad
file(s) of its kind next to good copies of the rest, so that every door can be tried with it:

  inputs   a rollout inputs file (`cwm rollout/check --inputs`; model.rollout/loss, cwm.check)
  weights  a weights file (`--weights`; cwm.Model.load, cwm.Model(state_dict, config))
  config   a model configuration (`--config`; the config argument)
  init     an initial state (`cwm simulate/reference --init`; cwm.simulate/reference(init=...))
  option   a bad option value (the flag and the keyword argument)

A class carries the text its message must contain (the CLI's; every door must give the same
line, with the file's path where the CLI names it, or the door's name for arrays)."""
import json
import os
import struct

import numpy as np

import cwm
from conftest import golden_path

ROLLOUT_INPUTS = ["input.z0", "input.actions", "input.rw0", "input.noise"]


def truncate(src, dst):
    with open(src, "rb") as f:
        data = f.read()
    with open(dst, "wb") as f:
        f.write(data[: len(data) // 2])


def bad_header(src, dst):
    """A safetensors file whose JSON header is not JSON (the length prefix is right)."""
    with open(src, "rb") as f:
        n = struct.unpack("<Q", f.read(8))[0]
        header, body = f.read(n), f.read()
    header = b"{not json" + header[9:]
    with open(dst, "wb") as f:
        f.write(struct.pack("<Q", len(header)) + header + body)


class BadInput:
    def __init__(self, name, kind, needle, make):
        self.name, self.kind, self.needle, self.make = name, kind, needle, make

    def __repr__(self):
        return self.name


def golden_inputs():
    io = cwm.load(golden_path("tiny", "io"))
    return {k: io[k] for k in ROLLOUT_INPUTS}


def edited(base, edit):
    """A maker that writes base() after edit(tensors)."""
    def make(path):
        t = base()
        edit(t)
        cwm.save(path, t)
    return make


def edited_inputs(edit):
    return edited(golden_inputs, edit)


def edited_weights(edit, case="tiny"):
    def make(path):
        t = cwm.load(golden_path(case, "weights"))
        md = cwm.metadata(golden_path(case, "weights"))
        edit(t, md)
        cwm.save(path, t, md)
    return make


def good_state():
    return {"z": np.full((2, 3), 0.1), "p": np.zeros((2, 3))}


def edited_state(edit):
    return edited(good_state, edit)


def set_item(t, name, index, value):
    a = t[name].copy()
    a[index] = value
    t[name] = a


def mix_versions(t, md):
    v1 = cwm.load(golden_path("tiny", "weights"))
    t.update({k: v for k, v in v1.items() if k.startswith("control_net.")})


CLASSES = [
    # malformed safetensors
    BadInput("truncated inputs", "inputs", "truncated.safetensors",
             lambda p: truncate(golden_path("tiny", "io"), p)),
    BadInput("truncated weights", "weights", "truncated.safetensors",
             lambda p: truncate(golden_path("tiny", "weights"), p)),
    BadInput("header not JSON", "weights", "header", lambda p: bad_header(golden_path("tiny", "weights"), p)),
    BadInput("truncated init", "init", "truncated.safetensors",
             lambda p: truncate(golden_path("tiny", "io"), p)),
    # wrong dtype
    BadInput("int64 z0", "inputs", "input.z0 must be F64 or F32, got I64",
             edited_inputs(lambda t: t.update({"input.z0": np.zeros(t["input.z0"].shape, dtype=np.int64)}))),
    # wrong shapes
    BadInput("z0 of another D", "inputs", "input.z0 has D = 5",
             edited_inputs(lambda t: t.update({"input.z0": np.full((4, 5), 0.1)}))),
    BadInput("noise of another shape", "inputs", "input.noise has shape",
             edited_inputs(lambda t: t.update({"input.noise": t["input.noise"][:, :, :2]}))),
    BadInput("weight of another shape", "weights", "potential_net.v_out.weight has shape [2, 8]",
             edited_weights(lambda t, md: t.update({"potential_net.v_out.weight": np.zeros((2, 8))}))),
    BadInput("init of rank 1", "init", "tensor 'z' has shape [3], expected [B, D]",
             edited_state(lambda s: s.update({"z": np.zeros(3), "p": np.zeros(3)}))),
    # points outside the ball
    BadInput("z0 outside the ball", "inputs", "(outside the ball)",
             edited_inputs(lambda t: set_item(t, "input.z0", (0, 0), 1.0))),
    BadInput("init outside the ball", "init", "particle 1 is outside the ball",
             edited_state(lambda s: set_item(s, "z", (1, 0), 1.5))),
    # NaN / Inf
    BadInput("NaN action", "inputs", "input.actions contains NaN or Inf",
             edited_inputs(lambda t: set_item(t, "input.actions", (0, 1, 0), np.nan))),
    BadInput("Inf noise", "inputs", "input.noise contains NaN or Inf",
             edited_inputs(lambda t: set_item(t, "input.noise", (0, 0, 0, 0), np.inf))),
    BadInput("NaN init", "init", "z or p is not finite", edited_state(lambda s: set_item(s, "p", (0, 0), np.nan))),
    # router weights that are no distribution
    BadInput("rw0 not summing to 1", "inputs", "not 1 (within 1e-6)",
             edited_inputs(lambda t: set_item(t, "input.rw0", (0, 0), t["input.rw0"][0, 0] + 1e-4))),
    # missing tensors
    BadInput("inputs without rw0", "inputs", "missing tensor input.rw0",
             edited_inputs(lambda t: t.pop("input.rw0"))),
    BadInput("weights without a tensor", "weights", "missing control_net.out.weight",
             edited_weights(lambda t, md: t.pop("control_net.out.weight"))),
    BadInput("init without p", "init", "p", edited_state(lambda s: s.pop("p"))),
    # v1/v2 mixes
    BadInput("v1 and v2 tensors", "weights",
             "mixes reference versions: control_net.* (ce47b52f) and control_lift.* (49f8c782)",
             edited_weights(mix_versions, case="v2/tiny")),
    BadInput("config's version contradicts the weights", "config",
             "the config's control_dim says reference version 49f8c782",
             lambda p: open(p, "w").write(json.dumps(dict(json.loads(cwm.metadata(golden_path("tiny", "weights"))["config"]),
                                                         control_dim=2)))),
    # bad configuration JSON
    BadInput("config not JSON", "config", "--config", lambda p: open(p, "w").write('{"latent_dim": 4,')),
    BadInput("config with a bad value", "config", "dt", lambda p: open(p, "w").write(json.dumps(
        dict(json.loads(cwm.metadata(golden_path("tiny", "weights"))["config"]), dt=-1.0)))),
    # bad options
    BadInput("unknown reference version", "option", 'unknown reference version "v3"', ("--reference-version", "v3")),
    BadInput("unknown dtype", "option", '--dtype: unknown dtype "float16" (float32 or float64)', ("--dtype", "float16")),
]


def file_of(c, tmp_path):
    """Writes class c's bad file in tmp_path; returns its path."""
    path = str(tmp_path / ("truncated.safetensors" if c.name.startswith("truncated") else
                           "bad.json" if c.kind == "config" else "bad.safetensors"))
    c.make(path)
    return path
