#!/usr/bin/env bash
# Install what the toolkit needs from Debian, and only what is missing.
# Called by run_all.sh and tests/run.sh; safe to call again (a second call
# checks and returns in well under a second).
#   YADE 2023.02a and the Debian Python 3.11 stack it runs in; CalculiX (ccx 2.20) and gmsh's Python API for
#   the finite-element references of fe_reference/ (the single-bead body compliance that bead.body_flexibility
#   reads is stored there; the FE is rerun by the tests on a coarse mesh); pint for the units of the measured
#   exports that `python3 -m discrepancy import` reads; scikit-learn for the inverse design's Gaussian processes
#   (design/surrogate.py).
set -euo pipefail

PACKAGES=(yade python3-numpy python3-scipy python3-pandas python3-matplotlib python3-stl python3-pytest python3-distributed
          calculix-ccx python3-gmsh python3-pint python3-sklearn)
# optional extras, installed only when asked: chromium renders the report to PNG
if [[ "${1:-}" == "--with-chromium" ]]; then PACKAGES+=(chromium); fi

missing=()
for pkg in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$pkg")
  fi
done
[[ ${#missing[@]} -eq 0 ]] && exit 0

SUDO=""
if [[ $(id -u) -ne 0 ]]; then
  command -v sudo >/dev/null || { echo "install_deps.sh: missing ${missing[*]}; run as root or install them with apt-get" >&2; exit 1; }
  SUDO=sudo
fi
echo "install_deps.sh: installing ${missing[*]} (apt-get)" >&2
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q >&2
$SUDO apt-get install -y -q "${missing[@]}" >&2
echo "install_deps.sh: done" >&2
