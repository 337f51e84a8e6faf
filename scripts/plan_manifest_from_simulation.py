#!/usr/bin/env python3
"""Planned manifest of a simulated series (docs/planning.md): the manifest written by
`starcal simulate` with every frame's pointing_hint set to its true attitude (truth.json) and no
detections, as `starcal plan` reads it.

    scripts/plan_manifest_from_simulation.py SIM_DIR OUT.json
"""
import json
import math
import sys


def pointing(q):
    """Boresight RA/Dec and roll (deg) of cam_from_icrs q = (w, x, y, z), SPEC section 3."""
    w, x, y, z = q
    # Rows of R (cam_from_icrs) are the camera axes in ICRS.
    r = [[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
         [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
         [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]]
    cam_x, b = r[0], r[2]
    ra = math.degrees(math.atan2(b[1], b[0])) % 360.0
    dec = math.degrees(math.asin(max(-1.0, min(1.0, b[2]))))
    east = [-b[1], b[0], 0.0]
    n = math.hypot(east[0], east[1])
    east = [e / n for e in east]
    north = [b[1] * east[2] - b[2] * east[1], b[2] * east[0] - b[0] * east[2], b[0] * east[1] - b[1] * east[0]]
    roll = math.degrees(math.atan2(sum(a * c for a, c in zip(cam_x, north)), sum(a * c for a, c in zip(cam_x, east))))
    return {"ra_deg": ra, "dec_deg": dec, "roll_deg": roll}


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    sim_dir, out = sys.argv[1], sys.argv[2]
    with open(f"{sim_dir}/manifest.json") as f:
        manifest = json.load(f)
    with open(f"{sim_dir}/truth.json") as f:
        truth = {fr["id"]: fr for fr in json.load(f)["frames"]}
    for frame in manifest["frames"]:
        frame.pop("detections", None)
        frame.pop("image", None)
        frame["pointing_hint"] = pointing(truth[frame["id"]]["cam_from_icrs"])
    with open(out, "w") as f:
        json.dump(manifest, f, indent=1)
        f.write("\n")


if __name__ == "__main__":
    main()
