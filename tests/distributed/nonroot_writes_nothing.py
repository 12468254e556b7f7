#!/usr/bin/env python3
"""Runs a study as a plain process and under `mpirun -n R --oversubscribe`, and checks that the
ranks other than 0 create no file or directory: every rank gets its own empty TMPDIR, watched
with inotify while the run lasts (a rank > 0 must create nothing there, not even for a moment;
rank 0 may draw figures through temporaries but must leave its TMPDIR empty), Open MPI's own
session files go to a directory of their own, and the output directory, which lies elsewhere,
must end up holding exactly the plain run's files.

  nonroot_writes_nothing.py --mpirun mpirun --ranks 2 --work DIR -- CMD ARG... --out-dir {out}
"""
import argparse
import ctypes
import os
import shutil
import struct
import subprocess
import sys

IN_CREATE, IN_MOVED_TO = 0x100, 0x80

libc = ctypes.CDLL(None, use_errno=True)


class Watch:
    """The entries created in (or moved into) one directory while the watch lasts (inotify)."""

    def __init__(self, path):
        self.fd = libc.inotify_init1(os.O_NONBLOCK | os.O_CLOEXEC)
        if self.fd < 0 or libc.inotify_add_watch(self.fd, os.fsencode(path), IN_CREATE | IN_MOVED_TO) < 0:
            sys.exit(f"inotify on {path}: {os.strerror(ctypes.get_errno())}")

    def created(self):
        names = []
        while True:
            try:
                buf = os.read(self.fd, 65536)
            except BlockingIOError:
                break
            i = 0
            while i < len(buf):
                _, _, _, n = struct.unpack_from("iIII", buf, i)
                names.append(buf[i + 16 : i + 16 + n].rstrip(b"\0").decode(errors="replace"))
                i += 16 + n
        os.close(self.fd)
        return names


def run(args, env, name):
    r = subprocess.run(args, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, timeout=600)
    if r.returncode != 0:
        sys.exit(f"{name}: exit status {r.returncode}\n{r.stderr.decode(errors='replace')}")


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--mpirun", required=True)
    p.add_argument("--ranks", type=int, default=2)
    p.add_argument("--work", required=True)
    p.add_argument("cmd", nargs=argparse.REMAINDER)
    a = p.parse_args()
    cmd = a.cmd[1:] if a.cmd and a.cmd[0] == "--" else a.cmd
    if a.ranks < 2:
        sys.exit("--ranks must be at least 2: the test is about the ranks other than 0")
    shutil.rmtree(a.work, ignore_errors=True)
    dirs = {k: os.path.join(a.work, k) for k in ("tmp", "ompi", "results")}
    for d in dirs.values():
        os.makedirs(d)
    env = dict(os.environ)

    plain = os.path.join(dirs["results"], "plain")
    run([c.replace("{out}", plain) for c in cmd], env, "plain run")
    expected = sorted(os.listdir(plain))

    rank_tmp = [os.path.join(dirs["tmp"], f"rank{r}") for r in range(a.ranks)]
    for d in rank_tmp:
        os.makedirs(d)
    watches = [Watch(d) for d in rank_tmp]
    out = os.path.join(dirs["results"], "mpi")
    env["OMPI_MCA_orte_tmpdir_base"] = dirs["ompi"]  # Open MPI's session directory: not the ranks' TMPDIR
    # Each rank's TMPDIR is its own, set from the rank Open MPI gives it, so a file can be traced to its rank.
    wrapper = ["/bin/sh", "-c", 'TMPDIR="$0/rank$OMPI_COMM_WORLD_RANK" exec "$@"', dirs["tmp"]]
    run([a.mpirun, "--oversubscribe", "-n", str(a.ranks)] + wrapper + [c.replace("{out}", out) for c in cmd], env,
        f"mpirun -n {a.ranks}")

    failures = []
    for r, (d, w) in enumerate(zip(rank_tmp, watches)):
        created, left = w.created(), sorted(os.listdir(d))
        if r > 0 and created:
            failures.append(f"rank {r} created {sorted(set(created))} in its TMPDIR")
        if left:
            failures.append(f"rank {r} left {left} in its TMPDIR")
    got = sorted(os.listdir(out))
    if got != expected:
        failures.append(f"the output directory holds other files than the plain run's: {sorted(set(got) ^ set(expected))}")
    if sorted(os.listdir(dirs["results"])) != ["mpi", "plain"]:
        failures.append(f"something besides the output directories appeared: {sorted(os.listdir(dirs['results']))}")
    if failures:
        sys.exit("\n".join(failures))
    print(f"R={a.ranks}: ranks 1..{a.ranks - 1} created nothing in their TMPDIR; {len(got)} files in the output "
          "directory, the plain run's")


if __name__ == "__main__":
    main()
