#!/usr/bin/env bash
# Installs gravifix's dependencies from Debian's packages.
#   scripts/install-deps.sh            everything: build, tests, Python module, packaging, benchmarks
#   scripts/install-deps.sh --runtime  only what building the gravifix command needs (the demo)
set -euo pipefail
runtime=(build-essential cmake libboost-dev libboost-iostreams-dev libtbb-dev libembree-dev help2man
         libpng-dev nlohmann-json3-dev)  # the report's PNG writer and log reader (src/report)
pkgs=("${runtime[@]}")
if [ "${1:-}" != "--runtime" ]; then
  # tests (CGAL is the exact oracle), the Python module and its tests, the benchmarks' peers,
  # and the tools of the scripts.
  pkgs+=(catch2 libcgal-dev python3-dev pybind11-dev python3-pybind11 python3-numpy python3-pytest
         libopenmesh-dev libmeshoptimizer-dev time parallel
         libtinyobjloader-dev libassimp-dev  # the OBJ readers bench/format_read measures ours against
         chromium python3  # the browser test of the report pages (ctest browser)
         slurmctld slurmd slurm-client munge  # the Slurm test (tests/slurm/): a one-node cluster
         clang libclang-rt-14-dev)  # libFuzzer and the sanitizer runtimes for clang (scripts/fuzz.sh)
fi
missing=()
for p in "${pkgs[@]}"; do dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p"); done
if [ ${#missing[@]} -gt 0 ]; then
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO=sudo
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}"
fi
