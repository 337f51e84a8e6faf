#!/usr/bin/env bash
# 8-bit clipped series: 10 pointings x 10 frames (tetra3 camera, bias 0, read noise 1.5 DN, FWHM 1.8 px),
# Usage: scripts/clipped_series_lis.sh [STARCAL] [OUT]  (docs/detection.md, "Faint, clipped, 8-bit frames")
# detect, identify lost-in-space (pointing hints removed), compare attitudes with truth.
set -euo pipefail
S=${1:-build/tools/starcal}
OUT=${2:-clipped-series-out}
rm -rf "$OUT"; mkdir -p "$OUT"
for p in 0 1 2 3 4 5 6 7 8 9; do
  ra=$((p * 36 + 7)); dec=$(( (p % 5) * 30 - 55 ))
  d="$OUT/p$p"
  "$S" simulate --preset tetra3 --images --bits 8 --bias-adu 0 --gain 50 --read-noise-e 75 --fwhm-px 1.8 \
     --dark-e-per-s 0 --frames 10 --ra $ra --dec $dec --seed $((p + 1)) --out "$d/series" > "$d.sim.log" 2>&1 || { echo "simulate failed p$p"; cat "$d.sim.log"; exit 1; }
  "$S" detect "$d/series/manifest.json" --out "$d/det" --threads 2 > "$d.det.log" 2>&1
  /usr/bin/python3 - "$d/det/manifest.json" "$d/det/manifest_lis.json" <<'PY'
import json, sys
m = json.load(open(sys.argv[1]))
def strip(o):
    if isinstance(o, dict):
        return {k: strip(v) for k, v in o.items() if k not in ("pointing_hint", "pointing")}
    if isinstance(o, list):
        return [strip(v) for v in o]
    return o
json.dump(strip(m), open(sys.argv[2], "w"), indent=1)
PY
  "$S" identify "$d/det/manifest_lis.json" --out "$d/id" --quiet > "$d.id.log" 2>&1 || true
done
/usr/bin/python3 - "$OUT" <<'PY'
import csv, json, math, glob, sys
root = sys.argv[1].rstrip('/')
ok = wrong = total = 0
worst = 0
for d in sorted(glob.glob(root + '/p*/')):
    truth = {f['id']: f['cam_from_icrs'] for f in json.load(open(d + 'series/truth.json'))['frames']}
    det = {f['id']: f for f in json.load(open(d + 'det/detect.json'))['frames']}
    for r in csv.DictReader(open(d + 'id/frames.csv')):
        total += 1
        if r['status'] != 'ok':
            print('not identified', d, r['frame_id'], r['reason']); continue
        q = [float(r[k]) for k in ('qw', 'qx', 'qy', 'qz')]
        t = truth[r['frame_id']]
        dot = abs(sum(a * b for a, b in zip(q, t)))
        angle_arcsec = 2 * math.degrees(math.acos(min(1.0, dot))) * 3600
        worst = max(worst, angle_arcsec)
        if angle_arcsec > 1800: wrong += 1; print('wrong', d, r['frame_id'], angle_arcsec)
        else: ok += 1
stars = [f['stars'] for d in glob.glob(root + '/p*/det/detect.json') for f in json.load(open(d))['frames']]
sig = [f['noise_model']['latent_sigma_adu'] for d in glob.glob(root + '/p*/det/detect.json') for f in json.load(open(d))['frames']]
print(f'frames {total}: identified right {ok}, wrong {wrong}, worst attitude error {worst:.1f} arcsec; stars/frame {min(stars)}-{max(stars)} median {sorted(stars)[len(stars)//2]}; latent sigma {min(sig):.3f}-{max(sig):.3f} ADU')
PY
