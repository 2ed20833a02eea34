#!/usr/bin/env bash
# The cost of the vertex attributes in `run`: the same scan with and without normals and two
# float scalar fields (bench/add_vertex_fields), one run each at the default budget, wall time and
# peak RSS (GNU time). Usage: bench/attributes_run.sh GRAVIFIX ADD_VERTEX_FIELDS SCAN.ply WORKDIR
# (the 27M sample: gen_scan's 27M-face scan; WORKDIR needs about 2x the scan's size free).
set -euo pipefail
bin=$(readlink -f "$1"); add=$(readlink -f "$2"); scan=$(readlink -f "$3"); work=$4
mkdir -p "$work"
attributed="$work/$(basename "${scan%.ply}")_attr.ply"
[ -f "$attributed" ] || "$add" "$scan" "$attributed"
for input in "$scan" "$attributed"; do
  name=$(basename "${input%.ply}")
  rm -rf "$work/$name.out"; mkdir -p "$work/$name.out"
  /usr/bin/time -f "%e %M %U %S" -o "$work/$name.time" "$bin" run "$input" --out "$work/$name.out" --quiet >/dev/null
  read -r seconds kib user sys < "$work/$name.time"
  echo "$name: $(stat -c %s "$input") bytes, run ${seconds} s (CPU ${user} + ${sys} s), peak RSS $((kib / 1024)) MiB," \
       "status $(cat "$work/$name.out/$name.status")"
done
