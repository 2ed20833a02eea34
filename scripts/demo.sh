#!/usr/bin/env bash
# The main job on the built-in sample: installs dependencies, builds, writes a scan-like sample
# (a terracotta sherd, ~400K faces, with incisions, native holes and a few defects), diagnoses it
# with the exact self-intersection search, cleans it, simplifies the clean mesh to nested levels
# and measures each level's error.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh
mkdir -p sample
build/gravifix sample sample/sherd.ply --faces 400000
# diagnose exits 0 when the file was read; the sample's defects are reported, not an error.
build/gravifix diagnose --intersections --steps sample/sherd.ply
build/gravifix clean sample/sherd.ply
build/gravifix diagnose --intersections sample/sherd_clean.ply
build/gravifix simplify sample/sherd_clean.ply --targets 100000,50000
build/gravifix compare sample/sherd_clean.ply sample/sherd_50K.ply --heatmap sample/sherd_50K_error.ply
