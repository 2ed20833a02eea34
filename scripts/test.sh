#!/usr/bin/env bash
# Installs dependencies, builds, and runs every test (unit, end-to-end, exact-oracle, public API,
# Python module, installed tree, Debian package).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
# Explicit: a build folder configured by the demo has the tests off.
scripts/build.sh -DGRAVIFIX_BUILD_TESTS=ON -DGRAVIFIX_PYTHON=ON
cd build
ctest --output-on-failure -j2
