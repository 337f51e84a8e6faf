#!/usr/bin/env python3
"""The example of docs/python.md on the 8 real tetra3 frames: detect one, identify it lost in
space, calibrate the 8, plot the residual field.

    PYTHONPATH=build/python /usr/bin/python3 python/examples/tetra3_example.py OUT_DIR [SHARED_DIR]

Writes OUT_DIR/manifest_tiff.json (scripts/real_tetra3_manifest.py) and OUT_DIR/residuals.png.
"""
import os
import subprocess
import sys
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import starcal

out = sys.argv[1]
shared = sys.argv[2] if len(sys.argv) > 2 else "/work/shared"
here = os.path.dirname(os.path.abspath(__file__))
os.makedirs(out, exist_ok=True)
subprocess.run([sys.executable, os.path.join(here, "..", "..", "scripts", "real_tetra3_manifest.py"), out,
                "--shared", shared], check=True)
frames_dir = os.path.join(shared, "data", "real", "tetra3")

# 1. Detect the stars of one real frame (16-bit TIFF -> uint16 array, detected without a copy).
path = os.path.join(frames_dir, "2019-07-29T204726_Alt60_Azi45_Try1.tiff")
pixels, metadata = starcal.read_image(path)
t0 = time.perf_counter()
stars, summary = starcal.detect(pixels, metadata=metadata, summary=True)
print(f"{os.path.basename(path)}: {pixels.shape[1]} x {pixels.shape[0]} {pixels.dtype}, "
      f"{len(stars['x_px'])} stars in {1e3 * (time.perf_counter() - t0):.1f} ms; "
      f"background {summary['background_median_adu']:.1f} ADU, noise {summary['noise_median_adu']:.2f} ADU")

# 2. Identify it lost in space (no pointing hint) with the nominal camera.
camera = {"width_px": 1024, "height_px": 768, "pixel_pitch_um": 6.9, "focal_length_mm": 35.0, "parity": "normal"}
catalog = starcal.Catalog.load(max_magnitude=9.0)
t0 = time.perf_counter()
id_ = starcal.identify(stars, camera, time_utc="2019-07-29T20:47:26Z", catalog=catalog)
print(f"identified: {id_['identified']} in {time.perf_counter() - t0:.1f} s; boresight RA "
      f"{id_['boresight_ra_deg']:.4f} deg, Dec {id_['boresight_dec_deg']:.4f} deg, roll {id_['roll_deg']:.3f} deg; "
      f"{len(id_['matches']['catalog_id'])} stars matched, f = {id_['focal_length_mm']:.3f} mm, "
      f"RMS {id_['residual_rms_px']:.3f} px")
print("cam_from_icrs (w, x, y, z) =", np.array2string(id_["cam_from_icrs"], precision=6))

# 3. Calibrate the 8 frames (the options of docs/validation.md), with a hold-out.
t0 = time.perf_counter()
run = starcal.calibrate(os.path.join(out, "manifest_tiff.json"), "joint", catalog=catalog, distortion_degree=3,
                        holdout=True)
cal = run.calibration
print(f"calibrated {int(run.frames['used'].sum())} frames in {time.perf_counter() - t0:.1f} s: f = {cal.f:.4f} mm "
      f"+- {cal.uncertainty['focal_length_um']:.2f} um, principal point = ({cal.principal_point_px[0]:.2f}, "
      f"{cal.principal_point_px[1]:.2f}) px; residual RMS {run.fit['residual_rms_px']:.4f} px per axis; "
      f"held-out RMS {run.holdout['heldout_rms_px']:.4f} px")

# 4. The residual field: per-star residuals binned on a 16 x 12 grid, and the mean vector per cell.
s = run.stars
used = s["used"]
x, y, rx, ry = s["x_px"][used], s["y_px"][used], s["residual_x_px"][used], s["residual_y_px"][used]
nx, ny = 16, 12
ix = np.clip((x / 1024 * nx).astype(int), 0, nx - 1)
iy = np.clip((y / 768 * ny).astype(int), 0, ny - 1)
cell = iy * nx + ix
count = np.bincount(cell, minlength=nx * ny)
mean_x = np.bincount(cell, rx, nx * ny) / np.maximum(count, 1)
mean_y = np.bincount(cell, ry, nx * ny) / np.maximum(count, 1)
cx, cy = np.meshgrid((np.arange(nx) + 0.5) * 1024 / nx, (np.arange(ny) + 0.5) * 768 / ny)
keep = count >= 3
fig, ax = plt.subplots(figsize=(7, 5.6), dpi=80)
ax.scatter(x, y, s=2, c="0.75", label=f"{used.sum()} stars used")
q = ax.quiver(cx.ravel()[keep], cy.ravel()[keep], mean_x[keep], mean_y[keep], angles="xy", scale_units="xy",
              scale=0.0012, color="C3", width=0.004)
ax.quiverkey(q, 0.95, -0.1, 0.05, "0.05 px", labelpos="W")
ax.set_xlim(0, 1024), ax.set_ylim(768, 0), ax.set_aspect("equal")
ax.set_xlabel("x (px)"), ax.set_ylabel("y (px)")
ax.set_title(f"tetra3, 8 frames: mean residual per cell (RMS {run.fit['residual_rms_px']:.3f} px)", fontsize=10)
ax.legend(loc="lower left", fontsize=8)
fig.tight_layout()
fig.savefig(os.path.join(out, "residuals.png"))
print("wrote", os.path.join(out, "residuals.png"))
