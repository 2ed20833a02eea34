#!/usr/bin/env bash
# Peak RSS and wall time of `gravifix diagnose` on a generated scan-like mesh of N triangles
# (default 27M), without and with --intersections. Usage: bench/diagnose_rss.sh [FACES] [DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
faces=${1:-27000000}
dir=${2:-${TMPDIR:-/tmp}}
file="$dir/gravifix-bench-$faces.ply"
[ -f "$file" ] || build/gravifix sample "$file" --faces "$faces" >/dev/null
ls -l "$file" | awk '{printf "input: %s, %.0f MB\n", $9, $5/1e6}'
for flags in "" "--intersections"; do
  /usr/bin/time -f "%e s wall, %U s user, %M KiB peak RSS" build/gravifix diagnose $flags --steps "$file" \
    > "$dir/diag.out" 2> "$dir/diag.time" || true
  echo "diagnose $flags: $(tail -1 "$dir/diag.time")"
  grep -A3 "^steps" "$dir/diag.out" | tail -1
done
