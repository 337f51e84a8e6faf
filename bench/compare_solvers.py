#!/usr/bin/python3
"""Blind star identification: starcal vs astrometry.net (solve-field) vs cedar-solve (tetra3).

    bench/compare_solvers.py --starcal BUILD/tools/starcal --solve-field /usr/bin/solve-field \
        --tetra3-dir DIR --tetra3-db DB.npz --work WORK [--doc docs/identification.md]

Same frames for every solver: the 8 real 16-bit tetra3 frames of the shared data and frames of
three simulated cameras (`starcal simulate --images`, 1024 x 768 px of 6.9 um, fields of 5, 11.4
and 40 deg wide, 8 pointings each). Rows (each solver on every frame):
- starcal `identify`, one process per frame, manifest with the focal length (today's contract),
  pattern database built beforehand per camera with `starcal catalog build` (timed separately);
- starcal with `focal_length_mm` left out of the manifest (and no pattern database): if this
  starcal refuses that manifest, the row says so with starcal's one-line message;
- solve-field with no scale hint, and with the true width +-10 % (`--scale-units degwidth`);
- tetra3 (cedar-solve, imported from --tetra3-dir, run in this process) with no field of view,
  and with the field of view +-10 %, its own centroider (`get_centroids_from_image`, defaults).
Times: per frame. solve-field and starcal: process wall time and CPU time (user + sys of the
child); starcal also its in-process identification time when frames.csv has one (an
`identify_ms`/`identification_ms`/`time_ms` column). tetra3: in process (centroiding + solve,
perf_counter). The real TIFFs are converted once to FITS (float32, not timed) for solve-field and
tetra3; starcal reads the TIFFs themselves.
Attitude agreement: the sky direction of the sensor-centre pixel and the roll of the +x pixel
axis about it (SPEC section 3, from local east), against the truth (simulated; the truth's
centre-pixel direction from its attitude, focal length and principal point, pinhole: distortion
at 4 px from the principal point is negligible) or against starcal's identification with the
focal length (real frames). starcal's and the truth's attitudes refer to apparent directions;
solve-field's and tetra3's to catalogue places: directions are brought to astrometric ICRS
places with astropy (GCRS -> ICRS) before comparing. A frame counts as identified when solved
with the centre-pixel direction within 0.1 deg of the reference; solved but farther is wrong.

Needs: Debian astrometry.net + astrometry-data-tycho2-10-19 (index files 4110-4119), python3-numpy,
-scipy, -astropy, -pil (reading the TIFFs). tetra3 is not packaged: --tetra3-dir is a folder
holding its `tetra3` package (not part of this repository); --tetra3-db a database made with
its own Tetra3.generate_database (see docs/identification.md for the one used).
"""
import argparse
import csv
import json
import math
import os
import re
import resource
import shutil
import statistics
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
REPO = os.path.dirname(HERE)
WIDTH, HEIGHT, PITCH_UM = 1024, 768, 6.9
IDENTIFIED_DEG = 0.1
# Simulated cameras: name -> (focal length mm, label). 1024 x 768 px of 6.9 um, tetra3 preset
# otherwise (its principal-point offset, Brown-Conrady distortion and f/1.9).
SIM_CAMERAS = {"sim5": (81.0, "5.0 deg"), "sim12": (35.0, "11.5 deg"), "sim40": (9.7, "40.0 deg")}
POINTINGS = [(20, -60, 10), (65, -30, 47), (110, 0, 84), (155, 30, 121), (200, 60, 158),
             (245, -45, 195), (290, 15, 232), (335, 75, 269)]


def fov_width_deg(focal_mm):
    return math.degrees(2 * math.atan(WIDTH * PITCH_UM * 1e-3 / 2 / focal_mm))


def run_timed(cmd, check=True, **kw):
    """Runs cmd; returns (CompletedProcess, wall s, CPU s of the child: user + sys)."""
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True, **kw)
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
    if check and p.returncode != 0:
        sys.exit(f"failed ({p.returncode}): {' '.join(cmd)}\n{p.stderr[-2000:]}")
    return p, wall, cpu


def unit(ra_deg, dec_deg):
    ra, dec = math.radians(ra_deg), math.radians(dec_deg)
    return np.array([math.cos(dec) * math.cos(ra), math.cos(dec) * math.sin(ra), math.sin(dec)])


def ra_dec(v):
    v = np.asarray(v, dtype=float) / np.linalg.norm(v)
    return math.degrees(math.atan2(v[1], v[0])) % 360, math.degrees(math.asin(max(-1.0, min(1.0, v[2]))))


def angle_deg(a, b):
    return math.degrees(math.atan2(np.linalg.norm(np.cross(a, b)), np.dot(a, b)))


def roll_of(b, x_axis):
    """SPEC section 3: X = cos(roll) e + sin(roll) n at the boresight b (x made orthogonal to b)."""
    x = np.asarray(x_axis, dtype=float) - np.dot(x_axis, b) * b
    e = np.cross([0.0, 0.0, 1.0], b)
    e /= np.linalg.norm(e)
    n = np.cross(b, e)
    return math.degrees(math.atan2(np.dot(x, n), np.dot(x, e)))


def wrap_deg(a):
    return (a + 180.0) % 360.0 - 180.0


def quat_matrix(w, x, y, z):
    """Rotation matrix of the unit quaternion (w, x, y, z): cam_from_icrs."""
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def apparent_to_icrs(v, time_utc):
    """Apparent geocentric direction (GCRS) -> astrometric ICRS place at the frame time."""
    ra, dec = ra_dec(v)
    c = SkyCoord(ra=ra * u.deg, dec=dec * u.deg, frame=GCRS(obstime=Time(time_utc.replace("Z", ""), scale="utc")))
    i = c.transform_to(ICRS())
    return unit(i.ra.deg, i.dec.deg)


def axes_icrs(b_app, x_app, time_utc):
    """(centre direction, +x pixel direction) of apparent directions -> ICRS places."""
    b = apparent_to_icrs(b_app, time_utc)
    p = apparent_to_icrs(b_app + 1e-4 * x_app / np.linalg.norm(x_app), time_utc)
    return b, p - b


def pinhole_axes(m_cam_from_icrs, focal_mm, pp_offset_um=(0.0, 0.0)):
    """Apparent sky direction of the sensor-centre pixel and of the +x pixel axis."""
    ray = np.array([-pp_offset_um[0] * 1e-3, -pp_offset_um[1] * 1e-3, focal_mm])
    ray /= np.linalg.norm(ray)
    return m_cam_from_icrs.T @ ray, m_cam_from_icrs.T @ np.array([1.0, 0.0, 0.0])


# ----------------------------------------------------------------------------------- frame sets
def prepare_real(a, work):
    """The 8 real frames: starcal manifests (scripts/real_tetra3_manifest.py) and FITS copies."""
    d = os.path.join(work, "real")
    os.makedirs(d, exist_ok=True)
    run_timed([sys.executable, os.path.join(REPO, "scripts", "real_tetra3_manifest.py"), d, "--shared", a.shared])
    m = json.load(open(os.path.join(d, "manifest_tiff.json")))
    from PIL import Image
    frames = []
    for fr in m["frames"]:
        fits_path = os.path.join(d, fr["id"] + ".fits")
        if not os.path.exists(fits_path):
            fits.PrimaryHDU(np.asarray(Image.open(fr["image"]), dtype=np.float32)).writeto(fits_path)
        frames.append({"id": fr["id"], "time_utc": fr["time_utc"], "image": fr["image"], "fits": fits_path,
                       "frame_json": fr})
    return {"name": "real", "label": "real tetra3 (11.4 deg)", "camera": m["camera"], "catalog": m["catalog"],
            "fov_deg": fov_width_deg(35.0), "focal_mm": 35.0, "frames": frames, "truth": None,
            "epoch_jyear": 2019.57}


def prepare_sim(a, work, name):
    focal, label = SIM_CAMERAS[name]
    frames, camera, catalog = [], None, None
    for k, (ra, dec, roll) in enumerate(POINTINGS[: a.sim_frames]):
        d = os.path.join(work, name, f"p{k}")
        if not os.path.exists(os.path.join(d, "truth.json")):
            run_timed([a.starcal, "simulate", "--preset", "tetra3", "--focal-mm", str(focal), "--images", "--mode", "static",
                       "--frames", "1", "--ra", str(ra), "--dec", str(dec), "--roll", str(roll), "--seed", str(k + 1),
                       "--quiet", "--out", d])
        m = json.load(open(os.path.join(d, "manifest.json")))
        t = json.load(open(os.path.join(d, "truth.json")))
        fr, tr = m["frames"][0], t["frames"][0]
        camera, catalog = m["camera"], m.get("catalog", {})
        image = fr["image"] if os.path.isabs(fr["image"]) else os.path.join(d, fr["image"])
        frames.append({"id": f"{name}_p{k}", "time_utc": tr["time_utc"], "image": image, "fits": image,
                       "frame_json": dict(fr, id=f"{name}_p{k}", image=image), "truth": tr,
                       "truth_camera": t["camera"]})
    return {"name": name, "label": f"simulated {label}", "camera": camera, "catalog": catalog,
            "fov_deg": fov_width_deg(focal), "focal_mm": focal, "frames": frames, "truth": True,
            "epoch_jyear": 2016.5}


def truth_axes(fr):
    """Truth: apparent centre-pixel direction and +x axis (pinhole with the true principal point)."""
    q = fr["truth"]["cam_from_icrs"]
    m = quat_matrix(*q)  # (w, x, y, z)
    cam = fr["truth_camera"]
    pp_um = [1000.0 * c for c in cam["principal_point_offset_mm"]]  # from the sensor centre
    return pinhole_axes(m, fr["truth"]["focal_length_mm"], pp_um)


# ----------------------------------------------------------------------------------- solvers
def starcal_rows(a, work, fset, with_focal, db):
    """One `starcal identify` process per frame. Returns {frame id: result} or an error string."""
    out = {}
    for fr in fset["frames"]:
        d = os.path.join(work, "starcal_" + ("f" if with_focal else "nof"), fr["id"])
        os.makedirs(d, exist_ok=True)
        cam = dict(fset["camera"])
        cat = dict(fset["catalog"] or {})
        if with_focal:
            cam["focal_length_mm"] = fset["focal_mm"] if fset["truth"] is None else cam["focal_length_mm"]
            cat["pattern_database"] = db
        else:
            cam.pop("focal_length_mm", None)
            cat.pop("pattern_database", None)
        manifest = {"camera": cam, "catalog": cat, "frames": [fr["frame_json"]]}
        mpath = os.path.join(d, "manifest.json")
        json.dump(manifest, open(mpath, "w"), indent=1)
        p, wall, cpu = run_timed([a.starcal, "identify", mpath, "--out", os.path.join(d, "out"), "--threads", "1",
                                  "--quiet"], check=False)
        rows_path = os.path.join(d, "out", "frames.csv")
        if p.returncode != 0 and not os.path.exists(rows_path):
            msg = (p.stderr.strip().splitlines() or ["exit %d" % p.returncode])[-1]
            if "focal" in msg or "required" in msg or "missing" in msg:
                return msg  # the manifest itself is refused: the row cannot be run
            out[fr["id"]] = {"solved": False, "wall_s": wall, "cpu_s": cpu, "note": msg}
            continue
        row = list(csv.DictReader(open(rows_path)))[0]
        solved = row.get("identified", row.get("status", "1")) in ("1", "true", "identified", "ok")
        if not row.get("qw"):
            solved = False
        res = {"solved": solved, "wall_s": wall, "cpu_s": cpu}
        for key in ("identify_ms", "identification_ms", "time_ms", "identify_time_ms"):
            if row.get(key):
                res["inproc_s"] = float(row[key]) / 1000
        if solved:
            m = quat_matrix(float(row["qw"]), float(row["qx"]), float(row["qy"]), float(row["qz"]))
            f_mm = float(row.get("focal_length_mm") or row.get("fitted_focal_length_mm") or fset["focal_mm"])
            b_app, x_app = pinhole_axes(m, f_mm)
            res["axes"] = axes_icrs(b_app, x_app, fr["time_utc"])
        out[fr["id"]] = res
    return out


def solve_field_rows(a, work, fset, scale):
    out = {}
    for fr in fset["frames"]:
        d = os.path.join(work, "solve_field_" + ("scale" if scale else "noscale"), fr["id"])
        shutil.rmtree(d, ignore_errors=True)
        os.makedirs(d)
        cmd = [a.solve_field, "--overwrite", "--no-plots", "--no-remove-lines", "--cpulimit", str(a.cpulimit),
               "--dir", d, "--out", "sf", "--new-fits", "none", "--index-xyls", "none", "--rdls", "none",
               "--corr", "none", "--match", "none", "--solved", "none"]
        if scale:
            w = fset["fov_deg"]
            cmd += ["--scale-units", "degwidth", "--scale-low", "%.3f" % (0.9 * w), "--scale-high", "%.3f" % (1.1 * w)]
        p, wall, cpu = run_timed(cmd + [fr["fits"]], check=False)
        wcs_path = os.path.join(d, "sf.wcs")
        res = {"solved": os.path.exists(wcs_path), "wall_s": wall, "cpu_s": cpu}
        if res["solved"]:
            w = WCS(fits.getheader(wcs_path))
            cx, cy = (WIDTH - 1) / 2 + 1, (HEIGHT - 1) / 2 + 1
            rd = w.all_pix2world(np.array([cx, cx + 1]), np.array([cy, cy]), 1)
            b = unit(rd[0][0], rd[1][0])
            res["axes"] = (b, unit(rd[0][1], rd[1][1]) - b)
        elif p.returncode != 0:
            res["note"] = (p.stderr.strip().splitlines() or [""])[-1]
        out[fr["id"]] = res
    return out


def tetra3_rows(a, t3, fset, scale):
    import tetra3
    out = {}
    for fr in fset["frames"]:
        img = fits.getdata(fr["fits"]).astype(np.float32)
        t0 = time.perf_counter()
        c0 = time.process_time()
        centroids = tetra3.get_centroids_from_image(img)
        kw = {"fov_estimate": fset["fov_deg"], "fov_max_error": 0.1 * fset["fov_deg"]} if scale else {}
        sol = t3.solve_from_centroids(centroids, (img.shape[0], img.shape[1]), solve_timeout=a.tetra3_timeout_ms,
                                      return_rotation_matrix=True, **kw)
        res = {"solved": sol["status"] == tetra3.MATCH_FOUND, "inproc_s": time.perf_counter() - t0,
               "cpu_s": time.process_time() - c0, "centroids": len(centroids), "status": sol["status"]}
        if res["solved"]:
            r = np.array(sol["rotation_matrix"])
            # tetra3's camera: row 0 the boresight (image centre), row 1 towards -x pixel.
            res["axes"] = (r[0] / np.linalg.norm(r[0]), -r[1])
            res["fov_deg"] = sol["FOV"]
        out[fr["id"]] = res
    return out


# ----------------------------------------------------------------------------------- scoring
def score(rows, fset, reference):
    """Adds 'ok' / 'wrong' and errors to each frame result; reference: {id: (b, x)} ICRS."""
    if isinstance(rows, str):
        return rows
    for fid, r in rows.items():
        ref = reference.get(fid)
        if r.get("solved") and ref is not None:
            b_err = angle_deg(r["axes"][0], ref[0])
            r["centre_err_arcsec"] = b_err * 3600
            r["roll_err_deg"] = abs(wrap_deg(roll_of(r["axes"][0], r["axes"][1]) - roll_of(ref[0], ref[1])))
            r["ok"] = b_err <= IDENTIFIED_DEG
            r["wrong"] = not r["ok"]
        else:
            r["ok"], r["wrong"] = False, False
    return rows


def summarise(rows, n):
    if isinstance(rows, str):
        return {"error": rows}
    ok = [r for r in rows.values() if r["ok"]]
    s = {"frames": n, "identified": len(ok), "wrong": sum(r["wrong"] for r in rows.values())}
    for key in ("inproc_s", "wall_s", "cpu_s"):
        v = [r[key] for r in rows.values() if key in r]
        if len(v) == n:
            s[key] = (statistics.median(v), max(v))
    if ok:
        s["centre_err_arcsec"] = (statistics.median(r["centre_err_arcsec"] for r in ok),
                                  max(r["centre_err_arcsec"] for r in ok))
        s["roll_err_deg"] = (statistics.median(r["roll_err_deg"] for r in ok), max(r["roll_err_deg"] for r in ok))
    return s


def fmt_time(s, key):
    if key not in s:
        return "-"
    med, mx = s[key]
    f = (lambda x: "%.0f ms" % (x * 1000)) if mx < 10 else (lambda x: "%.1f s" % x)
    return f"{f(med)} / {f(mx)}"


def table(results, sets):
    head = "| solver | scale given | " + " | ".join(f"{s['label']}: identified (wrong)" for s in sets) + \
           " | time / frame, median / max | how timed | centre-pixel error, median / max (\") | roll error, median / max (deg) |"
    lines = [head, "|" + "---|" * (len(sets) + 6)]
    for name, scale, timing in (("starcal identify", "focal length (today's manifest)", "process"),
                                ("starcal identify", "no (focal_length_mm omitted)", "process"),
                                ("solve-field (astrometry.net)", "no", "process"),
                                ("solve-field (astrometry.net)", "width +-10 %", "process"),
                                ("tetra3 (cedar-solve)", "no", "inproc"),
                                ("tetra3 (cedar-solve)", "FOV +-10 %", "inproc")):
        key = f"{name}|{scale}"
        per = results.get(key)
        if per is None:
            continue
        cells, times, walls, cpus, errs, rolls, note = [], [], [], [], [], [], ""
        for s in sets:
            sm = per.get(s["name"])
            if sm is None or "error" in sm:
                cells.append("not run")
                note = sm["error"] if sm else ""
                continue
            cells.append(f"{sm['identified']}/{sm['frames']} ({sm['wrong']})")
        allrows = [r for s in sets for r in (per.get("_rows", {}).get(s["name"]) or {}).values()]
        if not allrows:
            lines.append(f"| {name} | {scale} | " + " | ".join(cells) + f" | - | not run: {note} | - | - |")
            continue
        agg = summarise({str(i): r for i, r in enumerate(allrows)}, len(allrows))
        if timing == "inproc":
            t, how = fmt_time(agg, "inproc_s"), "in process (extraction + solve, wall)"
        else:
            t = fmt_time(agg, "wall_s") + "; CPU " + fmt_time(agg, "cpu_s")
            how = "process wall; CPU = user + sys"
            if "inproc_s" in agg:
                t += "; in process " + fmt_time(agg, "inproc_s")
        ce = agg.get("centre_err_arcsec")
        re_ = agg.get("roll_err_deg")
        lines.append(f"| {name} | {scale} | " + " | ".join(cells) + f" | {t} | {how} | "
                     + (f"{ce[0]:.1f} / {ce[1]:.1f}" if ce else "-") + " | "
                     + (f"{re_[0]:.4f} / {re_[1]:.4f}" if re_ else "-") + " |")
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--starcal", required=True)
    ap.add_argument("--solve-field", default="solve-field")
    ap.add_argument("--tetra3-dir", required=True, help="folder holding cedar-solve's tetra3 package")
    ap.add_argument("--tetra3-db", required=True, help="tetra3 database (.npz) from its generate_database")
    ap.add_argument("--work", required=True)
    ap.add_argument("--shared", default=os.environ.get("STARCAL_SHARED_DIR", "/work/shared"))
    ap.add_argument("--sets", nargs="+", default=["real", "sim5", "sim12", "sim40"])
    ap.add_argument("--sim-frames", type=int, default=8, help="pointings per simulated camera (<= 8)")
    ap.add_argument("--solvers", nargs="+", default=["starcal", "starcal-nofocal", "solve-field", "solve-field-scale",
                                                     "tetra3", "tetra3-scale"])
    ap.add_argument("--cpulimit", type=int, default=60, help="solve-field --cpulimit (s)")
    ap.add_argument("--tetra3-timeout-ms", type=float, default=10000)
    ap.add_argument("--doc", help="write the table into this markdown file between the compare_solvers markers")
    a = ap.parse_args()
    work = os.path.abspath(a.work)
    os.makedirs(work, exist_ok=True)

    sets = [prepare_real(a, work) if s == "real" else prepare_sim(a, work, s) for s in a.sets]
    # rows[key][set] = {frame id: result}, merged with an earlier run (WORK/results.json) so that
    # solvers can be run separately; scored at the end against the references.
    res_path = os.path.join(work, "results.json")
    saved = json.load(open(res_path)) if os.path.exists(res_path) else {}
    rows = {k: v for k, v in saved.get("rows", {}).items()}
    meta = saved.get("meta", {"db_build_s": {}})
    sys.path.insert(0, os.path.abspath(a.tetra3_dir))
    t3 = None
    sc_key = "starcal identify|focal length (today's manifest)"
    for fset in sets:
        db = os.path.join(work, f"patterns_{fset['name']}.db")
        if "starcal" in a.solvers and not os.path.exists(db):
            _, wall, _ = run_timed([a.starcal, "catalog", "build", "--camera", str(WIDTH), str(HEIGHT), str(PITCH_UM),
                                    str(fset["focal_mm"]), "--epoch-jyear", str(fset["epoch_jyear"]), "--out", db])
            meta["db_build_s"][fset["name"]] = wall
        todo = [("starcal", sc_key, lambda: starcal_rows(a, work, fset, True, db)),
                ("starcal-nofocal", "starcal identify|no (focal_length_mm omitted)",
                 lambda: starcal_rows(a, work, fset, False, db)),
                ("solve-field", "solve-field (astrometry.net)|no", lambda: solve_field_rows(a, work, fset, False)),
                ("solve-field-scale", "solve-field (astrometry.net)|width +-10 %",
                 lambda: solve_field_rows(a, work, fset, True)),
                ("tetra3", "tetra3 (cedar-solve)|no", lambda: tetra3_rows(a, t3, fset, False)),
                ("tetra3-scale", "tetra3 (cedar-solve)|FOV +-10 %", lambda: tetra3_rows(a, t3, fset, True))]
        for solver, key, fn in todo:
            if solver not in a.solvers:
                continue
            if solver.startswith("tetra3") and t3 is None:
                import tetra3
                import logging
                logging.getLogger("tetra3.Tetra3").setLevel(logging.WARNING)
                t3 = tetra3.Tetra3(load_database=None)
                t3.load_database(os.path.abspath(a.tetra3_db))
                meta["tetra3_db"] = {k: (v.tolist() if hasattr(v, "tolist") else v)
                                     for k, v in t3.database_properties.items()}
            r = fn()
            if not isinstance(r, str):
                r = {fid: dict(x, axes=[list(map(float, v)) for v in x["axes"]]) if "axes" in x else x
                     for fid, x in r.items()}
            rows.setdefault(key, {})[fset["name"]] = r
            print(fset["name"], key, "done", flush=True)
            # Merge into the file as it is now (several runs of this script may share WORK).
            cur = json.load(open(res_path)) if os.path.exists(res_path) else {"rows": {}, "meta": {}}
            cur["rows"].setdefault(key, {})[fset["name"]] = r
            for k, v in meta.items():
                cur["meta"][k] = dict(cur["meta"].get(k, {}), **v) if isinstance(v, dict) else v
            tmp = res_path + ".%d" % os.getpid()
            json.dump(cur, open(tmp, "w"), indent=1, default=float)
            os.replace(tmp, res_path)
            rows = {k: dict(v) for k, v in cur["rows"].items()}
            meta = cur["meta"]

    # References: the truth (simulated frames), starcal's identification with the focal length (real).
    results = {}
    for fset in sets:
        if fset["truth"]:
            ref = {fr["id"]: axes_icrs(*truth_axes(fr), fr["time_utc"]) for fr in fset["frames"]}
        else:
            # starcal's identification with the focal length; solve-field's (no scale) where
            # starcal has none (named under the table).
            ref = {}
            for key in ("solve-field (astrometry.net)|no", sc_key):
                sc = rows.get(key, {}).get(fset["name"])
                if isinstance(sc, dict):
                    ref.update({fid: [np.array(v) for v in x["axes"]] for fid, x in sc.items() if x.get("solved")})
                    meta.setdefault("reference", {})[fset["name"]] = key
        for key, per in rows.items():
            if fset["name"] not in per:
                continue
            r = per[fset["name"]]
            if not isinstance(r, str):
                r = {fid: dict(x, axes=[np.array(v) for v in x["axes"]]) if "axes" in x else dict(x)
                     for fid, x in r.items()}
            r = score(r, fset, ref)
            results.setdefault(key, {"_rows": {}})
            results[key][fset["name"]] = summarise(r, len(fset["frames"]))
            results[key]["_rows"][fset["name"]] = None if isinstance(r, str) else r
    md = table(results, sets)
    if meta["db_build_s"]:
        md += "\n\nstarcal pattern databases (`starcal catalog build`, not in the times above): " + ", ".join(
            f"{k} {v:.1f} s" for k, v in meta["db_build_s"].items()) + " process wall."
    if meta.get("reference"):
        md += "\n\nReference of the real frames: " + "; ".join(f"{k}: {v}" for k, v in meta["reference"].items()) + "."
    print("\n" + md)
    open(os.path.join(work, "comparison.md"), "w").write(md + "\n")
    for key, per in results.items():
        for s, sm in per.items():
            if s != "_rows":
                print(s, key, json.dumps(sm))
    if a.doc:
        text = open(a.doc).read()
        begin, end = "<!-- compare_solvers:begin -->", "<!-- compare_solvers:end -->"
        if begin not in text or end not in text:
            sys.exit(f"{a.doc}: markers {begin} / {end} not found")
        pre, rest = text.split(begin, 1)
        _, post = rest.split(end, 1)
        open(a.doc, "w").write(pre + begin + "\n" + md + "\n" + end + post)


if __name__ == "__main__":
    main()
