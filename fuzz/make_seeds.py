#!/usr/bin/env python3
"""Writes the small seed corpora of the fuzz targets into fuzz/corpus/<target>/.

Every seed is generated here (text formats by hand from the SPEC and CDS ReadMe layouts,
binary Stellarium records packed with struct); the image seeds come from
fuzz/make_image_seeds.cc (the format libraries' own writers);
nothing is copied from the shared data set. Run from anywhere: python3 fuzz/make_seeds.py
"""
import gzip
import json
import os
import struct

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "corpus")


def put(target, name, data):
    folder = os.path.join(ROOT, target)
    os.makedirs(folder, exist_ok=True)
    with open(os.path.join(folder, name), "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode())


def manifests():
    frame = {"id": "f001", "series": "s01", "time_utc": "2016-07-02T21:00:00.000Z",
             "exposure_ms": 1000, "temperatures_c": {"T4": 20.5}, "platform_angle_deg": 10,
             "pointing_hint": {"ra_deg": 280.0, "dec_deg": 40.0, "roll_deg": 0.0},
             "detections": "frames/f001.csv"}
    base = {"camera": {"width_px": 5120, "height_px": 3840, "pixel_pitch_um": 6.4,
                       "focal_length_mm": 125.0, "parity": "auto"},
            "catalog": {"format": "auto", "max_magnitude": 9.0},
            "frames": [frame]}
    put("fuzz_manifest", "space.json", json.dumps(base, indent=1))
    ground = json.loads(json.dumps(base))
    ground["site"] = {"latitude_deg": 43.65, "longitude_deg": 41.43, "height_m": 2070,
                      "pressure_hpa": 790, "temperature_c": 5, "relative_humidity": 0.5}
    ground["frames"][0].pop("pointing_hint")
    ground["frames"][0]["image"] = "img/f001.fits"
    put("fuzz_manifest", "ground.json", json.dumps(ground))
    put("fuzz_manifest", "velocity.json", json.dumps(dict(base, velocity_km_s=[7.5, 0.1, -0.2])))


def detections():
    put("fuzz_detections_csv", "minimal.csv", "x_px,y_px,flux\n10.5,20.25,1500\n4000,3000.5,80\n")
    put("fuzz_detections_csv", "full.csv",
        "x_px,y_px,flux,snr,fwhm_px,sigma_px,flags\n1.5,2.5,300,25.1,2.3,0.05,0\n"
        "5119.4,3839.1,1e4,nan,,0.02,3\n")
    put("fuzz_detections_csv", "crlf.csv", "x_px,y_px,flux,extra\r\n1,2,3,x\r\n")


def calibration_json():
    norm = {"radius_mm": 20.48, "centre": "principal_point"}
    common = {"model": {"name": "smetanin2017-generalized-distortion", "version": 1},
              "image_size_px": [5120, 3840], "pixel_pitch_um": 6.4, "focal_length_mm": 125.01,
              "principal_point_offset_mm": [0.018, -0.012]}
    put("fuzz_calibration_json", "none.json", json.dumps(dict(common, distortion={"type": "none"})))
    put("fuzz_calibration_json", "brown.json", json.dumps(dict(common, distortion={
        "type": "brown_conrady", "normalisation": norm,
        "parameters": {"k1": -1.1e-3, "k2": 2e-4, "k3": 0, "p1": 1.5e-5, "p2": -1e-5}})))
    terms = [{"axis": "dx", "term": "s^2", "i": 2, "j": 0, "coefficient_um": 1.25},
             {"axis": "dy", "term": "s*t", "i": 1, "j": 1, "coefficient_um": -0.5},
             {"axis": "dx", "term": "s^3", "i": 3, "j": 0, "coefficient_um": 0.1}]
    put("fuzz_calibration_json", "poly.json", json.dumps(dict(common, distortion={
        "type": "polynomial", "degree": 3, "normalisation": norm, "terms": terms})))
    ground = {"refraction": {"zenith_ra_deg": 266.0, "zenith_dec_deg": 50.2, "zenith_sigma_deg": 0.4,
                             "a_arcsec": 52.4, "a_sigma_arcsec": 5.7, "b_arcsec": -0.06, "b_sigma_arcsec": 0},
              "pixel_phase": {"x_sin_px": [0.031, -0.004], "x_sigma_px": [0.002, 0.002],
                              "y_sin_px": [0.027], "y_sigma_px": [0.002]}}
    put("fuzz_calibration_json", "ground.json", json.dumps(dict(common, distortion={"type": "none"}, **ground)))


def hip_main_line(hip, vmag, ra_deg, dec_deg, plx, pmra, pmde, bv, ncomp, mult, sptype):
    fields = [""] * 78
    fields[0] = "H"
    fields[1] = "%12d" % hip
    fields[5] = "%5.2f" % vmag
    fields[8] = "%12.8f" % ra_deg
    fields[9] = "%12.8f" % dec_deg
    fields[11] = "%7.2f" % plx
    fields[12] = "%8.2f" % pmra
    fields[13] = "%8.2f" % pmde
    fields[37] = "%6.3f" % bv
    fields[58] = "%2d" % ncomp
    fields[59] = mult
    fields[76] = sptype
    return "|".join(fields)


def fixed_line(columns, width):
    line = [" "] * width
    for first, text in columns:  # first column 1-based
        for k, ch in enumerate(text):
            line[first - 1 + k] = ch
    return "".join(line)


def hip2_line(hip, sn, nc, ra_rad, de_rad, plx, pmra, pmde, hp, bv):
    return fixed_line([(1, "%6d" % hip), (8, "%3d" % sn), (14, "%1d" % nc),
                       (16, "%13.10f" % ra_rad), (30, "%13.10f" % de_rad), (44, "%7.2f" % plx),
                       (52, "%8.2f" % pmra), (61, "%8.2f" % pmde), (130, "%7.4f" % hp),
                       (153, "%6.3f" % bv)], 276)


def catalogues():
    # Invented stars (made-up numbers and places in the two formats), not catalogue records.
    main = "\n".join([
        hip_main_line(101, 6.5, 12.5, -30.25, 10.0, 50.0, -100.0, 0.75, 2, "C", "G2V"),
        hip_main_line(20202, 1.5, 200.0, 45.5, 100.0, 150.0, 250.0, 0.0, 1, "", "A1V"),
        hip_main_line(30303, -1.0, 95.0, -15.0, 300.0, -500.0, -1000.0, 0.01, 2, "O", "B9..."),
    ]) + "\n"
    put("fuzz_catalog_i239", "synthetic.txt", main)
    put("fuzz_catalog_i239", "synthetic.txt.gz", gzip.compress(main.encode(), mtime=0))
    hip2 = "\n".join([
        hip2_line(101, 5, 1, 0.2181662, -0.5279621, 10.5, 50.5, -100.5, 6.6, 0.75),
        hip2_line(20202, 5, 1, 3.4906585, 0.7941248, 101.0, 151.0, 251.0, 1.6, 0.0),
        hip2_line(30303, 7, 2, 1.6580628, -0.2617994, 301.0, -501.0, -1001.0, -0.9, 0.01),
    ]) + "\n"
    put("fuzz_catalog_i311", "synthetic.txt", hip2)
    put("fuzz_catalog_i311", "synthetic.txt.gz", gzip.compress(hip2.encode(), mtime=0))
    # Stellarium Star1 file, grid level 0 (20 zones), two records in zone 0 and one in zone 7.
    header = struct.pack("<Iiiiiiii", 0x835f040a, 0, 0, 0, 0, -2000, 12000, 256)
    sizes = [0] * 20
    sizes[0], sizes[7] = 2, 1
    table = struct.pack("<20I", *sizes)

    def record(hip, x0, x1, bv_index, mag_index, sp, plx_centi_mas):
        word = (hip << 8) | 1
        return (struct.pack("<Iii", word, x0, x1) + bytes([bv_index, mag_index])
                + struct.pack("<H", sp) + struct.pack("<ii", 0, 0) + struct.pack("<i", plx_centi_mas))

    records = (record(25, 10000000, -20000000, 100, 30, 12, 1374)
               + record(91262, -5, 5, 80, 10, 0, 12893)
               + record(0, 2**31 - 1, -(2**31 - 1), 255, 255, 65535, -7))
    put("fuzz_stellarium", "level0.cat", header + table + records)
    put("fuzz_stellarium", "empty_level1.cat",
        struct.pack("<Iiiiiiii", 0x835f040a, 0, 0, 0, 1, -2000, 12000, 256) + bytes(4 * 80))


if __name__ == "__main__":
    manifests()
    detections()
    calibration_json()
    catalogues()
