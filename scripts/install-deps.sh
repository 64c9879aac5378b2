#!/usr/bin/env bash
# Installs the Debian packages clfcert's build needs; idempotent (installs only what is
# missing, runs apt-get update only then). Uses sudo when not root.
#   libgmp-dev libmpfr-dev : MPFR for inari's rigorous elementary functions (checker)
#   libz3-dev              : the z3 SMT solver the prover links against
#   gcc, libc6-dev         : C toolchain for the -sys crates and the monitor's C example
set -euo pipefail
packages=(libgmp-dev libmpfr-dev libz3-dev gcc libc6-dev)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all of ${packages[*]} are installed"
  exit 0
fi
sudo=""
if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
echo "install-deps: installing ${missing[*]}"
$sudo apt-get update -qq
DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
