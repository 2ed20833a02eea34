#!/usr/bin/env bash
# The Python module's simplify against the C++ call on the same ~4M-face clean sample, one round
# of each in turn, ROUNDS times; prints each median and their ratio (docs/benchmarks.md).
# Needs a build with -DGRAVIFIX_BUILD_BENCH=ON -DGRAVIFIX_PYTHON=ON:
#   cmake --build build --target gravifix _gravifix bench_api_simplify
# usage: bench/python_simplify.sh [FACES] [TARGET] [ROUNDS]
set -euo pipefail
cd "$(dirname "$0")/.."
faces=${1:-4000000} target=${2:-100000} rounds=${3:-5}
work=${TMPDIR:-/tmp}/gravifix-bench-py
mkdir -p "$work"
ply=$work/sherd_${faces}.ply
[ -f "$ply" ] || build/gravifix sample "$ply" --faces "$faces" --clean >/dev/null
py=${PYTHON:-/usr/bin/python3}
for _ in $(seq "$rounds"); do
  build/bench/bench_api_simplify "$ply" "$target" 1
  PYTHONPATH=build/python "$py" bench/python_simplify.py "$ply" "$target" 1
done | tee "$work/times.txt"
median() { grep "^$1 " "$work/times.txt" | awk '{print $2}' | sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
c=$(median c++) p=$(median python)
echo "median c++ $c s, python $p s, python / c++ = $(echo "scale=4; $p / $c" | bc)"
