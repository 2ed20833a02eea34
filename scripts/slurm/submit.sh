#!/usr/bin/env bash
# Submits a collection to Slurm: a job array of N tasks (gravifix-batch.sbatch, one shard each) and
# a merge job that runs when every task has ended (--dependency=afterany), and prints the merge
# job's id as its last line, so a script can wait on it:
#   scripts/slurm/submit.sh IN_DIR OUT_DIR N [batch options...]
# gravifix is found on PATH. Environment:
#   GRAVIFIX_SBATCH_OPTIONS  sbatch options for the array tasks ("--cpus-per-task=8 --mem=16G --time=12:00:00")
#   GRAVIFIX_MERGE_OPTIONS   sbatch options for the merge job (default "--cpus-per-task=1 --mem=512M")
#   GRAVIFIX_ARRAY           the indices to submit (default 0-N-1), e.g. "3,7" to resubmit two shards
# Slurm's logs go to OUT_DIR/.slurm-logs/. See docs/scale-out.md.
set -euo pipefail

die() { echo "submit.sh: $*" >&2; exit 1; }
[ $# -ge 3 ] || die "usage: submit.sh IN_DIR OUT_DIR N [batch options...]"
[ -d "$1" ] || die "$1: not a folder"
in=$(cd "$1" && pwd)
mkdir -p "$2/.slurm-logs"
out=$(cd "$2" && pwd)
n=$3
shift 3
[[ "$n" =~ ^[1-9][0-9]*$ ]] || die "N must be a positive number of tasks (got \"$n\")"
gravifix=$(command -v gravifix) || die "gravifix is not on PATH"
command -v sbatch >/dev/null || die "sbatch is not on PATH (Slurm's client, Debian package slurm-client)"
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
array=${GRAVIFIX_ARRAY:-0-$((n - 1))}
read -r -a task_options <<<"${GRAVIFIX_SBATCH_OPTIONS:-}"
read -r -a merge_options <<<"${GRAVIFIX_MERGE_OPTIONS:---cpus-per-task=1 --mem=512M}"

array_job=$(sbatch --parsable --array="$array" --output="$out/.slurm-logs/batch-%A_%a.out" \
  --export="ALL,GRAVIFIX_SHARDS=$n,GRAVIFIX=$gravifix" "${task_options[@]}" \
  "$here/gravifix-batch.sbatch" "$in" "$out" "$@")
array_job=${array_job%%;*}  # "id;cluster" on a multi-cluster set-up
merge_job=$(sbatch --parsable --job-name=gravifix-merge --dependency="afterany:$array_job" \
  --output="$out/.slurm-logs/merge-%j.out" "${merge_options[@]}" \
  --wrap "exec $(printf '%q' "$gravifix") merge $(printf '%q' "$out")")
merge_job=${merge_job%%;*}
echo "array job $array_job: $n shards, tasks $array; merge job $merge_job (logs in $out/.slurm-logs)"
echo "$merge_job"
