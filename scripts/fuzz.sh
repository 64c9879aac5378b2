#!/usr/bin/env bash
# The fuzz campaign of every input format (crates/fuzz): COUNT inputs per format (default
# 10^6), split over two processes, one line of counts per format. Exit 1 on a finding (its
# inputs land in fuzz-findings/), 3 on a hang.
set -euo pipefail
cd "$(dirname "$0")/.."
count="${1:-1000000}"
seed="${2:-1}"
cargo build --release -q -p clfcert-fuzz
bin=target/release/clfcert-fuzz
a="model-json model-toml onnx vehicle path-toml csv-waypoints monitor-line"
b="f1tenth-csv certificate mission-certificate monitor-config udp-datagram monitor-stdin"
out=$(mktemp -d)
# shellcheck disable=SC2086
"$bin" --count "$count" --seed "$seed" $a > "$out/a" & pa=$!
# shellcheck disable=SC2086
"$bin" --count "$count" --seed "$seed" $b > "$out/b" & pb=$!
rc=0
wait "$pa" || rc=$?
wait "$pb" || { r=$?; if [ "$r" -gt "$rc" ]; then rc=$r; fi; }
head -1 "$out/a"
tail -n +2 -q "$out/a" "$out/b"
rm -rf "$out"
exit "$rc"
