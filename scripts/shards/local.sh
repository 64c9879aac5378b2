#!/usr/bin/env bash
# Runs a proof split into N shards on this machine (N processes at once), merges the parts
# and audits the whole certificate: the same steps a cluster runs, in one script.
#
#   scripts/shards/local.sh N MODEL VEHICLE OUT.json [extra certify flags...]
#
# Exit status: that of the audit (0 valid), or of the first failing step.
set -euo pipefail
n=$1 model=$2 vehicle=$3 out=$4
shift 4
clfcert=${CLFCERT:-clfcert}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
pids=()
for k in $(seq 1 "$n"); do
  "$clfcert" certify "$model" --vehicle "$vehicle" --shard "$k/$n" -q \
    --certificate "$work/part$k.json" "$@" > "$work/part$k.log" || true &
  pids+=($!)
done
for p in "${pids[@]}"; do wait "$p"; done
for k in $(seq 1 "$n"); do
  [ -s "$work/part$k.json" ] || { echo "shard $k/$n wrote no certificate:"; cat "$work/part$k.log"; exit 70; }
done
"$clfcert" merge "$work"/part*.json --output "$out"
"$clfcert" audit "$out" --model "$model" --vehicle "$vehicle" --with-z3
