#!/usr/bin/env bash
# Runs bench_simplify for every peer on the same inputs, one process each (own peak RSS).
# Usage: bench/simplify_peers.sh [SHARED_DATA_DIR] [--large]
# --large adds the 17M-face sample to 1M vertices (OpenMesh alone takes about ten minutes there).
# cgal is CGAL's Lindstrom-Turk (full edge collapses to new positions: the accuracy reference).
set -euo pipefail
cd "$(dirname "$0")/.."
data=${1:-../shared/data}
large=${2:-}
for peer in gravifix meshopt cgal openmesh; do
  if [ -f "$data/stanford_bunny/reconstruction/bun_zipper.ply" ]; then
    build/bench/bench_simplify --peer $peer --input "$data/stanford_bunny/reconstruction/bun_zipper.ply" --target 10000
  fi
  build/bench/bench_simplify --peer $peer --faces 4000000 --target 100000
  if [ "$large" = "--large" ]; then
    build/bench/bench_simplify --peer $peer --faces 17000000 --target 1000000
  fi
done
