#!/usr/bin/env python3
"""The joint fit over shards (docs/python.md "Shards"): a series' manifest split into SHARDS
manifests, each identified in its own worker process (as an array job's task would be) and kept
there; the driver sends the camera, the workers send back their reduced normal equations,
starcal.shard_step sums and steps. Compared at the end with starcal.calibrate of the whole series
at the same degree.

    PYTHONPATH=build/python /usr/bin/python3 python/examples/shards_example.py MANIFEST [SHARDS] [DEGREE]

With Dask the workers are Dask workers holding `client.submit(starcal.Shard, m)` futures; with Slurm
each array task runs `Shard(manifest_k).reduce(camera)` per iteration and saves it (numpy.savez).
"""
import json
import multiprocessing as mp
import os
import sys
import time

import numpy as np

import starcal


def split_manifest(path, shards):
    """Every shards-th frame of the manifest, detection paths made absolute."""
    with open(path) as f:
        manifest = json.load(f)
    folder = os.path.dirname(os.path.abspath(path))
    out = []
    for s in range(shards):
        m = dict(manifest)
        m["frames"] = [dict(fr, **{k: os.path.join(folder, fr[k]) for k in ("detections", "image") if k in fr})
                       for fr in manifest["frames"][s::shards]]
        out.append(m)
    return out


def worker(manifest, requests, replies):
    """One shard: identified once, then asked for a start camera or a reduction (None: stop)."""
    shard = starcal.Shard(manifest)
    replies.put((shard.frames_identified, shard.focal_length_mm))
    while (request := requests.get()) is not None:
        kind, value = request
        replies.put(shard.start_camera(*value) if kind == "start" else shard.reduce(value))


def main():
    path = sys.argv[1]
    shards = int(sys.argv[2]) if len(sys.argv) > 2 else 4
    degree = int(sys.argv[3]) if len(sys.argv) > 3 else 5
    t0 = time.time()
    ctx = mp.get_context("fork")
    channels = [(ctx.Queue(), ctx.Queue()) for _ in range(shards)]
    procs = [ctx.Process(target=worker, args=(m, q, r)) for m, (q, r) in zip(split_manifest(path, shards), channels)]
    for p in procs:
        p.start()
    ready = [r.get() for _, r in channels]
    print(f"{shards} shards identified: {[n for n, _ in ready]} frames, {time.time() - t0:.1f} s")
    # Start: the sensor centre, no distortion, the mean identified f.
    channels[0][0].put(("start", (degree, float(np.mean([f for _, f in ready])))))
    camera = channels[0][1].get()
    for it in range(10):
        for q, _ in channels:
            q.put(("reduce", camera))
        out = starcal.shard_step(camera, [r.get() for _, r in channels])
        camera = {"distortion_degree": out["distortion_degree"], "parameters": out["parameters"]}
        worst = float(np.max(np.abs(out["step"]) / out["sigma"]))
        print(f"step {it + 1}: cost {out['cost']:.3f}, largest step {worst:.2e} sigma")
        if worst < 1e-3:
            break
    for q, _ in channels:
        q.put(None)
    for p in procs:
        p.join()
    print(f"shards: f = {camera['parameters'][2]:.6f} mm +- {out['sigma'][2] * 1e3:.4f} um, "
          f"principal point offset ({camera['parameters'][0]:.6f}, {camera['parameters'][1]:.6f}) mm, "
          f"{out['observations']} stars, {time.time() - t0:.1f} s")
    whole = starcal.calibrate(path, distortion_degree=degree).calibration_json
    print(f"whole series: f = {whole['focal_length_mm']:.6f} mm +- {whole['uncertainty']['focal_length_um']:.4f} um, "
          f"principal point offset ({whole['principal_point_offset_mm'][0]:.6f}, "
          f"{whole['principal_point_offset_mm'][1]:.6f}) mm")


if __name__ == "__main__":
    main()
