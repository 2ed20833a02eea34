#!/usr/bin/env bash
# Runs the README's "Use as a library" code blocks as written: the cmake and cpp blocks built
# against an installed prefix, the python block against the installed module, both on a sample
# sherd.ply in their working folder.
# usage: readme_examples.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$(realpath "$1") src=$(realpath "$2")
work=$(mktemp -d "${TMPDIR:-/tmp}/gravifix-readme.XXXXXX")
trap 'rm -rf "$work"' EXIT
fail() { echo "readme_examples: $*" >&2; exit 1; }
# The fenced block of language $1 inside the README's "## Use as a library" section.
block() {
  awk -v lang="$1" '
    /^## / { inside = ($0 == "## Use as a library") }
    inside && $0 == "```" lang { take = 1; n++; next }
    take && $0 == "```" { take = 0; next }
    take && n == 1 { print }' "$src/README.md"
}
prefix=$work/prefix
cmake --install "$build" --prefix "$prefix" >/dev/null
mkdir "$work/app"
{ echo "cmake_minimum_required(VERSION 3.22)"; echo "project(app LANGUAGES CXX)"; block cmake; } > "$work/app/CMakeLists.txt"
block cpp > "$work/app/app.cpp"
[ -s "$work/app/app.cpp" ] && [ "$(wc -l < "$work/app/CMakeLists.txt")" -gt 2 ] || fail "no cmake/cpp block in the README"
block python > "$work/example.py"
[ -s "$work/example.py" ] || fail "no python block in the README"

cmake -S "$work/app" -B "$work/app/build" -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$work/app/build" >/dev/null
cd "$work"
"$prefix/bin/gravifix" sample sherd.ply --faces 200000 >/dev/null
"$work/app/build/app"
for l in 50K 10K; do [ -s "sherd_$l.ply" ] || fail "the C++ example wrote no sherd_$l.ply"; done

pydir=$(find "$prefix" -type d -name gravifix -path '*dist-packages*' | head -1)
[ -n "$pydir" ] || fail "the Python module is not installed (configure with -DGRAVIFIX_PYTHON=ON)"
PYTHONPATH=$(dirname "$pydir") ${PYTHON:-/usr/bin/python3} example.py
[ -s out/sherd_clean.ply ] || fail "the Python example wrote no out/sherd_clean.ply"
echo "readme_examples: ok"
