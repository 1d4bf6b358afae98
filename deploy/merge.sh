#!/usr/bin/env bash
# Joins the shards that collect-shard.sh wrote into "$TACTUS_OUT" into one dataset, the one a
# single machine would have collected, byte for byte: `tactus data merge`. It refuses a
# missing shard or a shard of another collection, naming the file.
# Usage: TACTUS_OUT=dir merge.sh merged.parquet
set -euo pipefail

tactus="${TACTUS:-tactus}"
out="${TACTUS_OUT:?set TACTUS_OUT to the directory holding the shards}"
merged="${1:?usage: merge.sh MERGED.parquet}"
shopt -s nullglob
shards=("$out"/shard-*-of-*.parquet)
if [[ ${#shards[@]} -eq 0 ]]; then
  echo "merge.sh: no shard-K-of-N.parquet files in $out" >&2
  exit 2
fi
exec "$tactus" data merge --out "$merged" "${shards[@]}"
