#!/usr/bin/env bash
# One shard of a collection per array task; submit with ./submit.sh (which adds the merge).
#SBATCH --job-name=tactus-collect
#SBATCH --cpus-per-task=4
#SBATCH --time=02:00:00
#SBATCH --output=tactus-collect-%A_%a.out
# The array size is the number of shards: sbatch --array=1-N collect.sbatch ARGS...
set -euo pipefail
exec "${TACTUS_DEPLOY:?set TACTUS_DEPLOY to the deploy/ directory}/collect-shard.sh" "$@"
