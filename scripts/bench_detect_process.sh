#!/usr/bin/env bash
# `starcal detect` process against a source-extractor process on the same 20 MP FITS
# (one simulated OG-VT frame, 5120 x 3840, 16 bit, 39 MB), side by side, REPEATS pairs.
# Both run on one thread (starcal --threads 1, source-extractor NTHREADS 1) and read the FITS,
# detect and write their catalogue. Prints per-pair wall and CPU (user + sys of the child from
# wait4, microseconds: /usr/bin/time's 10 ms steps were a quarter of starcal's ~40 ms) and the
# median ratios source-extractor / starcal; the load average before/after.
#   scripts/bench_detect_process.sh [build/tools/starcal] [REPEATS]
# Needs source-extractor (scripts/install-optional-deps.sh).
set -euo pipefail
starcal=${1:-build/tools/starcal}
repeats=${2:-7}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$starcal" simulate --preset ogvt --mode rotation --frames 1 --images --out "$tmp/sim" --quiet > /dev/null 2>&1
fits=$(ls "$tmp"/sim/frames/*.fits | head -1)
# timed OUT CMD...: runs CMD, writes "wall_s cpu_s peak_kb" of that child to OUT.
timed() {
  local out=$1
  shift
  /usr/bin/python3 -c '
import os, sys, time
start = time.monotonic()
pid = os.posix_spawnp(sys.argv[2], sys.argv[2:], os.environ)  # vfork + exec: nothing of python in the child
_, status, ru = os.wait4(pid, 0)
with open(sys.argv[1], "w") as f:
    f.write(f"{time.monotonic() - start:.3f} {ru.ru_utime + ru.ru_stime:.4f} {ru.ru_maxrss}\n")
sys.exit(os.waitstatus_to_exitcode(status))
' "$out" "$@"
}
printf '%s\n' X_IMAGE Y_IMAGE XWIN_IMAGE YWIN_IMAGE FLUX_AUTO FLAGS > "$tmp/params.txt"
echo "load before: $(cut -d' ' -f1-3 /proc/loadavg)"
echo "pair starcal_wall_s starcal_cpu_s starcal_peak_kb sex_wall_s sex_cpu_s"
for i in $(seq 1 "$repeats"); do
  rm -rf "$tmp/det"
  timed "$tmp/t_starcal" \
    "$starcal" detect "$tmp/sim/manifest.json" --out "$tmp/det" --threads 1 --quiet > /dev/null
  (cd "$tmp" && timed "$tmp/t_sex" \
    source-extractor "$fits" -c /usr/share/source-extractor/default.sex -PARAMETERS_NAME "$tmp/params.txt" \
      -CATALOG_NAME "$tmp/out.cat" -CATALOG_TYPE ASCII -FILTER_NAME /usr/share/source-extractor/default.conv \
      -DETECT_THRESH 3 -DETECT_MINAREA 3 -NTHREADS 1 -VERBOSE_TYPE QUIET -CHECKIMAGE_TYPE NONE \
      -SATUR_LEVEL 65000 -GAIN 1.0)
  read -r sw sc sm < "$tmp/t_starcal"
  read -r xw xc xm < "$tmp/t_sex"
  echo "$i $sw $sc $sm $xw $xc"
done | tee "$tmp/pairs"
echo "load after: $(cut -d' ' -f1-3 /proc/loadavg)"
/usr/bin/python3 - "$tmp/pairs" <<'PY'
import statistics, sys
rows = [list(map(float, l.split())) for l in open(sys.argv[1]) if l.strip() and l.split()[0].isdigit()]
cpu = [r[5] / max(r[2], 1e-3) for r in rows]
wall = [r[4] / max(r[1], 1e-3) for r in rows]
print(f"source-extractor / starcal detect, process CPU: median {statistics.median(cpu):.1f}x (best {max(cpu):.1f}x, worst {min(cpu):.1f}x)")
print(f"source-extractor / starcal detect, process wall: median {statistics.median(wall):.1f}x (best {max(wall):.1f}x, worst {min(wall):.1f}x)")
print(f"starcal detect median: {statistics.median(r[1] for r in rows):.3f} s wall, {statistics.median(r[2] for r in rows):.3f} s CPU, peak {statistics.median(r[3] for r in rows) / 1024:.1f} MB")
PY
