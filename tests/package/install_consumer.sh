#!/usr/bin/env bash
# Installs the build into a fresh prefix, checks what is there, then builds examples/ against the
# INSTALLED tree (not the build tree) and runs it on a generated sample.
# usage: install_consumer.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$(realpath "$1") src=$(realpath "$2")
work=$(mktemp -d "${TMPDIR:-/tmp}/gravifix-install.XXXXXX")
trap 'rm -rf "$work"' EXIT
prefix=$work/prefix
cmake --install "$build" --prefix "$prefix" >/dev/null
fail() { echo "install_consumer: $*" >&2; exit 1; }
for f in bin/gravifix include/gravifix/gravifix.hpp share/man/man1/gravifix.1; do
  [ -e "$prefix/$f" ] || fail "$f is not installed"
done
ls "$prefix"/lib*/libgravifix.so* >/dev/null 2>&1 || ls "$prefix"/lib/*/libgravifix.so* >/dev/null 2>&1 ||
  fail "libgravifix.so is not installed"
cfg=$(find "$prefix" -name gravifixConfig.cmake) && [ -n "$cfg" ] || fail "gravifixConfig.cmake is not installed"
[ -e "$(dirname "$cfg")/gravifixConfigVersion.cmake" ] || fail "gravifixConfigVersion.cmake is not installed"
# Only the public headers: no internal header (src/) may be needed or installed.
[ -z "$(find "$prefix/include" -name '*.hpp' ! -path '*/include/gravifix/*')" ] || fail "internal headers installed"
"$prefix/bin/gravifix" --version | grep -q "^gravifix " || fail "installed gravifix --version"
grep -q "memory-budget" "$prefix/share/man/man1/gravifix.1" || fail "the man page lacks the --help text"

# The consumer: nothing of the build tree on its paths.
cmake -S "$src/examples" -B "$work/example" -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$work/example" >/dev/null
if grep -rq "$build" "$work/example/CMakeCache.txt" "$work/example/CMakeFiles/clean_and_simplify.dir/link.txt"; then
  fail "the example was built against the build tree"
fi
"$prefix/bin/gravifix" sample "$work/sherd.ply" --faces 60000 >/dev/null
mkdir "$work/out"
"$work/example/clean_and_simplify" "$work/sherd.ply" "$work/out"
for l in 20K 5K; do [ -s "$work/out/level_$l.ply" ] || fail "the example did not write level_$l.ply"; done
"$prefix/bin/gravifix" diagnose "$work/out/level_5K.ply" >/dev/null
echo "install_consumer: ok"
