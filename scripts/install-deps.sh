#!/usr/bin/env bash
# Installs the Debian packages starcal needs to build, test and run (idempotent).
set -euo pipefail
packages=(
  build-essential cmake pkg-config
  clang libclang-rt-14-dev
  libeigen3-dev libceres-dev liberfa-dev nlohmann-json3-dev libcli11-dev libfmt-dev
  libcfitsio-dev libtiff-dev libpng-dev libjpeg-dev zlib1g-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  pybind11-dev python3-pybind11 python3-dev python3-numpy python3-pytest
  stellarium-data
  chromium
)
# npm (for Plotly.js, embedded in report.html): the machine's own npm if present, else Debian's.
command -v npm >/dev/null 2>&1 || packages+=(npm)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
else
  echo "install-deps: installing ${missing[*]}"
  SUDO=""
  [ "$(id -u)" -ne 0 ] && SUDO=sudo
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}"
fi
"$(dirname "$0")/install-js-deps.sh"
