#!/usr/bin/env bash
# The main job on the built-in sample: installs dependencies, builds, writes the scan-like sample,
# diagnoses it (with the exact self-intersection search) and cleans it.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh
mkdir -p sample
build/gravifix sample sample/sherd.ply
# diagnose exits 0 when the file was read; the sample's defects are reported, not an error.
build/gravifix diagnose --intersections --steps sample/sherd.ply
build/gravifix clean sample/sherd.ply
build/gravifix diagnose --intersections sample/sherd_clean.ply
