#!/usr/bin/env bash
# The Slurm job scripts (scripts/slurm/) on a real one-node Slurm started here, as ctest's `slurm`:
#   tests/slurm/test_slurm_batch.sh GRAVIFIX_BINARY SOURCE_DIR SHARED_DATA_DIR
# On a mixed collection (real scans from SHARED_DATA_DIR, models made by `gravifix sample`, a
# truncated and an empty file, a point cloud, nested folders) it checks:
#  1. submit.sh's array of 3 tasks + merge: the merged table is byte for byte the one-process
#     `gravifix batch` table (--no-timings), every model in exactly one shard, the outputs the same;
#  2. scancel of the running task that has the largest model: merge refuses (exit 5, the shard
#     named), no output under a final name without its record; the same index resubmitted: the
#     outputs byte-identical to the uninterrupted run, no temporary file left;
#  3. a task whose memory request is below the plan, or below its --memory-budget, is refused by
#     gravifix before any work, with the reason in its log.
# Where Slurm cannot start (not root, packages missing) it fails, saying so. Every wait is bounded,
# and the cluster is stopped on every exit (GRAVIFIX_SLURM_TEST_KEEP=1 keeps the folders to look at).
set -euo pipefail

[ $# -eq 3 ] || { echo "usage: $0 GRAVIFIX_BINARY SOURCE_DIR SHARED_DATA_DIR" >&2; exit 2; }
gravifix=$(realpath "$1") src=$(realpath "$2") shared=$3
fail() { echo "FAIL: $*" >&2; exit 1; }
note() { echo "-- $*"; }

[ "$(id -u)" -eq 0 ] || fail "Slurm cannot start: the local cluster needs root (its daemons run as root)"
for b in munged slurmctld slurmd sbatch squeue scancel scontrol; do
  command -v "$b" >/dev/null || fail "Slurm cannot start: $b is missing (scripts/install-deps.sh installs slurmctld, slurmd, slurm-client, munge)"
done

work=$(mktemp -d /tmp/gravifix-slurm-test.XXXXXX)
chmod 0755 "$work"  # munged's socket lies under it, and must be reachable by all
cluster=$work/cluster
cleanup() {
  "$src/scripts/slurm/local-cluster.sh" stop "$cluster" >/dev/null 2>&1 || true
  [ -n "${GRAVIFIX_SLURM_TEST_KEEP:-}" ] && echo "kept $work" >&2 || rm -rf "$work"
}
trap cleanup EXIT
trap 'exit 130' INT TERM HUP

note "starting a one-node Slurm in $cluster"
timeout 90 "$src/scripts/slurm/local-cluster.sh" start "$cluster" >/dev/null ||
  fail "Slurm cannot start: local-cluster.sh start failed (logs: $(tail -n 5 "$cluster"/log/*.log 2>/dev/null))"
export SLURM_CONF=$cluster/slurm.conf

# gravifix on PATH, as submit.sh wants it.
mkdir -p "$work/bin"
ln -s "$gravifix" "$work/bin/gravifix"
export PATH=$work/bin:$PATH

# --- the collection --------------------------------------------------------------------------------
in=$work/in
mkdir -p "$in/real/nested" "$in/made"
if [ -f "$shared/README.md" ]; then
  # Linked, never copied (the scans' terms forbid copies): batch reads through the links.
  ln -s "$shared/3dhop/gargo.ply" "$in/real/gargo.ply"
  ln -s "$shared/meshlab_sample/many_small_holes.ply" "$in/real/many_small_holes.ply"
  ln -s "$shared/meshlab_sample/laurana500.ply" "$in/real/laurana500.ply"  # ascii
  ln -s "$shared/meshlab_sample/screwdriver.ply" "$in/real/nested/screwdriver.ply"
  ln -s "$shared/stanford_bunny/reconstruction/bun_zipper_res3.ply" "$in/real/nested/bun_zipper_res3.ply"
  head -c 30000 "$shared/3dhop/gargo.ply" >"$in/made/truncated.ply"
else
  echo "WARNING: $shared absent: the real scans are replaced by generated samples" >&2
  for f in 50000 3500 13000; do "$gravifix" sample "$in/real/s$f.ply" --faces "$f" >/dev/null; done
  head -c 30000 "$in/real/s50000.ply" >"$in/made/truncated.ply"
fi
"$gravifix" sample "$in/made/big300k.ply" --faces 300000 >/dev/null  # the one a task is killed in
"$gravifix" sample "$in/made/s20k.ply" --faces 20000 >/dev/null
"$gravifix" sample "$in/made/s5k.ply" --faces 5000 --clean >/dev/null
cp "$src/tests/data/point_cloud.ply" "$in/made/point_cloud.ply"
: >"$in/made/empty.ply"
models=$(find -L "$in" -iname '*.ply' | wc -l)

# --threads 1 everywhere: `run` on the 300K-face sample cleans differently with 1 and 2 threads (a
# determinism bug of `run`, not of the scheduling under test), and the reference runs 2 jobs at once.
opts=(--targets 1000 --min-vertices 1000 --no-timings --memory-budget 1G --threads 1 --quiet)
task_mem="--cpus-per-task=1 --mem=1200M"  # the 1G budget and the batch's 64 MiB fit

# --- the reference: one process ----------------------------------------------------------------------
note "reference: one gravifix batch over $models models"
ref=$work/ref
set +e
timeout 120 "$gravifix" batch "$in" --out "$ref" --jobs 2 "${opts[@]}" >"$work/ref.out" 2>&1
rc=$?
set -e
[ $rc -eq 4 ] || fail "reference batch exited $rc, expected 4 (the truncated and empty files fail): $(cat "$work/ref.out")"

# Waits (bounded) until job $1 has left the queue, then prints its state (COMPLETED, FAILED, ...).
wait_job() {
  local id=$1 limit=${2:-150} i
  for ((i = 0; i < limit * 2; i++)); do
    [ -z "$(squeue -h -j "$id" -o %i 2>/dev/null)" ] && break
    sleep 0.5
  done
  [ -z "$(squeue -h -j "$id" -o %i 2>/dev/null)" ] || { squeue >&2; fail "job $id still queued or running after $limit s"; }
  scontrol -o show job "$id" | grep -o 'JobState=[A-Z_]*' | head -n 1 | cut -d= -f2
}

# The outputs that must be byte-identical between two runs: meshes, status strings, summaries.
outputs_digest() {
  (cd "$1" && find . -path ./.slurm-logs -prune -o -type f \( -name '*.ply' -o -name '*.status' \) -print |
    LC_ALL=C sort | xargs -r sha256sum)
}

# No half-done work: no temporary names anywhere, nothing in .batch-work but the shards' locks.
check_no_temporaries() {
  local left
  left=$(find "$1" -path "$1/.slurm-logs" -prune -o \( -name '*.tmp.*' -o -name '*.gravifix-run*' \) -print)
  [ -z "$left" ] || fail "temporary files left in $1: $left"
  left=$(find "$1/.batch-work" -mindepth 1 ! -name '*.lock' 2>/dev/null)
  [ -z "$left" ] || fail "work files left in $1/.batch-work: $left"
}

# --- 1. the array and the merge ---------------------------------------------------------------------
note "1. submit.sh: 3 tasks and the merge"
out1=$work/out1
merge1=$(GRAVIFIX_SBATCH_OPTIONS=$task_mem "$src/scripts/slurm/submit.sh" "$in" "$out1" 3 "${opts[@]}" | tail -n 1)
[[ "$merge1" =~ ^[0-9]+$ ]] || fail "submit.sh's last line is not a job id: \"$merge1\""
state=$(wait_job "$merge1")
[ "$state" = COMPLETED ] || fail "merge job $merge1 ended $state: $(cat "$out1"/.slurm-logs/* 2>/dev/null)"
cmp "$out1/summary.csv" "$ref/summary.csv" || fail "the merged summary.csv differs from the one-process batch's"
cmp "$out1/summary.json" "$ref/summary.json" || fail "the merged summary.json differs from the one-process batch's"
rows=$(($(wc -l <"$ref/summary.csv") - 1))
[ "$rows" -eq "$models" ] || fail "the summary has $rows rows for $models models"
# Every model in exactly one shard: the plans are disjoint and cover the collection, and so are the
# shard summaries' rows.
planned=$(cat "$out1"/summary.shard-*-of-3.plan | grep -v -e '^fingerprint ' -e '^models ' | LC_ALL=C sort)
[ "$(echo "$planned" | uniq -d)" = "" ] || fail "a model is in two shards' plans: $(echo "$planned" | uniq -d)"
[ "$(echo "$planned" | wc -l)" -eq "$models" ] || fail "the shards' plans hold $(echo "$planned" | wc -l) of $models models"
summarised=0
for i in 0 1 2; do summarised=$((summarised + $(wc -l <"$out1/summary.shard-$i-of-3.csv") - 1)); done
[ "$summarised" -eq "$models" ] || fail "the shard summaries hold $summarised rows for $models models"
[ "$(cut -d= -f2 <<<"$(grep -h '^fingerprint' "$out1"/summary.shard-*-of-3.plan | sort -u | wc -l)")" -eq 1 ] ||
  fail "the tasks computed different splits"
[ "$(outputs_digest "$out1")" = "$(outputs_digest "$ref")" ] || fail "the array's outputs differ from the one-process batch's"
check_no_temporaries "$out1"

# --- 2. scancel of a running task, then the same index again -------------------------------------------
note "2. scancel of the task running big300k.ply, then its index again"
out2=$work/out2
big_shard=$("$gravifix" batch --plan "$in" --shard 0/2 "${opts[@]}" | awk '$1 == "made/big300k.ply" { print $6 }')
[[ "$big_shard" =~ ^[01]$ ]] || fail "batch --plan did not give big300k.ply a shard of 2"
merge2=$(GRAVIFIX_SBATCH_OPTIONS=$task_mem "$src/scripts/slurm/submit.sh" "$in" "$out2" 2 "${opts[@]}" | tail -n 1)
array2=$(squeue -h -o '%F %j' | awk '$2 == "gravifix-batch" { print $1 }' | sort -u | tail -n 1)
[ -n "$array2" ] || fail "the array job of the second submission is not in the queue"
# Kill it while its run of big300k.ply is under way (the run's temporary folder exists).
for ((i = 0; i < 240; i++)); do
  [ -n "$(find "$out2/.batch-work" -name '.big300k.gravifix-run*' 2>/dev/null)" ] && break
  sleep 0.25
done
[ "$i" -lt 240 ] || fail "task ${array2}_$big_shard never started its run of big300k.ply"
scancel "${array2}_$big_shard"
state=$(wait_job "$merge2")
[ "$state" = FAILED ] || fail "merge after the scancel ended $state, not FAILED"
grep -q "shard $big_shard/2 is incomplete" "$out2"/.slurm-logs/merge-*.out ||
  fail "merge did not name the unfinished shard: $(cat "$out2"/.slurm-logs/merge-*.out)"
[ ! -e "$out2/summary.csv" ] || fail "merge wrote a summary.csv although a shard is missing"
# Nothing under a final name without its record: the killed model's folder holds no mesh.
for d in $(find "$out2" -path "$out2/.batch-work" -prune -o -path "$out2/.slurm-logs" -prune -o -name '*.ply' -printf '%h\n' | sort -u); do
  [ -f "$d/.batch-row.csv" ] || fail "$d holds meshes but no record (a partial output under a final name)"
done
[ -z "$(find "$out2/made/big300k" -name '*.ply' 2>/dev/null)" ] || fail "the killed model's folder holds meshes"
check_no_temporaries "$out2"

note "   resubmitting index $big_shard"
merge3=$(GRAVIFIX_ARRAY=$big_shard GRAVIFIX_SBATCH_OPTIONS=$task_mem "$src/scripts/slurm/submit.sh" "$in" "$out2" 2 "${opts[@]}" | tail -n 1)
state=$(wait_job "$merge3")
[ "$state" = COMPLETED ] || fail "merge after the resubmission ended $state: $(cat "$out2"/.slurm-logs/merge-"$merge3".out)"
cmp "$out2/summary.csv" "$ref/summary.csv" || fail "summary.csv after the resubmission differs from the uninterrupted run's"
cmp "$out2/summary.json" "$ref/summary.json" || fail "summary.json after the resubmission differs from the uninterrupted run's"
[ "$(outputs_digest "$out2")" = "$(outputs_digest "$ref")" ] || fail "the outputs after the resubmission differ from the uninterrupted run's"
check_no_temporaries "$out2"

# --- 3. memory requests below the plan --------------------------------------------------------------
note "3. tasks whose memory request is below the plan"
refused() {  # refused OUT_DIR MEM EXPECTED_TEXT [batch options...]
  local out=$1 mem=$2 text=$3 merge log state
  shift 3
  merge=$(GRAVIFIX_SBATCH_OPTIONS="--cpus-per-task=1 --mem=$mem" "$src/scripts/slurm/submit.sh" "$in" "$out" 1 "$@" | tail -n 1)
  state=$(wait_job "$merge")
  log=$(cat "$out"/.slurm-logs/batch-*.out)
  grep -q "$text" <<<"$log" || fail "a task with --mem=$mem was not refused with \"$text\": $log"
  grep -q "nothing was done" <<<"$log" || fail "the refusal does not say that nothing was done: $log"
  [ "$state" = FAILED ] || fail "merge after a refused task ended $state"
  [ -z "$(find "$out" -mindepth 1 -maxdepth 1 ! -name .slurm-logs ! -name .batch-work)" ] ||
    fail "a refused task left outputs: $(ls -A "$out")"
}
# The allocation's budget (100 MiB less 64) is below every model's plan.
refused "$work/out3" 100M "need more than the 36 MiB budget" --targets 1000 --min-vertices 1000 --quiet
# A --memory-budget larger than the allocation.
refused "$work/out4" 600M "are more than --max-memory 600 MiB" "${opts[@]}"

note "all Slurm checks passed"
