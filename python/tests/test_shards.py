"""starcal.Shard and starcal.shard_step: the joint fit over shards reaches the joint fit of the
whole series (starcal.calibrate with the same degree) to far below its sigmas."""
import json

import numpy as np
import pytest

import starcal
from conftest import check_cli


@pytest.fixture(scope="module")
def catalog():
    return starcal.Catalog.load()


def shard_manifests(sim_series, shards):
    """The simulated series' manifest split into `shards` manifests (every shards-th frame)."""
    with open(sim_series / "series" / "manifest.json") as f:
        manifest = json.load(f)
    folder = sim_series / "series"
    out = []
    for s in range(shards):
        m = dict(manifest)
        m["frames"] = [dict(fr, detections=str(folder / fr["detections"])) for fr in manifest["frames"][s::shards]]
        out.append(m)
    return out


def test_shards_converge_to_the_joint_fit(sim_series, catalog):
    degree = 3
    joint = starcal.calibrate(sim_series / "series" / "manifest.json", catalog=catalog, distortion_degree=degree)
    cal = joint.calibration_json
    shards = [starcal.Shard(m, catalog=catalog) for m in shard_manifests(sim_series, 3)]
    assert sum(s.frames_identified for s in shards) == 12
    camera = shards[0].start_camera(degree)
    steps = 0
    for _ in range(10):
        out = starcal.shard_step(camera, [s.reduce(camera) for s in shards])
        camera = {"distortion_degree": out["distortion_degree"], "parameters": out["parameters"]}
        steps += 1
        if np.all(np.abs(out["step"]) < 1e-4 * out["sigma"]):
            break
    assert steps < 10
    assert out["observations"] == joint.fit["observations"]
    f_mm, sigma_f_mm = camera["parameters"][2], out["sigma"][2]
    assert abs(f_mm - cal["focal_length_mm"]) < 0.01 * sigma_f_mm
    u0, v0 = cal["principal_point_offset_mm"]  # mm from the sensor centre, as the parameters
    assert abs(camera["parameters"][0] - u0) < 0.01 * out["sigma"][0]
    assert abs(camera["parameters"][1] - v0) < 0.01 * out["sigma"][1]
    # The sigmas agree with the joint fit's (calibration.json's uncertainty; unit weights there,
    # the Huber weights here: equal where almost no star is down-weighted).
    assert out["sigma"][2] * 1e3 == pytest.approx(cal["uncertainty"]["focal_length_um"], rel=0.05)
    assert out["sigma"][0] * 1e3 == pytest.approx(cal["uncertainty"]["principal_point_x_um"], rel=0.05)


def test_shard_errors(sim_series, catalog):
    shard = starcal.Shard(shard_manifests(sim_series, 4)[0], catalog=catalog)
    camera = shard.start_camera(3)
    with pytest.raises(starcal.OptionsError):
        shard.reduce(camera, pixel_phase=2)
    with pytest.raises(starcal.OptionsError):
        shard.reduce(camera, no_such_option=1)
    with pytest.raises(starcal.OptionsError):
        shard.reduce({"distortion_degree": 3, "parameters": [0.0, 0.0]})
    with pytest.raises(starcal.OptionsError):
        starcal.shard_step(camera, [])
    with pytest.raises(starcal.OptionsError):
        starcal.Shard(shard_manifests(sim_series, 4)[0], catalog=catalog, bogus=True)
