#!/usr/bin/env bash
# Installs dependencies, builds, and runs every test (unit, end-to-end, exact-oracle, public API,
# Python module, installed tree, Debian package), then the fuzz harnesses and the unit suite
# under the sanitizers (docs/reliability.md).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
# Explicit: a build folder configured by the demo has the tests off.
scripts/build.sh -DGRAVIFIX_BUILD_TESTS=ON -DGRAVIFIX_PYTHON=ON
cd build
# --no-tests=error: a build that made no test (a target renamed away) fails instead of passing.
ctest --output-on-failure --no-tests=error -j2
cd ..
# ---- fuzzing and sanitizers (docs/reliability.md): their own build folders ---------------------
scripts/fuzz.sh
scripts/test-sanitized.sh
# ---- end of fuzzing and sanitizers --------------------------------------------------------------
