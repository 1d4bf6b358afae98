#!/usr/bin/env bash
# Runs one shard of a pick-and-place table: `tactus control table ... --shard K/N`, writing
# "$TACTUS_OUT/table-K-of-N/pick_place_shard_K_of_N.json". K and N come from the scheduler (see
# shard-index.sh). Every other argument goes to `tactus control table` (objects, trials, seed,
# scenario and controller files, variants).
set -euo pipefail

tactus="${TACTUS:-tactus}"
out="${TACTUS_OUT:?set TACTUS_OUT to the directory the shards go to}"
source "$(dirname "$0")/shard-index.sh"

exec "$tactus" "${threads[@]}" control table "$@" --shard "$k/$n" --out "$out/table-$k-of-$n"
