#!/usr/bin/env bash
# Installs the Debian packages starcal needs to build, test and run (idempotent).
#   --aarch64   also the cross build of the flight modules (`make test-aarch64`): Debian's
#               aarch64 cross compiler, qemu-user, and the arm64 libraries through multiarch
#               (adds the arm64 architecture to dpkg once).
set -euo pipefail
aarch64=0
[ "${1:-}" = "--aarch64" ] && aarch64=1
packages=(
  build-essential cmake pkg-config
  clang libclang-rt-14-dev
  libeigen3-dev libceres-dev liberfa-dev nlohmann-json3-dev libcli11-dev libfmt-dev
  libcfitsio-dev libtiff-dev libpng-dev libjpeg-dev zlib1g-dev libxxhash-dev
  # the static archives the starcal program links (cmake/static_program.cmake): CFITSIO's
  # bzip2, Ceres' SuiteSparse and ATLAS (also pulled in by libceres-dev), ATLAS's Fortran runtime
  libbz2-dev libsuitesparse-dev libatlas-base-dev libgfortran-12-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  pybind11-dev python3-pybind11 python3-dev python3-numpy python3-pytest
  stellarium-data
  chromium
)
# npm (for Plotly.js, embedded in report.html): the machine's own npm if present, else Debian's.
command -v npm >/dev/null 2>&1 || packages+=(npm)
SUDO=""
[ "$(id -u)" -ne 0 ] && SUDO=sudo
if [ $aarch64 -eq 1 ]; then
  # Eigen and nlohmann-json are architecture-independent: the host's serve the arm64 build.
  packages+=(g++-aarch64-linux-gnu qemu-user)
  for p in libfmt-dev libcfitsio-dev libtiff-dev libpng-dev libjpeg-dev zlib1g-dev liberfa-dev libxxhash-dev \
           libgtest-dev libgmock-dev; do
    packages+=("$p:arm64")
  done
  if ! dpkg --print-foreign-architectures | grep -qx arm64; then
    echo "install-deps: adding the arm64 architecture (multiarch)"
    $SUDO dpkg --add-architecture arm64  # its packages are then missing: apt-get update below
  fi
fi
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
else
  echo "install-deps: installing ${missing[*]}"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}"
fi
"$(dirname "$0")/install-js-deps.sh"
