#!/usr/bin/env bash
# Installs dependencies, builds, and runs every test (unit, end-to-end, exact-oracle), then the
# fuzz harnesses and the unit suite under the sanitizers (docs/reliability.md).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh
cd build
# --no-tests=error: a build that made no test (a target renamed away) fails instead of passing.
ctest --output-on-failure --no-tests=error -j2
cd ..
# ---- fuzzing and sanitizers (docs/reliability.md): their own build folders ---------------------
scripts/fuzz.sh
scripts/test-sanitized.sh
# ---- end of fuzzing and sanitizers --------------------------------------------------------------
