#!/usr/bin/env bash
# Runs one shard of a grasp collection: `tactus sim collect ... --shard K/N`, writing
# "$TACTUS_OUT/shard-K-of-N.parquet". K and N come from the scheduler (see shard-index.sh).
# Every other argument goes to `tactus sim collect` (objects, trials, seed, hand, config).
# A shard that was interrupted resumes when run again with the same arguments.
set -euo pipefail

tactus="${TACTUS:-tactus}"
out="${TACTUS_OUT:?set TACTUS_OUT to the directory the shards go to}"

source "$(dirname "$0")/shard-index.sh"

mkdir -p "$out"
exec "$tactus" "${threads[@]}" sim collect "$@" --shard "$k/$n" --out "$out/shard-$k-of-$n.parquet"
