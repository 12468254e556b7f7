#!/usr/bin/env python3
"""Writes the seed corpora of the fuzz targets (tests/fuzz/) into OUT/<target>/.

Usage: scripts/fuzz-seeds.py OUT

The seeds come from the golden vectors (../shared/golden*), the shipped models' configurations
(results/model/*.config.json, the weights' __metadata__) and the test inputs
(results/model/demo.inputs.safetensors, the grammar tests' strings). Golden weights and inputs
are shrunk so that one execution stays cheap: the state dicts get d_model = 2 (every weight is
cut to its first values; the parsers only check dtypes, shapes and finiteness) and the inputs
keep only input.* and loss.input.*. Nothing here is committed: the script runs before every
fuzzing session (scripts/fuzz.sh). Only the standard library is used.
"""
import glob
import json
import os
import struct
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SHARED = os.path.join(os.path.dirname(ROOT), "shared")
MAX_PAIR = 64 * 1024
DTYPE_SIZE = {"F64": 8, "F32": 4, "I64": 8, "U8": 1, "BOOL": 1}


def read_safetensors(path):
    with open(path, "rb") as f:
        b = f.read()
    n = struct.unpack("<Q", b[:8])[0]
    header = json.loads(b[8:8 + n])
    meta = header.pop("__metadata__", {})
    data = b[8 + n:]
    tensors = {}
    for name, t in header.items():
        lo, hi = t["data_offsets"]
        tensors[name] = (t["dtype"], t["shape"], data[lo:hi])
    return tensors, meta


def write_safetensors(tensors, meta):
    header, blobs, offset = {}, [], 0
    for name in sorted(tensors):
        dtype, shape, raw = tensors[name]
        header[name] = {"dtype": dtype, "shape": shape, "data_offsets": [offset, offset + len(raw)]}
        blobs.append(raw)
        offset += len(raw)
    if meta:
        header["__metadata__"] = meta
    h = json.dumps(header, separators=(",", ":")).encode()
    h += b" " * (-len(h) % 8)
    return struct.pack("<Q", len(h)) + h + b"".join(blobs)


def numel(shape):
    n = 1
    for s in shape:
        n *= s
    return n


def shrink_weights(tensors, meta, d_old, d_new):
    """The state dict with every dimension d_old (d_model) replaced by d_new."""
    out = {}
    for name, (dtype, shape, raw) in tensors.items():
        new_shape = [d_new if s == d_old else s for s in shape]
        out[name] = (dtype, new_shape, raw[:numel(new_shape) * DTYPE_SIZE[dtype]])
    config = json.loads(meta["config"])
    config["d_model"] = d_new
    return out, dict(meta, config=json.dumps(config))


def slim_inputs(tensors, meta):
    keep = {k: v for k, v in tensors.items() if k.startswith("input.") or k.startswith("loss.input.")}
    return keep, {k: v for k, v in meta.items() if k in ("config", "loss_config")}


def put(out, target, name, data):
    d = os.path.join(out, target)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode())


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: fuzz-seeds.py OUT")
    out = sys.argv[1]
    golden = sorted(glob.glob(os.path.join(SHARED, "golden*", "*.weights.safetensors")))
    if not golden:
        sys.exit(f"no golden vectors under {SHARED}/golden*")
    configs, loss_configs = set(), set()
    for wpath in golden:
        tag = os.path.basename(os.path.dirname(wpath)) + "-" + os.path.basename(wpath).split(".")[0]
        weights, wmeta = read_safetensors(wpath)
        inputs, imeta = read_safetensors(wpath.replace(".weights.", ".io."))
        configs.add(wmeta["config"])
        if "loss_config" in imeta:
            loss_configs.add(imeta["loss_config"])
        d_model = json.loads(wmeta["config"])["d_model"]
        small_w = write_safetensors(*shrink_weights(weights, wmeta, d_model, 2))
        small_in = write_safetensors(*slim_inputs(inputs, imeta))
        put(out, "safetensors", tag + ".weights", small_w)
        put(out, "safetensors", tag + ".inputs", small_in)
        pair = struct.pack("<I", len(small_w)) + small_w + small_in
        if len(pair) <= MAX_PAIR:  # the default golden model's batch is large: one execution would cost 5x
            put(out, "model_inputs", tag, pair)
    demo = os.path.join(ROOT, "results", "model", "demo.inputs.safetensors")
    if os.path.exists(demo):
        with open(demo, "rb") as f:
            put(out, "safetensors", "demo.inputs", f.read())
    for path in sorted(glob.glob(os.path.join(ROOT, "results", "model", "*.config.json"))):
        with open(path) as f:
            configs.add(f.read())
    for i, c in enumerate(sorted(configs)):
        put(out, "model_config", f"config-{i}.json", c)
    for i, c in enumerate(sorted(loss_configs)):
        put(out, "loss_config", f"loss-{i}.json", c)
        with_curl = dict(json.loads(c), w_curl_size=0.5)
        put(out, "loss_config", f"loss-{i}-curl.json", json.dumps(with_curl))
    # The presets (integrators/schemes/presets.cpp) and the grammar's examples (scheme.hpp).
    schemes = ["seed", "BAOAB", "B/2 R B/2 A/2 O A/2 B/2", "B/2 R/2 A/2 O A/2 R/2 B/2",
               "B/4 R/2 B/4 A/2 O A/2 B/4 R/2 B/4", "O/2 B/2 R/2 A R/2 B/2 O/2",
               "B/2 R A1/3 O0.5 B3/4, A*0.25\tR*-0.5 B1.5/3 A2 O.5 B1e-1", "A1/3 B2/3 R*-0.5 O*0.3"]
    for i, s in enumerate(schemes):
        put(out, "scheme", f"scheme-{i}", s)
    # Field specs (field_spec.hpp); the first byte is the dimension - 1.
    specs = ["harmonic", "harmonic:omega=2", "hyperbolic-drive+rank2-curl:s=3", "double-well:a=2,b=0.25",
             "rank2-curl:s=1,i=0,j=2", "multiplane-curl:s=0.5,planes=2", "harmonic:omega=1e+3 + double-well"]
    for i, s in enumerate(specs):
        put(out, "field_spec", f"spec-{i}", bytes([3]) + s.encode())


if __name__ == "__main__":
    main()
