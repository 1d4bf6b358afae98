# Sourced by the shard scripts: sets k (1-based) and n, the shard K of N this task runs, from
# the scheduler's variables:
#   Slurm job array:          SLURM_ARRAY_TASK_ID (1-based, use --array=1-N) and SLURM_ARRAY_TASK_COUNT
#   Kubernetes Indexed Job:   JOB_COMPLETION_INDEX (0-based) and TACTUS_SHARD_COUNT
#   anything else:            TACTUS_SHARD_INDEX (1-based) and TACTUS_SHARD_COUNT
# and threads, the --threads argument when TACTUS_THREADS or SLURM_CPUS_PER_TASK is set.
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

threads=()
if [[ -n "${TACTUS_THREADS:-${SLURM_CPUS_PER_TASK:-}}" ]]; then
  threads=(--threads "${TACTUS_THREADS:-$SLURM_CPUS_PER_TASK}")
fi
