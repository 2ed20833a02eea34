#!/usr/bin/env bash
# Builds the libFuzzer harnesses of tests/fuzz with clang (-fsanitize=fuzzer,address,undefined)
# into build-fuzz/ and runs each for a fixed number of inputs, starting from its committed seeds
# (tests/fuzz/seeds). A crash, leak, UB report or timeout fails the script; the input that did it
# is left in build-fuzz/findings/ (minimise it with `HARNESS -minimize_crash=1 FILE`, then add it
# as a regression test). FUZZ_RUNS scales every harness's count (default 1).
set -euo pipefail
cd "$(dirname "$0")/.."
CXX=${FUZZ_CXX:-clang++} cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DGRAVIFIX_FUZZ=ON \
  -DGRAVIFIX_BUILD_TESTS=OFF -DGRAVIFIX_BUILD_BENCH=OFF "$@" >/dev/null
cmake --build build-fuzz -j"$(nproc)" --target fuzz_harnesses
scale=${FUZZ_RUNS:-1}
mkdir -p build-fuzz/findings
# harness, seed folder, inputs per run: sized so that all of them take about a minute on one core.
while read -r harness seeds runs; do
  corpus=build-fuzz/corpus/$harness
  mkdir -p "$corpus"
  echo "fuzz: $harness, $((runs * scale)) inputs"
  build-fuzz/tests/fuzz/"$harness" -runs=$((runs * scale)) -max_len=4096 -timeout=10 -rss_limit_mb=2048 \
    -print_final_stats=1 -artifact_prefix=build-fuzz/findings/"$harness"- "$corpus" tests/fuzz/seeds/"$seeds" \
    2>build-fuzz/"$harness".log || { tail -40 build-fuzz/"$harness".log; exit 1; }
  grep -E "stat::number_of_executed_units|stat::peak_rss_mb" build-fuzz/"$harness".log | tr '\n' ' '; echo
done <<'LIST'
fuzz_ply_header ply 200000
fuzz_ply_reader ply 40000
fuzz_mapped_ply ply 40000
fuzz_status_string status 200000
fuzz_clean_simplify mesh 5000
fuzz_stl_reader stl 4000
fuzz_obj_reader obj 4000
LIST
