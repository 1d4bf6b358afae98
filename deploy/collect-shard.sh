#!/usr/bin/env bash
# Runs one shard of a grasp collection: `tactus sim collect ... --shard K/N`, writing
# "$TACTUS_OUT/shard-K-of-N.parquet". K and N come from the scheduler:
#   Slurm job array:          SLURM_ARRAY_TASK_ID (1-based, use --array=1-N) and SLURM_ARRAY_TASK_COUNT
#   Kubernetes Indexed Job:   JOB_COMPLETION_INDEX (0-based) and TACTUS_SHARD_COUNT
#   anything else:            TACTUS_SHARD_INDEX (1-based) and TACTUS_SHARD_COUNT
# Every other argument goes to `tactus sim collect` (objects, trials, seed, hand, config).
# A shard that was interrupted resumes when run again with the same arguments.
set -euo pipefail

tactus="${TACTUS:-tactus}"
out="${TACTUS_OUT:?set TACTUS_OUT to the directory the shards go to}"

if [[ -n "${SLURM_ARRAY_TASK_ID:-}" ]]; then
  k="$SLURM_ARRAY_TASK_ID"
  n="${TACTUS_SHARD_COUNT:-${SLURM_ARRAY_TASK_COUNT:?}}"
elif [[ -n "${JOB_COMPLETION_INDEX:-}" ]]; then
  k=$((JOB_COMPLETION_INDEX + 1))
  n="${TACTUS_SHARD_COUNT:?set TACTUS_SHARD_COUNT to the number of completions}"
else
  k="${TACTUS_SHARD_INDEX:?set TACTUS_SHARD_INDEX (1-based) or run under Slurm or Kubernetes}"
  n="${TACTUS_SHARD_COUNT:?set TACTUS_SHARD_COUNT}"
fi

mkdir -p "$out"
threads=()
if [[ -n "${TACTUS_THREADS:-${SLURM_CPUS_PER_TASK:-}}" ]]; then
  threads=(--threads "${TACTUS_THREADS:-$SLURM_CPUS_PER_TASK}")
fi
exec "$tactus" "${threads[@]}" sim collect "$@" --shard "$k/$n" --out "$out/shard-$k-of-$n.parquet"
