"""starcal.identify, starcal.calibrate and starcal.run against the CLI on the same inputs."""
import json
import os
import warnings

import numpy as np
import pytest

import starcal
from conftest import check_cli, read_csv


def numbers(value, prefix=""):
    """Every number of a JSON value, by its path."""
    out = {}
    if isinstance(value, dict):
        for k, v in value.items():
            out.update(numbers(v, f"{prefix}.{k}"))
    elif isinstance(value, list):
        for i, v in enumerate(value):
            out.update(numbers(v, f"{prefix}[{i}]"))
    elif isinstance(value, (int, float)) and not isinstance(value, bool):
        out[prefix] = float(value)
    return out


def assert_same_calibration(a, b):
    """The camera blocks of two calibration.json dicts agree to 1e-9 relative."""
    keys = ["focal_length_mm", "principal_point_px", "principal_point_offset_mm", "distortion"]
    na, nb = numbers({k: a[k] for k in keys}), numbers({k: b[k] for k in keys})
    assert na.keys() == nb.keys()
    assert len(na) > 10
    scale = max(abs(v) for v in nb.values())
    for k in na:
        assert abs(na[k] - nb[k]) <= 1e-9 * max(abs(nb[k]), 1e-6 * scale), (k, na[k], nb[k])


def sim_manifest(sim_series):
    return sim_series / "series" / "manifest.json"


def cli_calibration(sim_series):
    with open(sim_series / "cal" / "calibration.json") as f:
        return json.load(f)


@pytest.fixture(scope="module")
def catalog():
    return starcal.Catalog.load()


def test_calibrate_a_manifest_file_matches_the_cli(sim_series, catalog, tmp_path):
    r = starcal.calibrate(sim_manifest(sim_series), catalog=catalog)
    cli = cli_calibration(sim_series)
    assert_same_calibration(r.calibration_json, cli)
    cal = r.calibration
    assert isinstance(cal, starcal.Calibration)
    assert abs(cal.f - cli["focal_length_mm"]) <= 1e-9 * cli["focal_length_mm"]
    # Tables: one row per frame, the frames.csv attitudes; the stars of the fit.
    frames = r.frames
    cli_frames = read_csv(sim_series / "cal" / "frames.csv")
    assert list(frames["frame_id"]) == cli_frames["frame_id"]
    assert frames["used"].all()
    assert list(frames["identified_by"]) == ["hint"] * len(frames["frame_id"])  # the simulation's hints, verified
    assert np.all(frames["false_match_probability"] < 1e-9)
    q_cli = np.column_stack([cli_frames[k] for k in ["qw", "qx", "qy", "qz"]])
    assert np.max(np.abs(np.abs(np.sum(frames["cam_from_icrs"] * q_cli, axis=1)) - 1)) <= 1e-9
    stars = r.stars
    assert len({len(v) for v in stars.values()}) == 1
    used = stars["used"]
    rms = np.sqrt(np.mean(np.concatenate([stars["residual_x_px"][used], stars["residual_y_px"][used]]) ** 2))
    assert rms == pytest.approx(r.fit["residual_rms_px"], rel=1e-6)
    assert r.fit["observations"] == used.sum()
    # write() gives the CLI's files.
    names = r.write(tmp_path / "out")
    assert "calibration.json" in names
    with open(tmp_path / "out" / "calibration.json") as f:
        assert_same_calibration(json.load(f), cli)


def test_calibrate_in_memory_detections_matches_the_file_run(sim_series, catalog):
    with open(sim_manifest(sim_series)) as f:
        manifest = json.load(f)
    folder = os.path.dirname(sim_manifest(sim_series))
    for frame in manifest["frames"]:
        csv = read_csv(os.path.join(folder, frame["detections"]))
        frame["detections"] = {k: np.asarray(csv[k]) for k in ["x_px", "y_px", "flux", "snr", "fwhm_px", "sigma_px", "flags"] if k in csv}
    r = starcal.calibrate(manifest, "joint", catalog=catalog)
    assert_same_calibration(r.calibration_json, cli_calibration(sim_series))


def test_identify_matches_the_cli(sim_series, catalog, tmp_path):
    manifest_path = sim_manifest(sim_series)
    with open(manifest_path) as f:
        manifest = json.load(f)
    folder = os.path.dirname(manifest_path)
    check_cli("identify", manifest_path, "--out", tmp_path / "id", "--quiet")
    cli = read_csv(tmp_path / "id" / "frames.csv")
    frame = manifest["frames"][0]
    dets = read_csv(os.path.join(folder, frame["detections"]))
    dets = {k: dets[k] for k in ["x_px", "y_px", "flux", "snr", "fwhm_px", "sigma_px", "flags"] if k in dets}
    hint = frame.get("pointing_hint")
    r = starcal.identify(dets, manifest["camera"], hint=hint, time_utc=frame["time_utc"], catalog=catalog)
    assert r["identified"], r["reason"]
    q_cli = np.array([cli[k][0] for k in ["qw", "qx", "qy", "qz"]])
    assert abs(abs(np.dot(r["cam_from_icrs"], q_cli)) - 1) <= 1e-12
    assert len(r["matches"]["catalog_id"]) == cli["stars_identified"][0]
    assert r["focal_length_mm"] == pytest.approx(manifest["camera"]["focal_length_mm"], rel=0.02)
    # Lost in space (no hint) finds the same attitude within 1 arcsec.
    lis = starcal.identify(dets, manifest["camera"], time_utc=frame["time_utc"], catalog=catalog)
    assert lis["identified"], lis["reason"]
    assert r["identified_by"] == "hint" and lis["identified_by"] == "lost_in_space"
    assert 0 <= r["false_match_probability"] < 1e-9  # the hinted match verified like lost-in-space
    assert 0 <= lis["false_match_probability"] < 1e-9  # the identifier's acceptance threshold
    angle = 2 * np.arccos(min(1.0, abs(np.dot(lis["cam_from_icrs"], q_cli))))
    assert np.degrees(angle) * 3600 < 1.0
    # A hint without roll_deg: the roll is searched (by lost-in-space), the same attitude.
    rollless = starcal.identify(dets, manifest["camera"], hint={k: hint[k] for k in ["ra_deg", "dec_deg"]},
                                time_utc=frame["time_utc"], catalog=catalog)
    assert rollless["identified_by"] == "lost_in_space" and "no roll_deg" in rollless["hint_note"]
    angle = 2 * np.arccos(min(1.0, abs(np.dot(rollless["cam_from_icrs"], q_cli))))
    assert np.degrees(angle) * 3600 < 1.0


def test_run_writes_the_outputs(sim_series, catalog, tmp_path):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        r = starcal.run(sim_manifest(sim_series), tmp_path / "run", catalog=catalog, report=True)
    # report.html, or (Plotly.js not installed) the CLI's warning instead.
    no_report = [w for w in caught if "no report.html" in str(w.message)]
    assert (tmp_path / "run" / "report.html").exists() == (not no_report)
    assert ("report.html" in r.files) == (not no_report)
    for name in ["calibration.json", "frames.csv", "stars.csv"]:
        assert (tmp_path / "run" / name).exists(), name
    assert (tmp_path / "run" / "analysis").is_dir()
    assert_same_calibration(r.calibration_json, cli_calibration(sim_series))


def test_pipeline_errors(sim_series, catalog, tmp_path):
    with pytest.raises(OSError, match="missing.json"):
        starcal.calibrate(tmp_path / "missing.json", catalog=catalog)
    with pytest.raises(ValueError, match="method"):
        starcal.calibrate(sim_manifest(sim_series), "best", catalog=catalog)
    with pytest.raises(ValueError, match="unknown option 'degree'"):
        starcal.calibrate(sim_manifest(sim_series), degree=3, catalog=catalog)
    with pytest.raises(ValueError):  # stepwise has no sigma floor (refused, not ignored)
        starcal.calibrate(sim_manifest(sim_series), "stepwise", sigma_floor_px=0.1, catalog=catalog)
    with pytest.raises(starcal.InputError, match="frame"):
        starcal.calibrate({"camera": {"width_px": 10, "height_px": 10, "pixel_pitch_um": 5, "focal_length_mm": 10},
                           "frames": [{"id": "a", "time_utc": "2020-01-01T00:00:00Z"}]}, catalog=catalog)
    with pytest.raises(ValueError, match="time_utc"):
        starcal.identify({"x_px": [1.0], "y_px": [2.0], "flux": [1.0]}, {"width_px": 10, "height_px": 10, "pixel_pitch_um": 5,
                                                          "focal_length_mm": 10}, catalog=catalog)
    with pytest.raises(ValueError, match="non-finite"):
        starcal.identify({"x_px": [np.nan], "y_px": [2.0], "flux": [1.0]}, {"width_px": 10, "height_px": 10, "pixel_pitch_um": 5,
                                                             "focal_length_mm": 10},
                         time_utc="2020-01-01T00:00:00Z", catalog=catalog)
