#!/usr/bin/python3
"""Compare starcal's star detection with source-extractor (SExtractor 2.25, Debian
`source-extractor`) and sep (Debian `python3-sep`, in process), on the frames written by
bench/detect/detect_compare_tool: rendered OG-VT frames with truth, and the real tetra3 frames.

  build/bench/detect/detect_compare_tool DIR 3 ../shared/data/real/tetra3
  /usr/bin/python3 scripts/compare_sextractor.py DIR [--tool build/bench/detect/detect_compare_tool]
                                                     [--repeats 5]

Speed is measured side by side: for every frame and repeat, one starcal process
(`detect_compare_tool --time`: reads the FITS with CFITSIO, detects once on one core, writes a
CSV), then one source-extractor process (NTHREADS 1) on the same file, then sep in this process.
Ratios are formed per pair and summarised as best and median over frames and repeats:
  - source-extractor / starcal process time (both: read FITS + detect + write), CPU (user +
    system, from getrusage of the children) and wall;
  - source-extractor process time / starcal DetectStars CPU (image in memory; the wall-time
    version is the figure the issue's ">= 40x" was first measured with);
  - sep CPU / starcal DetectStars CPU (both on an image in memory).
On a shared machine wall times include waiting for a core, so the CPU ratios compare like with
like; the load average before and after is printed.

Accuracy, per tool: the centroid error RMS against truth for isolated stars of SNR >= 50 (and
the completeness at the truth list), and on the real frames the RMS difference between
starcal's and source-extractor's XWIN centroids on the stars both find.
Coordinates: starcal and sep are 0-based with pixel centres at integers; SExtractor is 1-based.
"""
import argparse
import csv
import glob
import math
import os
import resource
import subprocess
import tempfile
import time

import numpy as np
import sep


def read_fits16(path):
    """Minimal FITS reader for the 16-bit primary images the tool writes (BZERO 32768)."""
    with open(path, "rb") as f:
        raw = f.read()
    header, offset = {}, 0
    while True:
        block = raw[offset:offset + 2880].decode("ascii")
        offset += 2880
        cards = [block[i:i + 80] for i in range(0, 2880, 80)]
        for card in cards:
            key = card[:8].strip()
            if card[8:10] == "= ":
                header[key] = card[10:].split("/")[0].strip()
        if any(c[:8].strip() == "END" for c in cards):
            break
    width, height = int(header["NAXIS1"]), int(header["NAXIS2"])
    assert int(header["BITPIX"]) == 16
    data = np.frombuffer(raw, dtype=">i2", count=width * height, offset=offset).reshape(height, width)
    return data.astype(np.float32) * float(header.get("BSCALE", 1)) + float(header.get("BZERO", 0))


def read_csv(path):
    with open(path) as f:
        return [{k: float(v) for k, v in row.items() if v != ""} for row in csv.DictReader(f)]


def match(found_xy, truth_xy, max_distance=1.0):
    """For each truth point, index of the nearest found point within max_distance, or -1."""
    found = np.asarray(found_xy)
    out = []
    for x, y in truth_xy:
        if len(found) == 0:
            out.append(-1)
            continue
        d2 = (found[:, 0] - x) ** 2 + (found[:, 1] - y) ** 2
        k = int(np.argmin(d2))
        out.append(k if d2[k] <= max_distance ** 2 else -1)
    return out


def run_sep(data):
    """sep with its defaults (3x3 pyramid filter), threshold 5 x global rms, winpos centroids."""
    t0 = time.process_time()
    bkg = sep.Background(data)
    sub = data - bkg
    objects = sep.extract(sub, 5.0, err=bkg.globalrms, minarea=3)
    flux, _, _ = sep.sum_circle(sub, objects["x"], objects["y"], 3.0, err=bkg.globalrms)
    sig = 2.0 / 2.3548 * np.ones(len(objects))
    xwin, ywin, _ = sep.winpos(sub, objects["x"], objects["y"], sig)
    seconds = time.process_time() - t0
    return np.column_stack([xwin, ywin]), flux, seconds


SEX_PARAMS = ["X_IMAGE", "Y_IMAGE", "XWIN_IMAGE", "YWIN_IMAGE", "FLUX_AUTO", "FLAGS"]


def run_sextractor(fits_path, workdir):
    params = os.path.join(workdir, "params.txt")
    with open(params, "w") as f:
        f.write("\n".join(SEX_PARAMS) + "\n")
    catalog = os.path.join(workdir, "out.cat")
    command = ["source-extractor", fits_path, "-c", "/usr/share/source-extractor/default.sex",
               "-PARAMETERS_NAME", params, "-CATALOG_NAME", catalog, "-CATALOG_TYPE", "ASCII",
               "-FILTER_NAME", "/usr/share/source-extractor/default.conv", "-DETECT_THRESH", "3",
               "-DETECT_MINAREA", "3", "-NTHREADS", "1", "-VERBOSE_TYPE", "QUIET", "-CHECKIMAGE_TYPE", "NONE",
               "-SATUR_LEVEL", "65000", "-GAIN", "1.0"]
    seconds, cpu_seconds = timed_process(command, cwd=workdir)
    rows = np.loadtxt(catalog, ndmin=2)
    # 1-based -> 0-based pixel coordinates.
    return np.column_stack([rows[:, 2] - 1.0, rows[:, 3] - 1.0]), rows[:, 5], seconds, cpu_seconds


def children_cpu_seconds():
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def timed_process(command, cwd=None):
    """Runs `command`; returns (wall s, CPU s user + system) and its standard output."""
    c0, t0 = children_cpu_seconds(), time.perf_counter()
    out = subprocess.run(command, check=True, cwd=cwd, capture_output=True, text=True).stdout
    timed_process.stdout = out
    return time.perf_counter() - t0, children_cpu_seconds() - c0


def truth_snr(truth, read_noise=8.0, sky=50.0, fwhm=2.0):
    """Optimal SNR of a pixel-integrated Gaussian in background + photon noise (approximate:
    effective area 4 pi (sigma^2 + 1/12))."""
    s2 = (fwhm / 2.3548) ** 2 + 1.0 / 12.0
    area = 4.0 * math.pi * s2
    return [t["flux_e"] / math.sqrt(t["flux_e"] + area * (sky + read_noise ** 2)) for t in truth]


def isolated(truth, min_distance=6.0):
    """True for truth stars without another within min_distance px (centroids of blends are
    a deblending question, not a centroiding one)."""
    xy = np.asarray([(t["x_px"], t["y_px"]) for t in truth])
    out = []
    for x, y in xy:
        d2 = (xy[:, 0] - x) ** 2 + (xy[:, 1] - y) ** 2
        out.append(np.sum(d2 < min_distance ** 2) == 1)
    return out


def accuracy(found_xy, truth, snr, min_snr=50.0):
    truth_xy = [(t["x_px"], t["y_px"]) for t in truth]
    m = match(found_xy, truth_xy)
    alone = isolated(truth)
    errors = [(found_xy[k][0] - x, found_xy[k][1] - y)
              for k, (x, y), s, a in zip(m, truth_xy, snr, alone) if k >= 0 and s >= min_snr and a]
    bright = sum(1 for s, a in zip(snr, alone) if s >= min_snr and a)
    e = np.asarray(errors)
    rms = float(np.sqrt(np.mean(e ** 2))) if len(e) else float("nan")
    found10 = sum(1 for k, s in zip(m, snr) if k >= 0 and s >= 10)
    all10 = sum(1 for s in snr if s >= 10)
    return rms, len(errors), bright, found10 / max(1, all10)


def run_starcal(tool, fits_path, csv_path, fwhm_px=2.0, gain=1.0):
    """One starcal process on one frame; returns (process wall s, process CPU s, read wall ms,
    DetectStars CPU ms)."""
    seconds, cpu_seconds = timed_process([tool, "--time", fits_path, csv_path, str(fwhm_px), str(gain)])
    read_ms, _, detect_cpu_ms, _ = (float(v) for v in timed_process.stdout.strip().split(","))
    return seconds, cpu_seconds, read_ms, detect_cpu_ms


def summary(name, values):
    v = sorted(values)
    print(f"{name}: best {v[-1]:.1f}x, median {v[len(v) // 2]:.1f}x, worst {v[0]:.1f}x ({len(v)} pairs)")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("folder")
    parser.add_argument("--tool", default=os.path.join(os.path.dirname(__file__), "..", "build", "bench", "detect",
                                                       "detect_compare_tool"))
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    folder = args.folder
    load_before = os.getloadavg()
    ratios = {key: [] for key in ("process_cpu", "process_wall", "detect_cpu", "detect_wall", "sep")}
    rows = []
    with tempfile.TemporaryDirectory() as work:
        frames = sorted(glob.glob(os.path.join(folder, "sim*.fits")))
        for repeat in range(args.repeats):
            for fits in frames:
                name = os.path.basename(fits)[:-5]
                csv_path = os.path.join(work, name + "_timed.csv")
                starcal_s, starcal_cpu_s, read_ms, detect_ms = run_starcal(args.tool, fits, csv_path)
                sex_xy, _, sex_s, sex_cpu_s = run_sextractor(fits, work)
                data = read_fits16(fits)
                sep_xy, _, sep_s = run_sep(data)
                ratios["process_cpu"].append(sex_cpu_s / starcal_cpu_s)
                ratios["process_wall"].append(sex_s / starcal_s)
                ratios["detect_cpu"].append(1e3 * sex_cpu_s / detect_ms)
                ratios["detect_wall"].append(1e3 * sex_s / detect_ms)
                ratios["sep"].append(1e3 * sep_s / detect_ms)
                rows.append((repeat, name, 1e3 * starcal_s, 1e3 * starcal_cpu_s, read_ms, detect_ms, 1e3 * sex_s,
                             1e3 * sex_cpu_s, 1e3 * sep_s))
                if repeat == 0:
                    os.replace(csv_path, os.path.join(work, name + "_first.csv"))
        load_after = os.getloadavg()
        print(f"load average before {load_before[0]:.2f} {load_before[1]:.2f} {load_before[2]:.2f}, "
              f"after {load_after[0]:.2f} {load_after[1]:.2f} {load_after[2]:.2f}")
        print()
        print("| repeat | frame | starcal process wall / CPU (ms) | of which FITS read, wall (ms) "
              "| starcal DetectStars CPU (ms) | source-extractor process wall / CPU (ms) | sep CPU (ms) |")
        print("|---|---|---|---|---|---|---|")
        for r in rows:
            print(f"| {r[0]} | {r[1]} | {r[2]:.0f} / {r[3]:.0f} | {r[4]:.0f} | {r[5]:.1f} | {r[6]:.0f} / {r[7]:.0f} "
                  f"| {r[8]:.0f} |")
        print()
        summary("source-extractor / starcal, process CPU (read FITS + detect + write, both)", ratios["process_cpu"])
        summary("source-extractor / starcal, process wall (read FITS + detect + write, both)", ratios["process_wall"])
        summary("source-extractor process CPU / starcal DetectStars CPU (image in memory)", ratios["detect_cpu"])
        summary("source-extractor process wall / starcal DetectStars CPU (image in memory)", ratios["detect_wall"])
        summary("sep CPU / starcal DetectStars CPU (both in memory)", ratios["sep"])
        print()
        print("| frame | tool | centroid RMS vs truth, isolated SNR>=50 (px/axis) | matched isolated SNR>=50 "
              "| completeness SNR>=10 |")
        print("|---|---|---|---|---|")
        for fits in frames:
            name = os.path.basename(fits)[:-5]
            truth = read_csv(os.path.join(folder, name + "_truth.csv"))
            snr = truth_snr(truth)
            ours = read_csv(os.path.join(work, name + "_first.csv"))
            ours_xy = [(d["x_px"], d["y_px"]) for d in ours]
            sep_xy, _, _ = run_sep(read_fits16(fits))
            sex_xy, _, _, _ = run_sextractor(fits, work)
            for tool, xy in (("starcal", ours_xy), ("sep", sep_xy.tolist()), ("source-extractor", sex_xy.tolist())):
                rms, n, bright, completeness = accuracy(xy, truth, snr)
                print(f"| {name} | {tool} | {rms:.4f} | {n}/{bright} | {completeness:.4f} |")
        print()
        print("| real frame | starcal stars | source-extractor stars | common clean | RMS difference (px/axis) |")
        print("|---|---|---|---|---|")
        all_d = []
        for fits in sorted(glob.glob(os.path.join(folder, "real_*.fits"))):
            name = os.path.basename(fits)[:-5]
            ours = [d for d in read_csv(os.path.join(folder, name + "_starcal.csv"))]
            sex_xy, sex_flags, _, _ = run_sextractor(fits, work)
            clean = [(d["x_px"], d["y_px"]) for d in ours if int(d["flags"]) == 0 and d["snr"] >= 20]
            m = match(sex_xy.tolist(), clean)
            diffs = [(sex_xy[k][0] - x, sex_xy[k][1] - y) for k, (x, y) in zip(m, clean) if k >= 0 and sex_flags[k] == 0]
            d = np.asarray(diffs)
            all_d.extend(diffs)
            rms = float(np.sqrt(np.mean(d ** 2))) if len(d) else float("nan")
            print(f"| {name[5:]} | {len(ours)} | {len(sex_xy)} | {len(diffs)} | {rms:.4f} |")
        d = np.asarray(all_d)
        if len(d):
            print(f"\nall real frames: {len(d)} common stars, RMS difference {np.sqrt(np.mean(d ** 2)):.4f} px/axis, "
                  f"mean offset ({d[:, 0].mean():+.4f}, {d[:, 1].mean():+.4f}) px")


if __name__ == "__main__":
    main()
