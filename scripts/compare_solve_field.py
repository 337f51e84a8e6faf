#!/usr/bin/python3
"""starcal vs astrometry.net solve-field on the real tetra3 frames (run by hand).

    scripts/compare_solve_field.py --starcal BUILD/tools/starcal --work DIR [--jpeg] [--orders 1 2 3]

Needs the Debian packages astrometry.net and astrometry-data-tycho2-10-19 (index files 10-19,
36 MB, all used) and python3-numpy / python3-astropy (hence /usr/bin/python3).

Steps:
1. writes the manifest (scripts/real_tetra3_manifest.py), builds the pattern database once
   (`starcal catalog build`), runs `starcal identify` (blind solution, timed) and
   `starcal calibrate --holdout` with --calibrate-args (calibration + leave-one-frame-out);
2. for each frame and SIP order, runs solve-field on an xylist of starcal's identified stars
   (the same centroids, so the star set is like-for-like: solve-field matches a subset of them to
   Tycho-2 and fits its WCS + SIP to that subset), and once on the image itself (its own source
   extraction, SIP order 2) for the speed comparison;
3. residuals, per axis, px, always on the same stars for both tools (starcal's held-out stars
   kept by its 5-sigma rule; starcal's side is its held-out residual: frame fitted only for
   attitude, calibration from the other 7 frames):
   - "fit": the stars solve-field matched and fitted (its .corr file): its WCS + SIP applied to the
     Tycho-2 index positions it fitted, minus the centroid (the RMS its own per-frame fit reaches);
   - "all" and "unfitted": every starcal star of the frame, and those solve-field did not fit, with
     solve-field's WCS applied to the star's astrometric ICRS place at the frame time (starcal's
     apparent direction, geocentric, with aberration and light deflection removed by astropy's
     GCRS -> ICRS, i.e. ERFA): an out-of-sample test of solve-field's WCS;
4. compares starcal's blind boresight and roll (identification, nominal pinhole centred on the
   sensor) with solve-field's at the image centre (roll per SPEC section 3, from the local east);
5. writes DIR/comparison.json and prints a markdown table for docs/validation.md.
"""
import argparse
import csv
import json
import math
import os
import subprocess
import sys
import time

import numpy as np
import warnings

import astropy.units as u
from astropy.coordinates import GCRS, ICRS, SkyCoord
from astropy.io import fits
from astropy.time import Time
from astropy.wcs import WCS, FITSFixedWarning

warnings.simplefilter("ignore", FITSFixedWarning)

HERE = os.path.dirname(os.path.abspath(__file__))
WIDTH, HEIGHT, PITCH_UM = 1024, 768, 6.9


def run(cmd, **kw):
    t0 = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True, **kw)
    dt = time.perf_counter() - t0
    if p.returncode != 0:
        sys.exit(f"failed ({p.returncode}): {' '.join(cmd)}\n{p.stderr[-2000:]}")
    return p.stdout, dt


def read_csv(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def unit(ra_deg, dec_deg):
    ra, dec = math.radians(ra_deg), math.radians(dec_deg)
    return np.array([math.cos(dec) * math.cos(ra), math.cos(dec) * math.sin(ra), math.sin(dec)])


def east_north(b):
    e = np.cross([0.0, 0.0, 1.0], b)
    e /= np.linalg.norm(e)
    return e, np.cross(b, e)


def roll_of(b, x_axis):
    """SPEC section 3: X = cos(roll) e + sin(roll) n at the boresight b."""
    e, n = east_north(b)
    return math.degrees(math.atan2(np.dot(x_axis, n), np.dot(x_axis, e)))


def quat_matrix(w, x, y, z):
    """Rotation matrix of the unit quaternion (w, x, y, z): cam_from_icrs."""
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def angle_arcsec(a, b):
    return math.degrees(math.atan2(np.linalg.norm(np.cross(a, b)), np.dot(a, b))) * 3600


def wrap_deg(a):
    return (a + 180.0) % 360.0 - 180.0


def rms(d):
    d = np.asarray(d, dtype=float)
    return float(np.sqrt(np.mean(d ** 2))) if len(d) else None


def astrometric_icrs(ra_deg, dec_deg, time_utc):
    """Apparent geocentric direction (GCRS) -> astrometric ICRS place, both at the frame time."""
    t = Time(time_utc.replace("Z", ""), scale="utc")
    c = SkyCoord(ra=np.asarray(ra_deg) * u.deg, dec=np.asarray(dec_deg) * u.deg, frame=GCRS(obstime=t))
    i = c.transform_to(ICRS())
    return i.ra.deg, i.dec.deg


def kabsch(a, b):
    """Rotation Q (3x3) minimising sum |a_i - Q b_i|^2 for unit vectors a_i, b_i (rows)."""
    h = np.asarray(a).T @ np.asarray(b)
    u_, _, vt = np.linalg.svd(h)
    d = np.sign(np.linalg.det(u_ @ vt))
    return u_ @ np.diag([1.0, 1.0, d]) @ vt


def unit_rows(ra_deg, dec_deg):
    ra, dec = np.radians(np.asarray(ra_deg)), np.radians(np.asarray(dec_deg))
    return np.column_stack([np.cos(dec) * np.cos(ra), np.cos(dec) * np.sin(ra), np.sin(dec)])


def ra_dec_rows(v):
    v = np.asarray(v) / np.linalg.norm(v, axis=1)[:, None]
    return np.degrees(np.arctan2(v[:, 1], v[:, 0])) % 360, np.degrees(np.arcsin(np.clip(v[:, 2], -1, 1)))


def unrefract_rows(v, refraction):
    """Refracted (observed) unit vectors -> vacuum ones with starcal's estimated law: each turned
    away from the zenith by A tan(z) + B tan^3(z) of its zenith distance (refraction_model.h)."""
    z = unit(refraction["zenith_ra_deg"], refraction["zenith_dec_deg"])
    a = math.radians(refraction["a_arcsec"] / 3600.0)
    b = math.radians(refraction["b_arcsec"] / 3600.0)
    out = []
    for d in np.asarray(v):
        c = float(np.dot(z, d))
        t = math.sqrt(max(0.0, 1.0 - c * c)) / c
        w = c * d - z  # tangent at d, away from the zenith, length sin(z)
        w /= np.linalg.norm(w)
        ang = a * t + b * t ** 3
        out.append(math.cos(ang) * d + math.sin(ang) * w)
    return np.array(out)


def grid_pixels(nx=17, ny=13):
    xs, ys = np.meshgrid(np.linspace(0, WIDTH - 1, nx), np.linspace(0, HEIGHT - 1, ny))
    return xs.ravel(), ys.ravel()


def fitted_rotation_diff(sky_sc, sky_sf, cam_rays):
    """Best-fit rotation between two pixel->sky mappings over the whole sensor: starcal's camera
    axes in ICRS (rotation cam_rays -> sky_sc) and the same axes carried by the best rotation
    sky_sc -> sky_sf. Returns (roll difference starcal - solve-field in deg, boresight tilt in ")."""
    c_sc = kabsch(sky_sc, cam_rays)        # icrs_from_cam of starcal (astrometric places)
    c_sf = kabsch(sky_sf, sky_sc) @ c_sc   # the same camera, solve-field's sky
    roll_sc = roll_of(c_sc[:, 2], c_sc[:, 0])
    roll_sf = roll_of(c_sf[:, 2], c_sf[:, 0])
    return wrap_deg(roll_sc - roll_sf), angle_arcsec(c_sc[:, 2], c_sf[:, 2])


def solve_field(xy_path, out_dir, order, base, image=None, reuse=False):
    if reuse and os.path.exists(os.path.join(out_dir, base + ".wcs")):
        return os.path.join(out_dir, base + ".wcs"), None
    cmd = ["solve-field", "--overwrite", "--no-plots", "--crpix-center", "--tweak-order", str(order),
           "--scale-units", "degwidth", "--scale-low", "9", "--scale-high", "14", "--cpulimit", "120",
           "--dir", out_dir, "--out", base, "--new-fits", "none", "--index-xyls", "none", "--rdls", "none",
           "--solved", "none", "--match", "none"]
    if image:
        cmd += ["--downsample", "2", image]
    else:
        cmd += ["--width", str(WIDTH), "--height", str(HEIGHT), "--x-column", "X", "--y-column", "Y",
                "--sort-column", "FLUX", xy_path]
    _, dt = run(cmd)
    wcs_path = os.path.join(out_dir, base + ".wcs")
    if not os.path.exists(wcs_path):
        return None, dt
    return wcs_path, dt


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--starcal", required=True, help="the starcal executable")
    ap.add_argument("--work", required=True, help="work folder (created)")
    ap.add_argument("--shared", default=os.environ.get("STARCAL_SHARED_DIR", "/work/shared"))
    ap.add_argument("--jpeg", action="store_true", help="use the JPEG copies")
    ap.add_argument("--orders", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--skip-image-solve", action="store_true", help="no solve-field run on the images")
    ap.add_argument("--reuse", action="store_true", help="reuse solve-field outputs of an earlier run (no timing)")
    ap.add_argument("--calibrate-args",
                    default="--distortion-degree 3 --sigma-floor-px 0.05 --refraction estimate --pixel-phase 1",
                    help="options of `starcal calibrate --holdout` (default: the ground models of docs/validation.md; "
                         "'--distortion-degree 3' for the defaults)")
    ap.add_argument("--solve-corrected-centroids", action="store_true",
                    help="give solve-field the centroids corrected by starcal's estimated pixel phase "
                         "(calibration.json pixel_phase), in solve_<kind>_corrected/")
    ap.add_argument("--tag", default="", help="suffix of the run folder and comparison file (several settings)")
    a = ap.parse_args()
    kind = "jpeg" if a.jpeg else "tiff"
    work = os.path.abspath(a.work)
    os.makedirs(work, exist_ok=True)
    db = os.path.join(work, "patterns_tetra3.db")
    out, _ = run([sys.executable, os.path.join(HERE, "real_tetra3_manifest.py"), work, "--shared", a.shared,
                  "--pattern-database", db])
    manifest = os.path.join(work, f"manifest_{kind}.json")
    if not os.path.exists(db):
        out, dt = run([a.starcal, "catalog", "build", "--camera", str(WIDTH), str(HEIGHT), str(PITCH_UM), "35",
                       "--epoch-jyear", "2019.57", "--out", db])
        print(out.strip(), f"[{dt:.1f} s wall]")
    ident_dir, run_dir = os.path.join(work, f"identify_{kind}"), os.path.join(work, f"run_{kind}{a.tag}")
    _, t_identify = run([a.starcal, "identify", manifest, "--out", ident_dir, "--threads", "1", "--quiet"])
    out, t_run = run([a.starcal, "calibrate", manifest, "--out", run_dir, "--holdout", "--quiet"]
                     + a.calibrate_args.split())
    print(out.strip())
    ident = {r["frame_id"]: r for r in read_csv(os.path.join(ident_dir, "frames.csv"))}
    stars = read_csv(os.path.join(run_dir, "stars.csv"))
    held = read_csv(os.path.join(run_dir, "holdout_stars.csv"))
    holdout = {r["frame_id"]: r for r in read_csv(os.path.join(run_dir, "holdout.csv"))}
    frames = sorted(ident)
    calibrated = {r["frame_id"]: r for r in read_csv(os.path.join(run_dir, "frames.csv"))}
    # Camera-frame rays of the image centre and one pixel to its right, calibrated model.
    centre_csv = os.path.join(work, "centre_pixels.csv")
    with open(centre_csv, "w") as f:
        f.write("x_px,y_px\n%.1f,%.1f\n%.1f,%.1f\n" % ((WIDTH - 1) / 2, (HEIGHT - 1) / 2, (WIDTH + 1) / 2, (HEIGHT - 1) / 2))
    out, _ = run([a.starcal, "map", "--calibration", os.path.join(run_dir, "calibration.json"), "--pixels", centre_csv])
    rows = list(csv.DictReader(out.splitlines()))
    centre_rays = [np.array([float(r["X"]), float(r["Y"]), float(r["Z"])]) for r in rows]
    images = {f["id"]: f["image"] for f in json.load(open(manifest))["frames"]}
    # Whole-sensor grid for the best-fit-rotation roll (issue 4): camera rays of the calibrated
    # model (`starcal map`) and of the nominal pinhole centred on the sensor (the blind solution).
    gx, gy = grid_pixels()
    grid_csv = os.path.join(work, "grid_pixels.csv")
    with open(grid_csv, "w") as f:
        f.write("x_px,y_px\n" + "".join("%.3f,%.3f\n" % p for p in zip(gx, gy)))
    out, _ = run([a.starcal, "map", "--calibration", os.path.join(run_dir, "calibration.json"), "--pixels", grid_csv])
    grid_rays_cal = np.array([[float(r["X"]), float(r["Y"]), float(r["Z"])] for r in csv.DictReader(out.splitlines())])
    grid_rays_pin = np.column_stack([(gx - (WIDTH - 1) / 2) * PITCH_UM * 1e-3, (gy - (HEIGHT - 1) / 2) * PITCH_UM * 1e-3,
                                     np.full(gx.shape, 35.0)])
    grid_rays_pin /= np.linalg.norm(grid_rays_pin, axis=1)[:, None]
    calibration_json = json.load(open(os.path.join(run_dir, "calibration.json")))
    refraction = calibration_json.get("refraction")
    phase = calibration_json.get("pixel_phase") if a.solve_corrected_centroids else None
    if a.solve_corrected_centroids and not phase:
        sys.exit("--solve-corrected-centroids: the calibration has no pixel_phase (add --pixel-phase to --calibrate-args)")

    def sf_xy(x, y):
        """The centroid handed to solve-field (0-based px): starcal's, or pixel-phase corrected."""
        x, y = float(x), float(y)
        if not phase:
            return x, y
        def corr(c, coeffs):
            ph = c - round(c)
            return c + sum(ak * math.sin(2 * math.pi * (k + 1) * ph) for k, ak in enumerate(coeffs))
        return corr(x, phase["x_sin_px"]), corr(y, phase["y_sin_px"])

    result = {"kind": kind, "starcal_identify_s": t_identify, "starcal_run_holdout_s": t_run, "frames": {}}
    for fid in frames:
        sdir = os.path.join(work, f"solve_{kind}" + ("_corrected" if phase else ""), fid)
        os.makedirs(sdir, exist_ok=True)
        fr_stars = [s for s in stars if s["frame_id"] == fid]
        fr_stars.sort(key=lambda s: -float(s["flux"]))
        xy = os.path.join(sdir, "xy.fits")
        sf_pos = [sf_xy(s["x_px"], s["y_px"]) for s in fr_stars]
        cols = [fits.Column(name="X", format="D", array=np.array([p[0] + 1 for p in sf_pos])),
                fits.Column(name="Y", format="D", array=np.array([p[1] + 1 for p in sf_pos])),
                fits.Column(name="FLUX", format="D", array=np.array([float(s["flux"]) for s in fr_stars]))]
        fits.BinTableHDU.from_columns(cols).writeto(xy, overwrite=True)
        # starcal's held-out residuals of this frame, keyed by measured centroid.
        key = lambda x, y: (round(float(x), 3), round(float(y), 3))
        held_kept = [h for h in held if h["frame_id"] == fid and h["used"] == "1"]
        held_by_xy = {key(*sf_xy(h["x_px"], h["y_px"])): h for h in held_kept}  # by the xylist position
        time_utc = ident[fid]["time_utc"]
        ra_i, dec_i = astrometric_icrs([float(h["ra_apparent_deg"]) for h in held_kept],
                                       [float(h["dec_apparent_deg"]) for h in held_kept], time_utc)
        fr = {"stars_identified": len(fr_stars), "heldout_rms_all_px": float(holdout[fid]["heldout_rms_px"]),
              "orders": {}}
        # starcal's sky (astrometric ICRS places) at the grid: blind and calibrated.
        r_id, r_cal = ident[fid], calibrated[fid]
        m_blind = quat_matrix(float(r_id["qw"]), float(r_id["qx"]), float(r_id["qy"]), float(r_id["qz"]))
        m_cal = quat_matrix(float(r_cal["qw"]), float(r_cal["qx"]), float(r_cal["qy"]), float(r_cal["qz"]))
        sky_app_cal = grid_rays_cal @ m_cal  # rows: (M^T v)^T
        if refraction:
            sky_app_cal = unrefract_rows(sky_app_cal, refraction)
        sky_sc = {}
        for label, rays, app in (("blind", grid_rays_pin, grid_rays_pin @ m_blind), ("calibrated", grid_rays_cal, sky_app_cal)):
            ra_g, dec_g = astrometric_icrs(*ra_dec_rows(app), time_utc)
            sky_sc[label] = (unit_rows(ra_g, dec_g), rays)
        for order in a.orders:
            wcs_path, dt = solve_field(xy, sdir, order, f"sip{order}", reuse=a.reuse)
            entry = {"solve_s": dt, "solved": wcs_path is not None}
            if wcs_path:
                w = WCS(fits.getheader(wcs_path))
                corr = fits.getdata(os.path.join(sdir, f"sip{order}.corr"))
                px = w.all_world2pix(np.array(corr["index_ra"]), np.array(corr["index_dec"]), 1)
                d_sf, d_sc = [], []
                for i in range(len(corr)):
                    h = held_by_xy.get(key(corr["field_x"][i] - 1, corr["field_y"][i] - 1))
                    if h is None:
                        continue
                    d_sf.append((px[0][i] - corr["field_x"][i], px[1][i] - corr["field_y"][i]))
                    d_sc.append((float(h["dx_px"]), float(h["dy_px"])))
                fitted = {key(corr["field_x"][i] - 1, corr["field_y"][i] - 1) for i in range(len(corr))}
                # solve-field's WCS at starcal's stars (astrometric ICRS at the frame time).
                px_all = w.all_world2pix(ra_i, dec_i, 1)
                all_sf, all_sc, unf_sf, unf_sc = [], [], [], []
                for j, h in enumerate(held_kept):
                    hx, hy = sf_xy(h["x_px"], h["y_px"])
                    d = (px_all[0][j] - 1 - hx, px_all[1][j] - 1 - hy)
                    s = (float(h["dx_px"]), float(h["dy_px"]))
                    all_sf.append(d)
                    all_sc.append(s)
                    if key(hx, hy) not in fitted:
                        unf_sf.append(d)
                        unf_sc.append(s)
                # Roll and tilt from the best-fit rotation over the whole sensor (issue 4).
                sf_ra, sf_dec = w.all_pix2world(gx + 1, gy + 1, 1)
                sky_sf = unit_rows(sf_ra, sf_dec)
                for label, (sky, rays) in sky_sc.items():
                    droll, tilt = fitted_rotation_diff(sky, sky_sf, rays)
                    entry[f"{label}_fitted_roll_diff_deg"] = droll
                    entry[f"{label}_fitted_tilt_arcsec"] = tilt
                entry.update({
                    "matched_by_solve_field": int(len(corr)), "common_stars": int(len(d_sf)),
                    "solve_field_sip_rms_px": rms(d_sf), "starcal_heldout_rms_px": rms(d_sc),
                    "all_stars": len(all_sf), "solve_field_all_rms_px": rms(all_sf), "starcal_all_rms_px": rms(all_sc),
                    "unfitted_stars": len(unf_sf), "solve_field_unfitted_rms_px": rms(unf_sf),
                    "starcal_unfitted_rms_px": rms(unf_sc)})
                if order == 2:
                    # Blind boresight and roll at the image centre.
                    c = np.array([(WIDTH - 1) / 2 + 1, (HEIGHT - 1) / 2 + 1])
                    rd = w.all_pix2world(np.array([c[0], c[0] + 1]), np.array([c[1], c[1]]), 1)
                    b_sf = unit(rd[0][0], rd[1][0])
                    x_sf = unit(rd[0][1], rd[1][1]) - b_sf
                    x_sf -= np.dot(x_sf, b_sf) * b_sf
                    r = ident[fid]
                    m = quat_matrix(float(r["qw"]), float(r["qx"]), float(r["qy"]), float(r["qz"]))
                    b_app, x_app = m.T @ np.array([0.0, 0.0, 1.0]), m.T @ np.array([1.0, 0.0, 0.0])
                    # starcal's attitude refers to apparent directions (aberration included);
                    # solve-field's WCS to catalogue places: bring starcal's axes to ICRS places.
                    p2 = b_app + 1e-4 * x_app
                    ras = [math.degrees(math.atan2(v[1], v[0])) % 360 for v in (b_app, p2)]
                    decs = [math.degrees(math.asin(v[2] / np.linalg.norm(v))) for v in (b_app, p2)]
                    ra_i2, dec_i2 = astrometric_icrs(ras, decs, time_utc)
                    b_sc = unit(ra_i2[0], dec_i2[0])
                    x_sc = unit(ra_i2[1], dec_i2[1]) - b_sc
                    x_sc -= np.dot(x_sc, b_sc) * b_sc
                    x_sc /= np.linalg.norm(x_sc)
                    fr["boresight_diff_apparent_arcsec"] = angle_arcsec(b_sf, b_app)
                    fr["boresight_diff_arcsec"] = angle_arcsec(b_sf, b_sc)
                    # Calibrated: starcal's model (distortion, principal point) and fitted attitude,
                    # the same two pixels as solve-field, apparent -> ICRS places.
                    rc = calibrated[fid]
                    mc = quat_matrix(float(rc["qw"]), float(rc["qx"]), float(rc["qy"]), float(rc["qz"]))
                    pts = [mc.T @ v for v in centre_rays]
                    if refraction:
                        pts = list(unrefract_rows(pts, refraction))
                    ra_c, dec_c = astrometric_icrs([math.degrees(math.atan2(v[1], v[0])) % 360 for v in pts],
                                                   [math.degrees(math.asin(v[2] / np.linalg.norm(v))) for v in pts],
                                                   time_utc)
                    bc = unit(ra_c[0], dec_c[0])
                    xc = unit(ra_c[1], dec_c[1]) - bc
                    xc -= np.dot(xc, bc) * bc
                    fr["calibrated_boresight_diff_arcsec"] = angle_arcsec(b_sf, bc)
                    fr["calibrated_roll_diff_deg"] = wrap_deg(roll_of(bc, xc / np.linalg.norm(xc))
                                                              - roll_of(b_sf, x_sf / np.linalg.norm(x_sf)))
                    fr["roll_diff_deg"] = wrap_deg(roll_of(b_sc, x_sc) - roll_of(b_sf, x_sf / np.linalg.norm(x_sf)))
                    fr["starcal_roll_deg"] = roll_of(b_sc, x_sc)
                    fr["frames_csv_roll_deg"] = float(r["roll_deg"])
            fr["orders"][str(order)] = entry
        if not a.skip_image_solve:
            wcs_path, dt = solve_field(None, sdir, 2, "image", image=images[fid], reuse=a.reuse)
            fr["solve_field_image_s"] = dt
            fr["solve_field_image_solved"] = wcs_path is not None
        result["frames"][fid] = fr
        print(fid, json.dumps(fr))

    # Pooled figures per order over the common stars.
    summary = {}
    for order in a.orders:
        s = {}
        for label, count, sf_key, sc_key in (("fit", "common_stars", "solve_field_sip_rms_px", "starcal_heldout_rms_px"),
                                             ("all", "all_stars", "solve_field_all_rms_px", "starcal_all_rms_px"),
                                             ("unfitted", "unfitted_stars", "solve_field_unfitted_rms_px",
                                              "starcal_unfitted_rms_px")):
            sf, sc, n = 0.0, 0.0, 0
            for fr in result["frames"].values():
                e = fr["orders"][str(order)]
                if e.get(count):
                    k = e[count]
                    sf += e[sf_key] ** 2 * k
                    sc += e[sc_key] ** 2 * k
                    n += k
            s[label] = {"stars": n, "solve_field_rms_px": math.sqrt(sf / n) if n else None,
                        "starcal_heldout_rms_px": math.sqrt(sc / n) if n else None}
        summary[str(order)] = s
    result["pooled"] = summary
    result["calibrate_args"] = a.calibrate_args
    with open(os.path.join(work, f"comparison_{kind}{a.tag}.json"), "w") as f:
        json.dump(result, f, indent=2)

    print(f"\n| frame | stars | starcal held-out (all kept) px | "
          + " | ".join(f"SIP{o}: common / sf px / starcal px" for o in a.orders)
          + " | blind boresight diff \" | blind roll diff deg | calibrated boresight diff \" | calibrated roll diff deg"
          + " | solve-field xy s | solve-field image s |")
    print("|" + "---|" * (8 + len(a.orders)))
    for fid, fr in result["frames"].items():
        cells = []
        for o in a.orders:
            e = fr["orders"][str(o)]
            cells.append(f"{e.get('common_stars', 0)} / {e.get('solve_field_sip_rms_px') or float('nan'):.4f} / "
                         f"{e.get('starcal_heldout_rms_px') or float('nan'):.4f}" if e["solved"] else "not solved")
        print(f"| {fid} | {fr['stars_identified']} | {fr['heldout_rms_all_px']:.4f} | " + " | ".join(cells)
              + f" | {fr.get('boresight_diff_arcsec', float('nan')):.2f} | {fr.get('roll_diff_deg', float('nan')):+.4f}"
              + f" | {fr.get('calibrated_boresight_diff_arcsec', float('nan')):.2f}"
              + f" | {fr.get('calibrated_roll_diff_deg', float('nan')):+.4f}"
              + f" | {(fr['orders'].get('2', {}).get('solve_s') or float('nan')):.2f}"
              + f" | {(fr.get('solve_field_image_s') or float('nan')):.2f} |")
    print("\n| frame | " + " | ".join(f"SIP{o} blind roll / calibrated roll (deg), tilt (\")" for o in a.orders) + " |")
    print("|" + "---|" * (1 + len(a.orders)))
    for fid, fr in result["frames"].items():
        cells = []
        for o in a.orders:
            e = fr["orders"][str(o)]
            cells.append(f"{e.get('blind_fitted_roll_diff_deg', float('nan')):+.4f} / "
                         f"{e.get('calibrated_fitted_roll_diff_deg', float('nan')):+.4f}, "
                         f"{e.get('blind_fitted_tilt_arcsec', float('nan')):.2f} / "
                         f"{e.get('calibrated_fitted_tilt_arcsec', float('nan')):.2f}" if e["solved"] else "not solved")
        print(f"| {fid} | " + " | ".join(cells) + " |")
    for o, s in summary.items():
        for label, v in s.items():
            if v["stars"]:
                print(f"pooled SIP order {o}, {label} stars ({v['stars']}): solve-field {v['solve_field_rms_px']:.4f} px, "
                      f"starcal held-out {v['starcal_heldout_rms_px']:.4f} px (per axis)")
    print(f"starcal identify (detect + lost-in-space + guided match, 1 thread, db loaded): {t_identify:.2f} s for "
          f"{len(frames)} frames; run with hold-out: {t_run:.2f} s")


if __name__ == "__main__":
    main()
