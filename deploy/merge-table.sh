#!/usr/bin/env bash
# Joins the shards that table-shard.sh wrote into "$TACTUS_OUT" into the table one machine would
# have made (`tactus control merge`), written into the directory it is given. It refuses a
# missing shard or a shard of another table, naming the file.
# Usage: TACTUS_OUT=dir merge-table.sh OUT_DIR
set -euo pipefail

tactus="${TACTUS:-tactus}"
out="${TACTUS_OUT:?set TACTUS_OUT to the directory holding the shards}"
merged="${1:?usage: merge-table.sh OUT_DIR}"
shopt -s nullglob
shards=("$out"/table-*-of-*/pick_place_shard_*_of_*.json)
if [[ ${#shards[@]} -eq 0 ]]; then
  echo "merge-table.sh: no table-K-of-N/pick_place_shard_K_of_N.json files in $out" >&2
  exit 2
fi
exec "$tactus" control merge --out "$merged" "${shards[@]}"
