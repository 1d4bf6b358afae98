#!/usr/bin/env bash
# Submits a collection as a Slurm job array of N shards and the merge after it.
# Usage: TACTUS_OUT=/scratch/run1 ./submit.sh N MERGED.parquet -- [tactus sim collect args]
# Example: TACTUS_OUT=$SCRATCH/g ./submit.sh 16 $SCRATCH/g.parquet -- \
#            --objects mug,box --per-object 5000 --seed 1
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
n="${1:?usage: submit.sh N MERGED.parquet -- ARGS}"
merged="${2:?usage: submit.sh N MERGED.parquet -- ARGS}"
shift 2
[[ "${1:-}" == "--" ]] && shift
export TACTUS_DEPLOY="$(dirname "$here")" TACTUS_SHARD_COUNT="$n"
array=$(sbatch --parsable --export=ALL --array="1-$n" "$here/collect.sbatch" "$@")
sbatch --export=ALL --dependency="afterok:$array" "$here/merge.sbatch" "$merged"
