"""Where the reference computation itself overflows, Model.rollout raises the error `cwm rollout`
prints (model/rollout_finite.hpp), with the same message, instead of returning Inf/NaN arrays."""
import os
import subprocess

import numpy as np
import pytest

import cwm
from conftest import golden_path


def test_overflow_raises_the_clis_message(tmp_path):
    sd = cwm.load(golden_path("tiny", "weights"))
    config = cwm.metadata(golden_path("tiny", "weights"))["config"]
    sd["potential_net.v_critic_attn.value.weight"] = sd["potential_net.v_critic_attn.value.weight"] * 1e200
    io = cwm.load(golden_path("tiny", "io"))
    with pytest.raises(RuntimeError, match="rollout: the reference computation produced a non-finite") as raised:
        cwm.Model(sd, config).rollout(io["input.z0"], io["input.actions"], io["input.rw0"], noise=io["input.noise"])

    weights, out = str(tmp_path / "w.safetensors"), str(tmp_path / "out.safetensors")
    cwm.save(weights, sd, {"config": config})
    cli = os.path.join(os.environ["CWM_BINARY_DIR"], "lib", "cwm")
    r = subprocess.run([cli, "rollout", "--weights", weights, "--inputs", golden_path("tiny", "io"), "--out", out],
                       capture_output=True, text=True)
    assert r.returncode != 0
    assert r.stderr == f"cwm: error: {raised.value}\n"
    assert not os.path.exists(out)
