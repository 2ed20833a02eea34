#!/usr/bin/env bash
# The report pages in a real browser (ctest `browser`): a small batch with --report (two samples
# named so that their path order is not their face order, and one unreadable file), then
# check_pages.py loads a model's page (written by `run --report`) and the batch page in headless
# Chromium. Fails, never skips, when chromium or python3 is missing.
# usage: browser_test.sh GRAVIFIX_BINARY WORK_DIR
set -euo pipefail
gfx=$1
work=$2
here=$(cd "$(dirname "$0")" && pwd)
command -v python3 >/dev/null || { echo "FAIL: python3 is not installed (scripts/install-deps.sh installs it)" >&2; exit 1; }
rm -rf "$work"
mkdir -p "$work/in"
"$gfx" sample "$work/in/a_large.ply" --faces 60000 >/dev/null
"$gfx" sample "$work/in/b_small.ply" --faces 20000 >/dev/null
printf 'ply\nformat ascii 1.0\nelement vertex 2\n' > "$work/in/c_broken.ply"
rc=0
"$gfx" batch "$work/in" --out "$work/out" --report --quiet --targets 5000 --min-vertices 1000 >/dev/null || rc=$?
# 4: the summary and pages were written, and one model (the broken file) failed, as it should.
[ "$rc" -eq 4 ] || { echo "FAIL: batch exit code $rc, expected 4 (one unreadable model)" >&2; exit 1; }
python3 "$here/check_pages.py" --screenshots "$work/screenshots" \
  "$work/out/a_large/a_large_report.html" --sort-table "$work/out/report.html"
