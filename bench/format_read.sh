#!/usr/bin/env bash
# STL and OBJ read cost against PLY's on one generated scan (docs/formats.md): builds nothing;
# needs build/bench/gen_scan and build/bench/format_read (-DGRAVIFIX_BUILD_BENCH=ON, with Debian's
# libtinyobjloader-dev and libassimp-dev). Each reader runs in its own process, twice, on files
# warmed in the page cache; assimp once (it holds about 7 GB at 27M faces).
# usage: bench/format_read.sh [FACES (default 27000000)] [WORK_DIR (default /tmp/gravifix-format-read)]
set -euo pipefail
faces=${1:-27000000}
work=${2:-/tmp/gravifix-format-read}
bin=$(cd "$(dirname "$0")/.." && pwd)/build/bench
mkdir -p "$work"
cd "$work"
[ -f scan.ply ] || "$bin"/gen_scan scan.ply --faces "$faces" >/dev/null
[ -f scan.obj ] || "$bin"/format_read export scan.ply scan
for f in scan.ply scan.stl scan.obj; do cat "$f" >/dev/null; done
echo "load $(cut -d' ' -f1-3 /proc/loadavg)"
for round in 1 2; do
  "$bin"/format_read gravifix scan.ply
  "$bin"/format_read convert scan.stl
  "$bin"/format_read gravifix scan.stl
  "$bin"/format_read convert scan.obj
  "$bin"/format_read gravifix scan.obj
  "$bin"/format_read tinyobj scan.obj
done
"$bin"/format_read assimp scan.obj
echo "load $(cut -d' ' -f1-3 /proc/loadavg)"
