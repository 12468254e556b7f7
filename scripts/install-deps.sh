#!/usr/bin/env bash
# Installs every Debian package cwm needs. Idempotent: apt-get skips what is there.
# Each package is here for a reason:
#   build-essential cmake          C++20 toolchain (g++ 12) and CMake >= 3.25
#   libeigen3-dev                  dense linear algebra, batched as matrices
#   libceres-dev                   ceres::Jet forward-mode AD and the least-squares fits
#   libsundials-dev                CVODE / ARKODE reference solutions
#   libboost-dev                   Boost.Odeint (header-only) reference solutions
#   libboost-iostreams-dev         required by gnuplot-iostream
#   libgnuplot-iostream-dev gnuplot-nox   figures drawn from the study CSVs
#   nlohmann-json3-dev             safetensors headers, configs
#   libcli11-dev                   command lines
#   librandom123-dev               Philox counter-based generator (thread-count independent)
#   libgtest-dev libgmock-dev      tests; libbenchmark-dev: benchmarks
#   pybind11-dev python3-numpy python3-pytest   the Python module `cwm` (lib/python) and its tests,
#                                  for Debian's /usr/bin/python3
#   clang-14 libclang-rt-14-dev    scripts/fuzz.sh: the libFuzzer targets (tests/fuzz) with ASan and UBSan.
#                                  -fsanitize=fuzzer links libclang_rt.fuzzer from libclang-rt-14-dev (which
#                                  clang-14 only recommends), as do the sanitizers; libfuzzer-14-dev (the
#                                  standalone libFuzzer.a) is not needed
#   libopenmpi-dev openmpi-bin     Open MPI (-DCWM_MPI): studies, `cwm compare` and training over ranks (lib/distributed)
#   numdiff                        scripts/check-results.sh: a re-run's CSVs against the committed ones, within tolerances
#   texlive-* latexmk              the paper (pdflatex; bibtex and natbib come with these)
set -euo pipefail
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
PKGS=(build-essential cmake ninja-build git pkg-config
      libeigen3-dev libceres-dev libsundials-dev libboost-dev libboost-iostreams-dev
      libgnuplot-iostream-dev gnuplot-nox nlohmann-json3-dev libcli11-dev librandom123-dev
      libgtest-dev libgmock-dev libbenchmark-dev numdiff
      clang-14 libclang-rt-14-dev
      pybind11-dev python3-dev python3-numpy python3-pytest
      libopenmpi-dev openmpi-bin)
if [ "${CWM_WITH_PAPER:-1}" = "1" ]; then
  PKGS+=(texlive-latex-recommended texlive-latex-extra texlive-science texlive-fonts-recommended latexmk)
fi
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
