#!/usr/bin/env bash
# The scale benchmark of `gravifix run` (docs/benchmarks.md): for each size, a scan-like mesh
# with defects is generated straight to disk (bench/gen_scan), then `gravifix run` processes it at
# the default memory budget (clean + 1M/100K/50K levels + errors), measured with /usr/bin/time -v.
# In the same script, the in-core reference on one size: OpenMesh read_mesh + Decimater to 100K
# (bench/ref_openmesh; no cleaning at all). Writes bench-results/run_scale.csv, one line per
# stage per run in bench-results/run_scale_stages.csv, the largest size of the run's output folder
# (the chunk files and the outputs, sampled every 2 s) per run in bench-results/run_scale_disk.csv,
# and the plot bench-results/run_scale.png.
# Usage: bench/run_scale.sh [SIZES (default "4000000 27000000 60000000")] [REFERENCE_SIZE (27000000;
# "none" skips the 15-minute reference)]
# The large rows: bench/run_scale.sh "27000000 60000000 100000000 200000000" none (the 200M scan
# is 4.2 GB; each generated scan is deleted after its run unless KEEP_INPUTS=1).
# Needs about 4x the largest PLY in free disk under $WORK (default /tmp/gravifix-scale).
set -euo pipefail
cd "$(dirname "$0")/.."
sizes=${1:-"4000000 27000000 60000000"}
ref_size=${2:-27000000}
work=${WORK:-/tmp/gravifix-scale}
out=bench-results
mkdir -p "$work" "$out"
# The plot and the arithmetic need two packages the build does not.
for p in python3-matplotlib bc; do
  dpkg -s "$p" > /dev/null 2>&1 || { SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO=sudo; $SUDO apt-get install -y -qq "$p"; }
done
csv=$out/run_scale.csv
stages=$out/run_scale_stages.csv
disk=$out/run_scale_disk.csv
echo "size_faces,wall_s,cpu_s,peak_rss_mb,label" > "$csv"
echo "size_faces,routine,seconds,peak_rss_mb" > "$stages"
echo "size_faces,input_mb,output_folder_peak_mb,peak_over_input" > "$disk"
measure() {  # measure LABEL SIZE CMD... : appends a CSV row from /usr/bin/time -v
  local label=$1 size=$2
  shift 2
  /usr/bin/time -v "$@" > "$work/last.out" 2> "$work/last.time" || { cat "$work/last.time" >&2; return 1; }
  local wall user sys rss
  wall=$(awk -F': ' '/Elapsed/ {n=split($2,a,":"); s=0; for(i=1;i<=n;i++) s=s*60+a[i]; print s}' "$work/last.time")
  user=$(awk -F': ' '/User time/ {print $2}' "$work/last.time")
  sys=$(awk -F': ' '/System time/ {print $2}' "$work/last.time")
  rss=$(awk -F': ' '/Maximum resident/ {printf "%.0f", $2/1024}' "$work/last.time")
  echo "$size,$wall,$(echo "$user + $sys" | bc),$rss,$label" >> "$csv"
  echo "$label $size faces: wall $wall s, cpu $(echo "$user + $sys" | bc) s, peak RSS $rss MiB"
}
for n in $sizes; do
  ply=$work/scan_$n.ply
  [ -f "$ply" ] || build/bench/gen_scan "$ply" --faces "$n" --defects > /dev/null
  rm -rf "$work/out_$n" && mkdir -p "$work/out_$n"
  # The temporary chunk files go next to the output: the folder's size, sampled while it runs.
  (while :; do du -sb "$work/out_$n" 2> /dev/null | cut -f1; sleep 2; done) > "$work/du_$n" &
  sampler=$!
  measure "gravifix run" "$n" build/gravifix run "$ply" --out "$work/out_$n" --quiet
  kill "$sampler"
  cat "$work/last.out"
  in_bytes=$(stat -c %s "$ply")
  du_peak=$(sort -n "$work/du_$n" | tail -1)
  echo "$n,$((in_bytes / 1048576)),$((du_peak / 1048576)),$(echo "scale=2; $du_peak / $in_bytes" | bc)" >> "$disk"
  # Per-stage times and the peak RSS reached by each (from the run's JSON lines).
  grep '"routine"' "$work/out_$n/scan_$n.log.jsonl" | grep -v '"routine": "cluster"' |
    sed -E 's/.*"routine": "([^"]*)", "seconds": ([0-9.e+-]*), "peak_rss_bytes": ([0-9]*).*/\1,\2,\3/' |
    awk -F, -v n="$n" '{printf "%s,%s,%s,%.0f\n", n, $1, $2, $3/1048576}' >> "$stages"
  if [ "$n" = "$ref_size" ]; then
    measure "OpenMesh read + Decimater (in core; no cleaning)" "$n" \
      build/bench/ref_openmesh "$ply" "$work/ref_$n.ply" 100000
    cat "$work/last.out"
  fi
  rm -rf "$work/out_$n"
  [ "${KEEP_INPUTS:-0}" = 1 ] || rm -f "$ply"
done
python3 bench/plot_scale.py "$csv" -o "$out/run_scale.png" --title "gravifix run: 2 cores, default budget (768 MiB)" \
  --reference "OpenMesh read + Decimater (in core; no cleaning)" || echo "(no plot: see the message above)"
echo "results: $csv, $stages, $disk, $out/run_scale.png"
