#!/usr/bin/env bash
# Installs every build, test and benchmark dependency of gravifix from Debian's packages.
set -euo pipefail
pkgs=(build-essential cmake libboost-dev libboost-iostreams-dev libopenmesh-dev libtbb-dev libembree-dev catch2
      libpng-dev nlohmann-json3-dev
      libcgal-dev libmeshoptimizer-dev time parallel
      chromium python3  # the browser test of the report pages (ctest browser)
      slurmctld slurmd slurm-client munge  # the Slurm test (tests/slurm/): a one-node cluster
      clang libclang-rt-14-dev)  # libFuzzer and the sanitizer runtimes for clang (scripts/fuzz.sh)
missing=()
for p in "${pkgs[@]}"; do dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p"); done
if [ ${#missing[@]} -gt 0 ]; then
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO=sudo
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}"
fi
