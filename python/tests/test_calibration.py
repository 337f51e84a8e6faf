"""starcal.Calibration against `starcal map` on the same calibration.json and pixels."""
import json

import numpy as np
import pytest

import starcal
from conftest import check_cli, read_csv, run_cli


@pytest.fixture(scope="module")
def calibration_path(sim_series):
    return sim_series / "cal" / "calibration.json"


def grid_pixels(cal, n=7):
    w, h = cal.image_size_px
    xs, ys = np.meshgrid(np.linspace(0, w - 1, n), np.linspace(0, h - 1, n))
    return np.column_stack([xs.ravel(), ys.ravel()]) + np.array([0.123, 0.456])


def test_attributes_match_the_file(calibration_path):
    cal = starcal.Calibration.load(calibration_path)
    with open(calibration_path) as f:
        j = json.load(f)
    assert cal.f == j["focal_length_mm"]
    assert cal.principal_point_px == tuple(j["principal_point_px"])
    assert cal.distortion["type"] == j["distortion"]["type"]
    assert cal.distortion["degree"] == j["distortion"]["degree"]
    assert cal.image_size_px == tuple(j["image_size_px"])
    assert cal.uncertainty is not None and cal.uncertainty["focal_length_um"] > 0
    assert "starcal.Calibration" in repr(cal)


def test_direction_from_pixel_matches_cli_map(calibration_path, tmp_path):
    cal = starcal.Calibration.load(calibration_path)
    xy = grid_pixels(cal)
    np.savetxt(tmp_path / "px.csv", xy, delimiter=",", header="x_px,y_px", comments="", fmt="%.17g")
    check_cli("map", "--calibration", calibration_path, "--pixels", tmp_path / "px.csv", "--out", tmp_path / "d.csv")
    cli = read_csv(tmp_path / "d.csv")
    dirs = cal.direction_from_pixel(xy)
    assert dirs.shape == (len(xy), 3) and dirs.dtype == np.float64
    expected = np.column_stack([cli["X"], cli["Y"], cli["Z"]])
    assert np.max(np.abs(dirs - expected)) <= 1e-12
    np.testing.assert_allclose(np.linalg.norm(dirs, axis=1), 1.0, atol=1e-15)
    # The inverse, and `starcal map --directions` on the same directions.
    np.savetxt(tmp_path / "dirs.csv", dirs, delimiter=",", header="X,Y,Z", comments="", fmt="%.17g")
    check_cli("map", "--calibration", calibration_path, "--directions", tmp_path / "dirs.csv",
              "--out", tmp_path / "p.csv")
    back_cli = read_csv(tmp_path / "p.csv")
    back = cal.pixel_from_direction(dirs)
    assert back.shape == (len(xy), 2)
    assert np.max(np.abs(back - np.column_stack([back_cli["x_px"], back_cli["y_px"]]))) <= 1e-12
    assert np.max(np.abs(back - xy)) <= 1e-9


def test_one_point_and_lists(calibration_path):
    cal = starcal.Calibration.load(calibration_path)
    d = cal.direction_from_pixel([100.0, 200.0])
    assert d.shape == (3,)
    np.testing.assert_array_equal(d, cal.direction_from_pixel(np.array([[100.0, 200.0]]))[0])
    np.testing.assert_allclose(cal.pixel_from_direction(d), [100.0, 200.0], atol=1e-9)


def test_conditions_the_calibration_has_no_model_for_raise_like_the_cli(calibration_path, tmp_path):
    cal = starcal.Calibration.load(calibration_path)
    if cal.temperature_law is not None:
        pytest.skip("this calibration has a temperature law")
    with pytest.raises(starcal.InputError) as e:
        cal.direction_from_pixel([[10.0, 10.0]], temperature_c=20.0)
    np.savetxt(tmp_path / "px.csv", [[10.0, 10.0]], delimiter=",", header="x_px,y_px", comments="")
    r = run_cli("map", "--calibration", calibration_path, "--pixels", tmp_path / "px.csv", "--temperature-c", 20)
    assert r.returncode != 0
    assert str(e.value) in r.stderr
    with pytest.raises(ValueError):
        cal.direction_from_pixel([[10.0, 10.0]], spectral_class="X")


def test_bad_points_raise(calibration_path):
    cal = starcal.Calibration.load(calibration_path)
    with pytest.raises(starcal.DomainError, match=r"dirs\[1\]"):
        cal.pixel_from_direction([[0.0, 0.0, 1.0], [np.nan, 0.0, 1.0]])
    with pytest.raises(ValueError, match=r"dirs\[0\]"):
        cal.pixel_from_direction([[0.0, 0.0, -1.0]])  # behind the camera
    with pytest.raises(ValueError, match=r"xy\[0\]"):
        cal.direction_from_pixel([[1e6, 0.0]])  # far outside the sensor
    with pytest.raises(ValueError, match="shape"):
        cal.direction_from_pixel(np.zeros((4, 3)))
    with pytest.raises(ValueError, match="shape"):
        cal.direction_from_pixel(np.zeros((2, 2, 2)))
    with pytest.raises(ValueError, match="numeric"):
        cal.direction_from_pixel(np.array([["a", "b"]]))


def test_missing_and_malformed_files_raise(tmp_path):
    with pytest.raises(OSError) as e:
        starcal.Calibration.load(tmp_path / "none.json")
    assert isinstance(e.value, starcal.InputError) and isinstance(e.value, ValueError)
    assert "none.json" in str(e.value)
    (tmp_path / "bad.json").write_text("{\"focal_length_mm\": 35}")
    with pytest.raises(starcal.InputError, match="bad.json"):
        starcal.Calibration.load(str(tmp_path / "bad.json"))
