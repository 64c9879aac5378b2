#!/usr/bin/env bash
# The runtime monitor on aarch64, for real (run by .ci/run; the packages and the Rust target
# come from scripts/install-deps.sh): cross-builds the monitor crate, runs its tests under
# qemu-aarch64 (the MPFR test vectors, the no-allocation test, the checks, the image and link
# tests), cross-compiles the C example against the aarch64 static library, shows what it
# links (libc and libm only), runs it on the circle mission under qemu, and replays the same
# measurements on x86-64 and aarch64: the decisions must be identical, bit for bit.
set -euo pipefail
cd "$(dirname "$0")/.."
target=aarch64-unknown-linux-gnu
sysroot=/usr/aarch64-linux-gnu
data=crates/monitor/tests/data
files=("$data/circle.signed.image.json" "$data/circle.cert.json" certificates/paper_car_2x6.json paths/circle.toml "$data/test.image.pub")

cargo build --release -p clfcert-monitor --target "$target"
cargo test --release -p clfcert-monitor --target "$target"

out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
cargo build --release -p clfcert-monitor --lib
cc -std=c99 -Wall -Wextra -Werror -O2 -Iinclude examples/monitor.c \
  target/release/libclfcert_monitor.a -lpthread -ldl -lm -o "$out/monitor-x86_64"
aarch64-linux-gnu-gcc -std=c99 -Wall -Wextra -Werror -O2 -Iinclude examples/monitor.c \
  "target/$target/release/libclfcert_monitor.a" -lpthread -ldl -lm -o "$out/monitor-aarch64"

echo "aarch64 C example: what it links"
needed=$(readelf -d "$out/monitor-aarch64" | sed -n 's/.*(NEEDED).*\[\(.*\)\]/\1/p')
echo "$needed" | sed 's/^/  /'
if echo "$needed" | grep -vqE '^(libc\.so|libm\.so|libgcc_s\.so|ld-linux-aarch64\.so)'; then
  echo "aarch64.sh: the C example needs more than libc/libm" >&2
  exit 1
fi

echo "aarch64 C example: closed loop on paths/circle.toml under qemu"
qemu-aarch64 -L "$sysroot" "$out/monitor-aarch64" "${files[@]}"

# The same measurements on both: heading away from the path at 0.2 rad, so that hard left
# is accepted at first and vetoed near the set's edge, and a few jumps (Emergencies).
awk 'BEGIN { for (k = 0; k < 300; k++) {
  d = 0.0009933 * k; if (k % 97 == 96) d += 0.2;
  u = (k % 2 == 0) ? 0.785 : 0.0749;
  printf "%.17g 0.2 0.5 0.25 %.17g %.17g\n", d, k * 0.01, u } }' > "$out/replay.txt"
"$out/monitor-x86_64" "${files[@]}" replay < "$out/replay.txt" > "$out/x86_64.txt"
qemu-aarch64 -L "$sysroot" "$out/monitor-aarch64" "${files[@]}" replay < "$out/replay.txt" > "$out/aarch64.txt"
if ! cmp -s "$out/x86_64.txt" "$out/aarch64.txt"; then
  echo "aarch64.sh: decisions differ between x86-64 and aarch64:" >&2
  diff "$out/x86_64.txt" "$out/aarch64.txt" | head -20 >&2
  exit 1
fi
echo "x86-64 and aarch64 decide the same on $(wc -l < "$out/replay.txt") measurements" \
  "($(cut -d' ' -f1 "$out/x86_64.txt" | sort | uniq -c | tr '\n' ' '))"

# For information only: the check's time under emulation (says little about a real board).
CLFCERT_BENCH_CALLS=20000 cargo bench -p clfcert-monitor --bench check --target "$target" 2>/dev/null \
  | sed -n 's/^monitor check/qemu-aarch64: monitor check/p'
