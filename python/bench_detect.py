#!/usr/bin/env python3
"""Cost of starcal.detect on a 20 MP uint16 array vs the in-process C++ figure (docs/python.md).

    PYTHONPATH=build/python /usr/bin/python3 python/bench_detect.py build/bench/detect/detect_compare_tool [REPEATS]

Runs detect_compare_tool OUT 1 (renders the OG-VT frame of bench/detect, 5120 x 3840 16-bit, 1000
stars, and prints the best-of-5 CPU time of DetectStars on the image in memory), then reads the
same FITS with starcal.read_image and times starcal.detect on it (same options: fwhm 2 px, gain
1 e/ADU), best of REPEATS, as thread CPU time and wall time. Checks that both find the same stars.
"""
import os
import re
import subprocess
import sys
import tempfile
import time

import numpy as np

import starcal


def main():
    tool = sys.argv[1]
    repeats = int(sys.argv[2]) if len(sys.argv) > 2 else 5
    with tempfile.TemporaryDirectory() as out:
        text = subprocess.run([tool, out, "1"], check=True, capture_output=True, text=True).stdout
        cpp_ms = float(re.search(r"DetectStars ([0-9.]+) ms CPU", text).group(1))
        pixels, metadata = starcal.read_image(os.path.join(out, "sim0.fits"))
        cpu, wall = [], []
        for _ in range(repeats):
            c0, w0 = time.thread_time(), time.perf_counter()
            dets = starcal.detect(pixels, fwhm_px=2.0, gain=1.0)
            cpu.append((time.thread_time() - c0) * 1e3)
            wall.append((time.perf_counter() - w0) * 1e3)
        with open(os.path.join(out, "sim0_starcal.csv")) as f:
            header = f.readline()
            cpp = np.loadtxt(f, delimiter=",", ndmin=2)
        same = len(cpp) == len(dets["x_px"]) and np.max(np.abs(cpp[:, 0] - dets["x_px"])) <= 1e-9 and \
            np.max(np.abs(cpp[:, 1] - dets["y_px"])) <= 1e-9
        print(f"{pixels.shape[1]} x {pixels.shape[0]} {pixels.dtype}, {len(dets['x_px'])} stars "
              f"(same as C++: {same})")
        print(f"C++ DetectStars in process: {cpp_ms:.1f} ms CPU (best of 5)")
        print(f"starcal.detect: {min(cpu):.1f} ms CPU, {min(wall):.1f} ms wall (best of {repeats}); "
              f"median {np.median(cpu):.1f} ms CPU; ratio {min(cpu) / cpp_ms:.3f}")
        c0 = time.thread_time()
        copy = np.array(pixels, copy=True)
        print(f"(a copy of the array, as a binding without a view would need: {(time.thread_time() - c0) * 1e3:.1f} ms "
              f"CPU for {copy.nbytes / 1e6:.0f} MB)")
        return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
