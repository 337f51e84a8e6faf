#!/usr/bin/env python3
"""Writes starcal manifests for the 8 real tetra3 frames of the shared data set.

    scripts/real_tetra3_manifest.py OUT_DIR [--shared /work/shared] [--pattern-database FILE]

Writes OUT_DIR/manifest_tiff.json (16-bit TIFF frames) and OUT_DIR/manifest_jpeg.json (the 8-bit
lossy JPEG copies in jpeg/). Images are referenced by absolute path; nothing is copied.

Choices (see docs/validation.md):
- Camera: FLIR Blackfly S, IMX265 binned 2x2 = 1024 x 768 px of 6.9 um; Fujifilm HF35XA-5M,
  nominal f = 35 mm (a starting point only, calibrated). Parity "normal".
- Time: every file name carries 2019-07-29T204726, local time of an unrecorded zone. It is used
  as UTC. With no site (below) time enters only through annual aberration and light deflection,
  which change by < 0.4" per 12 h, i.e. < 0.01 px: the unknown zone does not matter.
- Site: unknown, so no "site" block: the frames are reduced as if taken from the geocentre
  (space mode: no refraction, no diurnal aberration). `starcal calibrate|run --refraction
  estimate` then fits one zenith and refraction constant shared by the 8 frames (docs/
  validation.md: A = 52" and a zenith that puts every frame at its file-name elevation within
  2.6 deg). Without it, refraction's uniform part is absorbed by each frame's attitude and its
  linear differential part by f and the shared distortion, leaving ~0.024 px RMS
  (tests/realsky/refraction_budget_test.cc).
- No pointing_hint: every frame is identified lost-in-space.
"""
import argparse
import json
import os
import re
import sys

FRAME_RE = re.compile(r"^(\d{4}-\d{2}-\d{2})T(\d{2})(\d{2})(\d{2})_Alt(-?\d+)_Azi(-?\d+)_Try\d+$")


def frame_entries(folder, extension):
    names = sorted(n for n in os.listdir(folder) if n.endswith(extension))
    frames = []
    for name in names:
        stem = name[: -len(extension)]
        m = FRAME_RE.match(stem)
        if not m:
            sys.exit(f"{os.path.join(folder, name)}: file name does not match DATE'T'HHMMSS_AltA_AziZ_TryN")
        date, hh, mm, ss, alt, az = m.groups()
        frames.append({
            "id": f"alt{alt}_az{az}",
            "series": "tetra3",
            # Local time of an unknown zone, used as UTC (see the module docstring).
            "time_utc": f"{date}T{hh}:{mm}:{ss}Z",
            "image": os.path.abspath(os.path.join(folder, name)),
        })
    return frames


def manifest(frames, pattern_database):
    catalog = {"max_magnitude": 9.0}
    if pattern_database:
        catalog["pattern_database"] = os.path.abspath(pattern_database)
    return {
        "camera": {"width_px": 1024, "height_px": 768, "pixel_pitch_um": 6.9,
                   "focal_length_mm": 35.0, "parity": "normal"},
        "catalog": catalog,
        "frames": frames,
        "provenance_note": ("tetra3 test frames (ESA, Apache-2.0); time from the file names, "
                            "local zone unknown, used as UTC; site unknown: space mode, "
                            "refraction left to per-frame attitude + distortion"),
    }


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("out_dir")
    p.add_argument("--shared", default=os.environ.get("STARCAL_SHARED_DIR", "/work/shared"))
    p.add_argument("--pattern-database", default="", help="catalog.pattern_database to write")
    a = p.parse_args()
    tiff_dir = os.path.join(a.shared, "data", "real", "tetra3")
    jpeg_dir = os.path.join(tiff_dir, "jpeg")
    for d in (tiff_dir, jpeg_dir):
        if not os.path.isdir(d):
            sys.exit(f"{d}: folder not found (give --shared)")
    os.makedirs(a.out_dir, exist_ok=True)
    for label, folder, ext in (("tiff", tiff_dir, ".tiff"), ("jpeg", jpeg_dir, ".jpg")):
        frames = frame_entries(folder, ext)
        if len(frames) != 8:
            sys.exit(f"{folder}: expected 8 {ext} frames, found {len(frames)}")
        path = os.path.join(a.out_dir, f"manifest_{label}.json")
        tmp = path + ".tmp"
        with open(tmp, "w") as f:
            json.dump(manifest(frames, a.pattern_database), f, indent=2)
            f.write("\n")
        os.replace(tmp, path)
        print(path)


if __name__ == "__main__":
    main()
