#!/usr/bin/env bash
# The large soundness campaign (tests/soundness.rs): over 1,000 mutated networks, z3 on the
# residual boxes, tanh, ReLU, LeakyReLU, Softplus and Sigmoid; every certified condition
# cross-checked by dense sampling, every counterexample re-checked in MPFR at 256 bits.
# Prints the counts per mutant class, condition and verdict. (`cargo test` runs the 240-mutant
# campaign.)
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test --release --test soundness -- --include-ignored --nocapture
