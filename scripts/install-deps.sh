#!/usr/bin/env bash
# Installs the Debian 12 packages vdvp builds and tests with. Idempotent: only missing packages
# are installed, and apt-get update runs only when something is missing.
set -euo pipefail
pkgs=(cmake ninja-build g++ pkg-config git libeigen3-dev libsundials-dev libtbb-dev libsqlite3-dev
      sqlite3 nlohmann-json3-dev libnlopt-cxx-dev coinor-libipopt-dev libcli11-dev libgtest-dev
      libbenchmark-dev libopenmpi-dev openmpi-bin python3
      python3-dev pybind11-dev python3-numpy python3-pandas python3-pytest python3-matplotlib)
# vdvp report / plot draw with matplotlib; the report's test opens the page in headless Chromium.
pkgs+=(chromium)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "installing: ${missing[*]}"
  SUDO=""
  [ "$(id -u)" -ne 0 ] && SUDO=sudo
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}"
fi
