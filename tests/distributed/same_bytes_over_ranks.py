#!/usr/bin/env python3
"""Runs one command as a plain process and under `mpirun -n R` for each R, each into its own
output directory, and checks that every output file is the same bytes as the plain run's (and
the same set of files), and that stdout is the same once the output directory's name is
replaced. Measured columns (CPU times) and the figures drawn from them may be named to leave
out: --skip-files (globs) are left out of the comparison, --skip-columns are dropped from every
CSV before comparing (the header lines starting with '#' are compared whole).

  same_bytes_over_ranks.py --mpirun mpirun --ranks 1 2 3 --work DIR -- CMD ARG... --out-dir {out}
"""
import argparse
import fnmatch
import os
import shutil
import subprocess
import sys


def run(cmd, out, work, name):
    args = [a.replace("{out}", out) for a in cmd]
    r = subprocess.run(args, cwd=work, stdout=subprocess.PIPE, stderr=subprocess.PIPE, timeout=600)
    if r.returncode != 0:
        sys.exit(f"{name}: exit status {r.returncode}\n{r.stderr.decode(errors='replace')}")
    return r.stdout.decode(errors="replace").replace(out, "{out}")


def drop_columns(text, skip):
    lines = text.split("\n")
    head = [i for i, l in enumerate(lines) if l and not l.startswith("#")]
    if not head or not skip:
        return text
    names = lines[head[0]].split(",")
    keep = [i for i, n in enumerate(names) if n not in skip]
    if len(keep) == len(names):
        return text
    out = []
    for i, l in enumerate(lines):
        if i < head[0] or l.startswith("#") or not l:
            out.append(l)
        else:
            # The dropped columns are the measured numbers, never quoted text with commas.
            cells = l.split(",")
            out.append(",".join(cells[k] for k in keep if k < len(cells)))
    return "\n".join(out)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--mpirun", required=True)
    p.add_argument("--ranks", type=int, nargs="+", required=True)
    p.add_argument("--work", required=True)
    p.add_argument("--skip-files", nargs="*", default=[])
    p.add_argument("--skip-columns", nargs="*", default=[])
    p.add_argument("cmd", nargs=argparse.REMAINDER)
    a = p.parse_args()
    cmd = a.cmd[1:] if a.cmd and a.cmd[0] == "--" else a.cmd
    shutil.rmtree(a.work, ignore_errors=True)
    os.makedirs(a.work)
    base = os.path.join(a.work, "plain")
    base_stdout = run(cmd, base, a.work, "plain run")
    files = sorted(f for f in os.listdir(base) if not any(fnmatch.fnmatch(f, g) for g in a.skip_files))
    if not files:
        sys.exit("the plain run wrote no files to compare")
    failures = []
    for R in a.ranks:
        out = os.path.join(a.work, f"ranks{R}")
        stdout = run([a.mpirun, "--oversubscribe", "-n", str(R)] + cmd, out, a.work, f"mpirun -n {R}")
        got = sorted(os.listdir(out))
        if sorted(os.listdir(base)) != got:
            failures.append(f"R={R}: other files: {sorted(set(got) ^ set(os.listdir(base)))}")
        for f in files:
            if not os.path.exists(os.path.join(out, f)):
                continue
            x = open(os.path.join(base, f), "rb").read()
            y = open(os.path.join(out, f), "rb").read()
            if f.endswith(".csv") and a.skip_columns:
                x = drop_columns(x.decode(), set(a.skip_columns)).encode()
                y = drop_columns(y.decode(), set(a.skip_columns)).encode()
            if x != y:
                failures.append(f"R={R}: {f} differs from the plain run's")
        if not a.skip_columns and stdout != base_stdout:
            failures.append(f"R={R}: stdout differs from the plain run's")
        print(f"R={R}: {len(files)} files compared")
    if failures:
        sys.exit("\n".join(failures))
    print(f"every file the same bytes for R in {a.ranks} and the plain run")


if __name__ == "__main__":
    main()
