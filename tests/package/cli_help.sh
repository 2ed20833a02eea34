#!/usr/bin/env bash
# `gravifix --version`, `help`, `help COMMAND`, `COMMAND --help`; and every option the commands'
# parsers accept appears in some command's help text, so the help (and the man page made from it)
# cannot silently fall behind the parsers. The options are the string literals of src/cli/*.cpp
# that are option names: each command declares its options so (src/cli/args.hpp).
# usage: cli_help.sh GRAVIFIX SOURCE_DIR
set -euo pipefail
gfx=$1 src=$2
fail() { echo "cli_help: $*" >&2; exit 1; }
v=$("$gfx" --version)
echo "$v" | grep -Eq "^gravifix [0-9]+\.[0-9]+\.[0-9]+$" || fail "--version first line: $v"
echo "$v" | grep -Eq "^git revision [0-9a-f]{7,}(-dirty)?$|^git revision unknown$" || fail "--version revision: $v"
echo "$v" | grep -Eq "^built with Embree [0-9.]+, TBB [0-9.]+, Boost [0-9.]+$" || fail "--version libraries: $v"
"$gfx" --help | grep -q "^usage: gravifix <command>" || fail "--help"
all=""
for cmd in diagnose clean simplify run batch merge report compare sample; do
  h=$("$gfx" help "$cmd") || fail "help $cmd exits non-zero"
  echo "$h" | grep -q "^usage: gravifix $cmd" || fail "help $cmd: no usage line"
  [ "$("$gfx" "$cmd" --help)" = "$h" ] || fail "$cmd --help differs from help $cmd"
  all+="$h"$'\n'
done
if "$gfx" help nosuchcommand >/dev/null 2>&1; then fail "help of an unknown command exits 0"; fi
missing=""
opts=$(grep -ohE '"-[-a-z]+"' "$src"/src/cli/*.cpp | tr -d '"' | sort -u)
[ "$(wc -w <<<"$opts")" -ge 30 ] || fail "found only $(wc -w <<<"$opts") option names in src/cli/*.cpp: the pattern no longer matches how options are declared"
for opt in $opts; do
  case $opt in --help|-h|--version) continue;; esac  # main.cpp's own, in the usage text
  grep -qE -- "(^|[ ,])$opt([ ,=]|$)" <<<"$all" || missing+=" $opt"
done
[ -z "$missing" ] || fail "options accepted but missing from every help text:$missing"
echo "cli_help: ok"
