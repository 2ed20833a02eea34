#!/usr/bin/env bash
# Simplification on inputs the project did not number: the 4M-face sample and a 4.4M-face noisy
# refinement of the Stanford bunny (three midpoint subdivisions, normal noise of 5 % of the edge),
# each as made and as a shuffled copy (vertex and face order permuted, fixed seed), against
# meshoptimizer, CGAL's Lindstrom-Turk and OpenMesh in the same run, one process per peer (its own
# peak RSS); then the whole `gravifix simplify` process (read, simplify, check, measure, write) on
# each cleaned input.
# Usage: bench/simplify_orders.sh [SHARED_DATA_DIR] [RUNS]   (inputs go to a temporary folder)
# CGAL runs once per input (about two minutes each on 4M faces). PEERS="gravifix meshopt cgal
# openmesh" adds OpenMesh (about five minutes per input, one run); TARGET sets the vertex target.
set -euo pipefail
cd "$(dirname "$0")/.."
data=${1:-../shared/data}
runs=${2:-3}
b=build/bench
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
build/gravifix sample "$tmp/sample.ply" --faces 4000000 --clean >/dev/null
$b/mesh_variants refine "$data/stanford_bunny/reconstruction/bun_zipper.ply" "$tmp/refined.ply" --levels 3 >/dev/null
for m in sample refined; do $b/mesh_variants shuffle "$tmp/$m.ply" "$tmp/${m}_shuffled.ply" --seed 1 >/dev/null; done
median() { sort -g | awk '{a[NR]=$1} END {print (NR % 2) ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2}'; }
target=${TARGET:-100000}
printf '%-18s %-9s %10s %10s %10s %10s %10s\n' input peer "simplify_s" "cpu_s" "max_err_%" "mean_err_%" "peak_MiB"
for m in sample sample_shuffled refined refined_shuffled; do
  for peer in ${PEERS:-gravifix meshopt cgal}; do
    case $peer in openmesh|cgal) r=1 ;; *) r=$runs ;; esac
    out=$(for i in $(seq "$r"); do $b/bench_simplify --peer $peer --input "$tmp/$m.ply" --target $target | tail -1; done)
    s=$(echo "$out" | sed -E 's/.*\): ([0-9.]+) s,.*/\1/' | median)
    cpu=$(echo "$out" | sed -E 's/.*cpu ([0-9.]+) s.*/\1/' | median)
    e=$(echo "$out" | tail -1 | sed -E 's/.*max err ([0-9.]+) %, mean err ([0-9.]+) %.*/\1 \2/')
    rss=$(echo "$out" | sed -E 's/.*peak RSS ([0-9]+) MiB.*/\1/' | median)
    printf '%-18s %-9s %10s %10s %10s %10s %10s\n' "$m" "$peer" "$s" "$cpu" $e "$rss"
  done
  # The whole command on the cleaned input, against its own simplification time.
  build/gravifix clean "$tmp/$m.ply" -o "$tmp/${m}_clean.ply" >/dev/null || true
  out=$(for i in $(seq "$runs"); do
          rm -rf "$tmp/out"; mkdir "$tmp/out"
          /usr/bin/time -f "wall %e" build/gravifix simplify "$tmp/${m}_clean.ply" --targets 100000,50000 --out "$tmp/out" 2>&1 |
            grep -Eo "collapses in [0-9.]+ s|wall [0-9.]+" | tr '\n' ' '; echo
        done)
  w=$(echo "$out" | sed -E 's/.*wall ([0-9.]+).*/\1/' | median)
  s=$(echo "$out" | sed -E 's/.*collapses in ([0-9.]+) s.*/\1/' | median)
  echo "$m: gravifix simplify whole process ${w} s, of which simplification ${s} s"
done
