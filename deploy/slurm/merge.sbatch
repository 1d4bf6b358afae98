#!/usr/bin/env bash
# Joins the shards once every array task has finished (submitted by ./submit.sh with
# --dependency=afterok on the array).
#SBATCH --job-name=tactus-merge
#SBATCH --cpus-per-task=1
#SBATCH --time=00:30:00
#SBATCH --output=tactus-merge-%j.out
set -euo pipefail
exec "${TACTUS_DEPLOY:?set TACTUS_DEPLOY to the deploy/ directory}/merge.sh" "$@"
