#!/bin/bash
# One task of a job array = one shard of a collection (docs/scale-out.md, "Slurm"):
#   sbatch --array=0-15 --cpus-per-task=8 --mem=16G gravifix-batch.sbatch IN_DIR OUT_DIR [batch options...]
# (scripts/slurm/submit.sh does this and queues the merge). Task $SLURM_ARRAY_TASK_ID of
# $SLURM_ARRAY_TASK_COUNT runs `gravifix batch IN_DIR --out OUT_DIR --shard ID/COUNT` with
# --jobs from SLURM_CPUS_PER_TASK and --max-memory from SLURM_MEM_PER_NODE (or SLURM_MEM_PER_CPU
# times the CPUs on the node): the budget is the allocation less the batch process's 64 MiB, and
# gravifix refuses, before any work, a --memory-budget or a model the allocation cannot hold.
# GRAVIFIX_SHARDS overrides the count, for resubmitting some indices of an N-task array
# (`sbatch --array=7 --export=ALL,GRAVIFIX_SHARDS=16 ...`); GRAVIFIX names the binary (else PATH).
# Options given after OUT_DIR come last, so an explicit --jobs or --memory-budget wins.
#SBATCH --job-name=gravifix-batch
#SBATCH --requeue
#SBATCH --open-mode=append
set -euo pipefail

die() { echo "gravifix-batch.sbatch: $*" >&2; exit 1; }
[ $# -ge 2 ] || die "usage: sbatch --array=0-N-1 gravifix-batch.sbatch IN_DIR OUT_DIR [batch options...]"
in=$1 out=$2
shift 2
[ -n "${SLURM_ARRAY_TASK_ID:-}" ] || die "not a job array task: submit with --array=0-N-1 (or use submit.sh)"
id=$SLURM_ARRAY_TASK_ID
shards=${GRAVIFIX_SHARDS:-${SLURM_ARRAY_TASK_COUNT:-}}
[ -n "$shards" ] || die "SLURM_ARRAY_TASK_COUNT is not set (Slurm older than 18.08?): set GRAVIFIX_SHARDS=N"
[ "$id" -lt "$shards" ] ||
  die "task $id of a $shards-task array: resubmitting some indices of a larger array needs GRAVIFIX_SHARDS=N"
gravifix=${GRAVIFIX:-$(command -v gravifix || true)}
[ -x "$gravifix" ] || die "gravifix not found on PATH (or GRAVIFIX=$gravifix is not executable)"

cpus=${SLURM_CPUS_PER_TASK:-${SLURM_CPUS_ON_NODE:-1}}
args=(batch "$in" --out "$out" --shard "$id/$shards" --jobs "$cpus")
if [ -n "${SLURM_MEM_PER_NODE:-}" ]; then
  mib=$SLURM_MEM_PER_NODE
elif [ -n "${SLURM_MEM_PER_CPU:-}" ]; then
  mib=$((SLURM_MEM_PER_CPU * ${SLURM_CPUS_ON_NODE:-$cpus}))
else
  mib=""  # no memory in the allocation: the budget is the batch's own (--memory-budget or 4G)
fi
[ -n "$mib" ] && args+=(--max-memory "${mib}M")

echo "gravifix-batch: job ${SLURM_ARRAY_JOB_ID:-?}_$id on $(hostname -s): $cpus CPUs, ${mib:-no} MiB;" \
  "$gravifix ${args[*]} $*" >&2
exec "$gravifix" "${args[@]}" "$@"
