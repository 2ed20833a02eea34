#!/usr/bin/env bash
# The unit suite built Debug (asserts on) with AddressSanitizer + UndefinedBehaviorSanitizer, in
# build-asan/, every report fatal. The heavy end-to-end tags (SANITIZED_SKIP) are left out: under
# -O0 and the sanitizers they take most of an hour on two cores, and they run in the Release
# suite; docs/reliability.md has the times.
set -euo pipefail
cd "$(dirname "$0")/.."
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=Debug -DGRAVIFIX_SANITIZE=ON -DGRAVIFIX_BUILD_BENCH=OFF "$@" >/dev/null
cmake --build build-asan -j"$(nproc)" --target gravifix gravifix_tests gravifix_oracle_tests
cd build-asan
# detect_leaks: TBB's and Embree's worker threads keep their allocations to the exit by design.
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=0:abort_on_error=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
# Only the suite built here (the unit entries and the oracle): the package, API, Python, browser
# and Slurm entries belong to the Release build and its targets.
ctest --output-on-failure --no-tests=error -j2 -R '^(unit\.|oracle$)' -E "${SANITIZED_SKIP:-^unit\.(batch|run|real|determinism)$}"
