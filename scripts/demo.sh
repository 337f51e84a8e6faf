#!/usr/bin/env bash
# The demo: simulate an OG-VT calibration campaign from the real sky (the paper's mode 2:
# rotation about the boresight; 4 series of 18 frames, the lens warming by 1 C within a series
# and 1.5 C from series to series), run it end to end (identify -> joint calibration -> series
# analyses -> report.html), and calibrate the same frames by the paper's stepwise method.
# Both are compared with the simulation truth. Needs no data beyond the Debian packages
# (Stellarium star files).
set -euo pipefail
starcal=${1:-build/tools/starcal}
out=${2:-demo-out}
rm -rf "$out"
"$starcal" simulate --preset ogvt --mode rotation --series 4 --frames 18 \
  --temperature-start-c 18 --temperature-end-c 19 --out "$out/series"
echo
echo "== starcal run: joint calibration, analyses, report =="
"$starcal" run "$out/series/manifest.json" --out "$out/joint" --method joint \
  --design-grid "$out/series/design_distortion.csv" --truth "$out/series/truth.json"
echo
echo "== stepwise calibration (the paper's method) =="
"$starcal" calibrate "$out/series/manifest.json" --out "$out/stepwise" --method stepwise \
  --truth "$out/series/truth.json" --quiet
echo
echo "Report: $out/joint/report.html (open it in a browser)."
echo "Outputs: $out/joint/{calibration.json,frames.csv,stars.csv,accuracy.json,analysis/}, $out/stepwise/..."
