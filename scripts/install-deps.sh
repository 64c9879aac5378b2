#!/usr/bin/env bash
# Installs what clfcert's build and tests need; idempotent (installs only what is missing,
# runs apt-get update only then). Uses sudo when not root.
#   libgmp-dev libmpfr-dev : MPFR for inari's rigorous elementary functions (checker)
#   libz3-dev              : the z3 SMT solver the prover opens for residual boxes
#   gcc, libc6-dev         : C toolchain for the -sys crates and the monitor's C example
#   gcc-aarch64-linux-gnu, libc6-dev-arm64-cross, qemu-user :
#                            the monitor for the car's aarch64 boards, built and tested under
#                            qemu (scripts/aarch64.sh), with Rust's aarch64 standard library
#   chromium, fonts-dejavu-core : the headless browser the HTML report is tested in
#                            (tests/report_browser.rs), and a font for its screenshots
#   slurm-wlm, munge       : the single-node Slurm cluster the sharded proof runs on
#                            (scripts/shards/slurm-local.sh)
#   python3-venv (if python3 has no venv) : the Python package's tests and the Kubernetes
#                            manifest's schema check (scripts/shards/validate-kubernetes.sh)
set -euo pipefail
packages=(libgmp-dev libmpfr-dev libz3-dev gcc libc6-dev gcc-aarch64-linux-gnu libc6-dev-arm64-cross qemu-user chromium fonts-dejavu-core slurm-wlm munge)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all of ${packages[*]} are installed"
else
  sudo=""
  if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
  echo "install-deps: installing ${missing[*]}"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
# Python's venv for the Python package's tests (scripts/python-tests.sh): Debian splits it
# out of python3.
if command -v python3 >/dev/null 2>&1 && ! python3 -c 'import venv, ensurepip' 2>/dev/null; then
  sudo=""
  if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
  echo "install-deps: installing python3-venv"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends python3-venv
fi
# The Rust standard library for the monitor's cross target.
if command -v rustup >/dev/null 2>&1; then
  if ! rustup target list --installed | grep -qx aarch64-unknown-linux-gnu; then
    echo "install-deps: adding the Rust target aarch64-unknown-linux-gnu"
    rustup target add aarch64-unknown-linux-gnu
  fi
fi
