#!/usr/bin/env python3
"""Measures the sampling study at scale on this machine and writes results/scaling/:
  ci_vs_budget.csv  the 95 % half-width of <x^2> (flat oscillator, BAOAB) and <rho^2> (ball, BAOAB)
                    against the budget N of particle-steps per cell: half-width * sqrt(N) stays flat
  scaling.csv       measured wall times, strong (fixed N on 1 and 2 ranks) and weak (N per rank fixed),
                    the model T(R, N) = a + b N + c N / R fitted to them, and its projection to 1000
                    ranks (a projection, not a measurement)
  summary.csv       the headline numbers, read by the paper's macros (cwmScaling...)
Every run is `mpirun -n R build/studies/sampling --quick --threads 1 --particle-steps N`. The times
are wall-clock seconds of whole runs (MPI start-up included) on a shared 2-core machine: under load.

  scripts/sampling_scaling.py BUILD_DIR [--scale S]   (S multiplies every budget; default 1)
  scripts/sampling_scaling.py BUILD_DIR --refit       (the model again from the measured rows of
                                                       results/scaling/scaling.csv, without running)
"""
import argparse
import csv
import io
import json
import os
import resource
import subprocess
import sys
import tempfile
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ENV = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")


def run(build, ranks, n, out):
    cmd = ["mpirun", "--oversubscribe", "-n", str(ranks), os.path.join(build, "studies", "sampling"), "--quick",
           "--threads", "1", "--particle-steps", str(n), "--out-dir", out]
    c0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, env=ENV, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    # CPU seconds of mpirun and every rank (all waited-for descendants): the work, whatever the load.
    return wall, (c1.ru_utime - c0.ru_utime) + (c1.ru_stime - c0.ru_stime)


def read_csv(path):
    with open(path) as f:
        lines = f.read().split("\n")
    header = [l for l in lines if l.startswith("#")]
    body = "\n".join(l for l in lines if not l.startswith("#"))
    return header, list(csv.DictReader(io.StringIO(body)))


def write_csv(path, header, columns, rows):
    with open(path, "w") as f:
        for h in header:
            f.write(h + "\n")
        w = csv.writer(f, lineterminator="\n")
        w.writerow(columns)
        for r in rows:
            w.writerow([repr(x) if isinstance(x, float) else x for x in r])


def main():
    p = argparse.ArgumentParser()
    p.add_argument("build")
    p.add_argument("--scale", type=float, default=1.0)
    p.add_argument("--refit", action="store_true")
    a = p.parse_args()
    out_dir = os.path.join(ROOT, "results", "scaling")
    budgets = [int(a.scale * n) for n in (250_000, 1_000_000, 4_000_000, 16_000_000)]
    n_strong, n_weak = budgets[2], budgets[2] // 2
    tmp = tempfile.mkdtemp(prefix="cwm-scaling-")
    times, cpu = {}, {}
    ci_rows = []
    header = None
    if a.refit:
        head_old, measured = read_csv(os.path.join(out_dir, "scaling.csv"))
        header = head_old
        for r in measured:
            if r["kind"] == "measured":
                k = (int(r["ranks"]), int(float(r["budget"])))
                times[k], cpu[k] = float(r["wall_seconds"]), float(r["cpu_seconds"])
        _, old_ci = read_csv(os.path.join(out_dir, "ci_vs_budget.csv"))
        ci_rows = [[r["part"], r["scheme"], float(r["dt"]), int(r["budget"]), int(r["replicas"]),
                    float(r["particle_steps"]), float(r["mean"]), float(r["ci95_half_width"]),
                    float(r["half_width_times_sqrt_n"])] for r in old_ci]
    for n in ([] if a.refit else budgets):  # the interval series, on 2 ranks
        out = os.path.join(tmp, f"r2_n{n}")
        times[(2, n)], cpu[(2, n)] = run(a.build, 2, n, out)
        h, rows = read_csv(os.path.join(out, "budget.csv"))
        header = header or h
        for r in rows:
            if r["scheme"] == "BAOAB" and r["dt"] in ("0.25", "0.20000000000000001"):
                hw = float(r["ci95_half_width"])
                ci_rows.append([r["part"], r["scheme"], float(r["dt"]), n, int(r["replicas"]),
                                float(r["particle_steps"]), float(r["mean"]), hw, hw * float(r["particle_steps"]) ** 0.5])
    for n in ([] if a.refit else (n_weak, n_strong)):  # one rank: strong (n_strong) and weak (n_weak per rank)
        times[(1, n)], cpu[(1, n)] = run(a.build, 1, n, os.path.join(tmp, f"r1_n{n}"))
    # The model T(R, N) = a + b N + c N / R on R dedicated cores: a start-up, b the work every
    # rank repeats for every particle-step of the budget (gathering, decoding, the tables and CSVs
    # of all replicas), c the replicas' runs, which the ranks share. The wall times of a loaded
    # machine cannot separate b from the load, so b and c come from the CPU seconds, which the load
    # does not inflate: CPU(R, N) = R a' + (R b + c) N, least squares over every run; a is then the
    # wall time the model leaves over in the least loaded run (the smallest leftover).
    keys = sorted(times)
    A = np.array([[r, r * n, n] for r, n in keys])
    (ta_cpu, tb, tc), *_ = np.linalg.lstsq(A, np.array([cpu[k] for k in keys]), rcond=None)
    ta = float(min(times[(r, n)] - tb * n - tc * n / r for r, n in keys))
    model = lambda r, n: ta + tb * n + tc * n / r
    strong_speedup = times[(1, n_strong)] / times[(2, n_strong)]
    weak_eff = times[(1, n_weak)] / times[(2, 2 * n_weak)]
    P = 1000
    proj_strong = model(1, budgets[-1]) / model(P, budgets[-1])
    proj_weak = model(1, n_weak) / model(P, P * n_weak)

    git = subprocess.run(["git", "-C", ROOT, "rev-parse", "HEAD"], capture_output=True, text=True).stdout.strip()
    config = {"study": "sampling --quick --threads 1", "budgets": budgets, "strong_budget": n_strong,
              "weak_budget_per_rank": n_weak, "model": "T(R,N) = a + b N + c N/R", "projection_ranks": P}
    head = ["# study: scaling", "# cwm: " + next((l.split(": ", 1)[1] for l in header if l.startswith("# cwm:")), ""),
            "# git: " + git, "# seed: 7", "# config: " + json.dumps(config, sort_keys=True, separators=(",", ":")),
            "# measured: wall-clock and CPU seconds of whole runs (MPI start-up included) on a 2-core machine shared "
            "with other jobs (under load); the model's b and c come from the CPU seconds; the 1000-rank rows are "
            "the model's projection on dedicated cores without network cost, not measurements"]
    os.makedirs(out_dir, exist_ok=True)
    write_csv(os.path.join(out_dir, "ci_vs_budget.csv"), head,
              ["part", "scheme", "dt", "budget", "replicas", "particle_steps", "mean", "ci95_half_width",
               "half_width_times_sqrt_n"], ci_rows)
    rows = []
    for (r, n) in keys:
        kind = "strong" if n == n_strong else ("weak" if (r, n) in ((1, n_weak), (2, 2 * n_weak)) else "budget series")
        rows.append(["measured", kind, r, n, times[(r, n)], cpu[(r, n)], model(r, n)])
    rows.append(["projection", "strong", P, budgets[-1], "", "", model(P, budgets[-1])])
    rows.append(["projection", "weak", P, P * n_weak, "", "", model(P, P * n_weak)])
    write_csv(os.path.join(out_dir, "scaling.csv"), head,
              ["kind", "scaling", "ranks", "budget", "wall_seconds", "cpu_seconds", "model_seconds"], rows)
    hw = [r for r in ci_rows if r[0] == "flat_x2"]
    summary = [
        ("strong_speedup_two", strong_speedup, "measured speedup on 2 ranks at a fixed budget (under load)", 3),
        ("weak_efficiency_two", weak_eff, "measured weak-scaling efficiency on 2 ranks (under load)", 3),
        ("model_startup_s", ta, "model: start-up seconds a (wall)", 3),
        ("model_serial_ns", tb * 1e9, "model: b, ns per particle-step of the per-cell budget N, repeated on every rank", 3),
        ("model_parallel_ns", tc * 1e9, "model: c, ns per particle-step of the per-cell budget N, shared by the ranks", 3),
        ("projected_strong_speedup", proj_strong, "projection (not measured): speedup on 1000 ranks at the largest budget", 3),
        ("projected_weak_efficiency", proj_weak, "projection (not measured): weak efficiency on 1000 ranks", 3),
        ("budget_min", budgets[0], "smallest budget of particle-steps per cell", 3),
        ("budget_max", budgets[-1], "largest budget of particle-steps per cell", 3),
        ("halfwidth_min_budget", hw[0][7], "95 % half-width of <x^2> (flat, BAOAB, dt 0.25) at the smallest budget", 3),
        ("halfwidth_max_budget", hw[-1][7], "95 % half-width of <x^2> (flat, BAOAB, dt 0.25) at the largest budget", 3),
    ]
    write_csv(os.path.join(out_dir, "summary.csv"), head, ["key", "value", "description", "digits"], summary)
    print(json.dumps({"times": {f"R{r}_N{n}": t for (r, n), t in times.items()},
                      "cpu": {f"R{r}_N{n}": t for (r, n), t in cpu.items()}, "a": ta, "b": tb, "c": tc,
                      "strong_speedup": strong_speedup, "weak_eff": weak_eff, "proj_strong": proj_strong,
                      "proj_weak": proj_weak}, indent=1))
    for r in ci_rows:
        print(r)


if __name__ == "__main__":
    main()
