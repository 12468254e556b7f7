#!/usr/bin/env python3
"""The Python module's call overhead (issue 16 item 4): model.rollout(z0, actions, rw0, seed=0) on
the d_model-32 model (results/model/torch-d32) at B = 1 and B = 256, H = 8, against the C++
rollout of the same inputs (BM_RolloutTorchD32 in tests/bench/rollout_bench.cpp, run first: it
writes the inputs it times). Prints the median and the minimum of each, in microseconds, and
the overhead (Python - C++); the goal is at most 50 us. Not a test: timings depend on the load.
Both wall time (time.perf_counter; the benchmark's real time) and the thread's CPU time
(time.thread_time; the benchmark's CPU time: the rollout runs single-threaded in the calling
thread) are shown: on a shared machine a 100 ms rollout's wall time moves by tens of ms with
the load, its CPU time much less, so the CPU-time overhead is the figure that resolves 50 us.

    python3 scripts/python-overhead.py [--build build] [--calls 2000] [--repetitions 15]
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
GOAL_US = 50.0


def cpp_figures(build, repetitions, inputs_dir):
    """{B: {"wall": (median_us, min_us), "cpu": (median_us, min_us)}} of BM_RolloutTorchD32."""
    env = dict(os.environ, CWM_BENCH_INPUTS_DIR=inputs_dir)
    # The console shows the benchmark's own table; the JSON file is what is read back.
    out = os.path.join(inputs_dir, "bench.json")
    subprocess.run([os.path.join(build, "tests", "rollout_bench"), "--benchmark_filter=BM_RolloutTorchD32",
                    f"--benchmark_out={out}", "--benchmark_out_format=json", f"--benchmark_repetitions={repetitions}",
                    "--benchmark_min_time=0.2"], env=env, check=True, capture_output=True, text=True)
    runs = {}
    with open(out) as f:
        report = json.load(f)
    for r in report["benchmarks"]:
        if r.get("run_type") != "iteration":
            continue
        B = int(r["run_name"].split("B:")[1].split("/")[0])
        scale = {"ms": 1e3, "us": 1.0, "ns": 1e-3}[r["time_unit"]]
        runs.setdefault(B, {"wall": [], "cpu": []})
        runs[B]["wall"].append(r["real_time"] * scale)
        runs[B]["cpu"].append(r["cpu_time"] * scale)
    return {B: {k: (statistics.median(v), min(v)) for k, v in t.items()} for B, t in runs.items()}


def python_figures(model, inputs, calls):
    """{"wall": (median_us, min_us), "cpu": (...)} of one model.rollout call over `calls` calls."""
    z0, actions, rw0 = inputs["input.z0"], inputs["input.actions"], inputs["input.rw0"]
    for _ in range(max(3, calls // 20)):
        model.rollout(z0, actions, rw0, seed=0)
    wall, cpu = [], []
    for _ in range(calls):
        t0, c0 = time.perf_counter(), time.thread_time()
        model.rollout(z0, actions, rw0, seed=0)
        c1, t1 = time.thread_time(), time.perf_counter()
        wall.append((t1 - t0) * 1e6)
        cpu.append((c1 - c0) * 1e6)
    return {"wall": (statistics.median(wall), min(wall)), "cpu": (statistics.median(cpu), min(cpu))}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--calls", type=int, default=2000, help="Python calls at B = 1 (B = 256: a twentieth)")
    ap.add_argument("--repetitions", type=int, default=15, help="Google Benchmark repetitions")
    a = ap.parse_args()
    sys.path.insert(0, os.path.join(a.build, "python"))
    import cwm

    with tempfile.TemporaryDirectory() as tmp:
        cpp = cpp_figures(a.build, a.repetitions, tmp)
        model = cwm.Model.load(os.path.join(ROOT, "results", "model", "torch-d32.weights.safetensors"))
        rows = []
        for B in sorted(cpp):
            inputs = cwm.load(os.path.join(tmp, f"inputs-B{B}.safetensors"))
            py = python_figures(model, inputs, a.calls if B == 1 else max(50, a.calls // 20))
            rows.append((B, cpp[B], py))
    print(f"{'B':>4} {'clock':>5} {'C++ median':>11} {'C++ min':>10} {'Python median':>14} {'Python min':>11} "
          f"{'overhead median':>16} {'overhead min':>13}   (us per rollout, H = 8, torch-d32)")
    ok = True
    for B, cpp_t, py_t in rows:
        for clock in ("wall", "cpu"):
            (cm, cn), (pm, pn) = cpp_t[clock], py_t[clock]
            if clock == "cpu":
                ok = ok and pn - cn <= GOAL_US
            print(f"{B:>4} {clock:>5} {cm:>11.1f} {cn:>10.1f} {pm:>14.1f} {pn:>11.1f} {pm - cm:>16.1f} {pn - cn:>13.1f}")
    print(f"goal: overhead <= {GOAL_US:g} us: {'met' if ok else 'NOT met'} (by the CPU-time minima)")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
