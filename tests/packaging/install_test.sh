#!/usr/bin/env bash
# ctest package_install_test (docs/packaging.md): `cmake --install` of this build into a fresh
# prefix, checks of what was installed, then the downstream project (downstream/) configured
# against that prefix only, built, and run on a calibration made here with `starcal simulate` +
# `starcal calibrate`; its directions must equal `starcal map`'s within 1e-12 and its pixel
# round trips close within 1e-9 px.
#   tests/packaging/install_test.sh BUILD_DIR WORK_DIR CXX_COMPILER
set -euo pipefail
build=${1:?usage: $0 BUILD_DIR WORK_DIR CXX_COMPILER}
work=${2:?usage: $0 BUILD_DIR WORK_DIR CXX_COMPILER}
cxx=${3:?usage: $0 BUILD_DIR WORK_DIR CXX_COMPILER}
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
source_dir="$(cd "$here/../.." && pwd)"
build="$(cd "$build" && pwd)"
fail() { echo "FAIL: $*"; exit 1; }
rm -rf "$work"
mkdir -p "$work"
prefix="$work/prefix"

cmake --install "$build" --prefix "$prefix" > "$work/install.log"
starcal="$prefix/bin/starcal"
[ -x "$starcal" ] || fail "no $starcal"
config=$(find "$prefix" -path '*/cmake/starcal/starcalConfig.cmake')
[ -n "$config" ] || fail "no starcalConfig.cmake under $prefix"
[ -f "$(dirname "$config")/starcalConfigVersion.cmake" ] || fail "no starcalConfigVersion.cmake"
[ -f "$prefix/include/starcal/starcal.h" ] || fail "no include/starcal/starcal.h"

# The installed headers: no Ceres, and every starcal header they include is installed too.
if grep -rlE '#include *[<"]ceres/' "$prefix/include"; then fail "installed headers include Ceres (above)"; fi
missing=0
while read -r included; do
  [ -f "$prefix/include/$included" ] || { echo "not installed: $included"; missing=1; }
done < <(grep -rhoE '#include *"starcal/[^"]+"' "$prefix/include" | sed -E 's/.*"(.*)"/\1/' | sort -u)
[ $missing -eq 0 ] || fail "installed headers include headers that are not installed"
if find "$prefix/include" -path '*/internal/*' | grep -q .; then fail "internal/ headers installed"; fi
# The package names no path of the source or build tree (it must work with both deleted).
if grep -rlF -e "$source_dir" -e "$build" "$(dirname "$config")"; then
  fail "the installed package refers to the source or build tree (above)"
fi

# The downstream project, against the prefix only (no package registry, no build tree).
cmake -S "$here/downstream" -B "$work/downstream" -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER="$cxx" \
  -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF \
  -DCMAKE_FIND_USE_SYSTEM_PACKAGE_REGISTRY=OFF > "$work/configure.log" 2>&1 \
  || { cat "$work/configure.log"; fail "downstream configure"; }
found_dir=$(sed -n 's/^starcal_DIR:PATH=//p' "$work/downstream/CMakeCache.txt")
case "$found_dir" in "$prefix"/*) ;; *) fail "find_package(starcal) found $found_dir, not the prefix";; esac
cmake --build "$work/downstream" > "$work/build.log" 2>&1 || { cat "$work/build.log"; fail "downstream build"; }

# A calibration: a small simulated series calibrated with the installed CLI.
"$starcal" simulate --preset tetra3 --frames 12 --step-deg 30 --stars 60 --sigma-um 0.5 \
  --out "$work/sim" > "$work/simulate.log"
"$starcal" calibrate "$work/sim/manifest.json" --out "$work/cal" --distortion-degree 3 --quiet > "$work/calibrate.log"
calibration="$work/cal/calibration.json"
# Pixels over the whole sensor: corners, centre, a grid and fractional positions.
{
  echo "x_px,y_px"
  for x in 0 0.25 127.5 256 383.75 511.5 640 767.125 896 1023; do
    for y in 0 0.5 95.25 191.5 383.5 500.75 671 767; do echo "$x,$y"; done
  done
} > "$work/pixels.csv"
"$starcal" map --calibration "$calibration" --pixels "$work/pixels.csv" --out "$work/map.csv"
"$work/downstream/map_pixels" "$calibration" "$work/pixels.csv" > "$work/downstream.csv"

# Row by row: same pixel, directions within 1e-12, round trip within 1e-9 px.
paste -d, <(tail -n +2 "$work/map.csv") <(tail -n +2 "$work/downstream.csv") | awk -F, '
  function abs(v) { return v < 0 ? -v : v }
  {
    rows++
    if ($1 != $6 || $2 != $7) { print "row " NR ": pixels differ"; bad++ }
    for (i = 3; i <= 5; i++) {
      d = abs($i - $(i + 5)); if (d > worst_dir) worst_dir = d
      if (!(d <= 1e-12)) { print "row " NR ": direction component " i - 2 " differs by " d; bad++ }
    }
    if (!($11 <= 1e-9)) { print "row " NR ": round trip " $11 " px"; bad++ }
    if ($11 > worst_px) worst_px = $11
  }
  END {
    printf "%d pixels: largest direction difference %.3g, largest round trip %.3g px\n", rows, worst_dir, worst_px
    if (rows != 80) { print "expected 80 rows"; bad++ }
    exit bad > 0
  }' || fail "downstream mapping differs from starcal map"
echo "PASS"
