#!/usr/bin/env bash
# The main job on the built-in sample: installs what building the command needs, builds only the
# gravifix command (no tests, no benchmarks), writes a scan-like sample (a terracotta sherd,
# ~400K faces, with incisions, native holes and a few defects) and runs `gravifix run` on it
# (diagnose, clean, nested levels, log and status string, and the visual report), then checks
# the clean mesh and one level's error with the independent commands.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh --runtime
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DGRAVIFIX_BUILD_TESTS=OFF >/dev/null
cmake --build build -j"$(nproc)" --target gravifix
mkdir -p sample
build/gravifix sample sample/sherd.ply --faces 400000
# The whole pipeline: diagnose, clean, simplify, report, in bounded memory (docs/run.md), and its
# visual report: sample/sherd_report.html with the pictures in sample/report/ (docs/cli.md, `report`;
# 640x480 here to keep the demo's pictures small; README shows sample/report/sherd_clean_back.png).
build/gravifix run sample/sherd.ply --out sample --targets 100000,50000 --report --report-size 640x480
# An independent look at the results: the clean mesh's diagnosis and the 50K level's error map.
build/gravifix diagnose --intersections sample/sherd_clean.ply
build/gravifix compare sample/sherd_clean.ply sample/sherd_50K.ply --heatmap sample/sherd_50K_error.ply
echo "report: $(pwd)/sample/sherd_report.html"
