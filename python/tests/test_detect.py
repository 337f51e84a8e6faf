"""starcal.detect against `starcal detect` on the same pixels, and its input checks."""
import json
import os

import numpy as np
import pytest

import starcal
from conftest import REAL_TETRA3, check_cli, read_csv

COLUMNS = ["x_px", "y_px", "flux", "snr", "fwhm_px", "sigma_px", "flags"]


def cli_detect(tmp_path, image_paths, *options):
    """`starcal detect` on a manifest of the given image files; returns {frame id: CSV columns}."""
    frames = [{"id": f"f{i}", "time_utc": "2019-07-29T20:47:26Z", "image": os.path.abspath(p)}
              for i, p in enumerate(image_paths)]
    pixels, _ = starcal.read_image(image_paths[0])
    h, w = pixels.shape
    manifest = {"camera": {"width_px": w, "height_px": h, "pixel_pitch_um": 6.9, "focal_length_mm": 35.0},
                "frames": frames}
    (tmp_path / "m.json").write_text(json.dumps(manifest))
    check_cli("detect", tmp_path / "m.json", "--out", tmp_path / "det", "--threads", 1, "--quiet", *options)
    return {f["id"]: read_csv(tmp_path / "det" / "frames" / f"{f['id']}.csv") for f in frames}


def assert_same_stars(py, cli):
    assert len(py["x_px"]) == len(cli["x_px"]) > 0
    for name in ["x_px", "y_px", "sigma_px", "fwhm_px"]:
        if name in cli:
            np.testing.assert_allclose(py[name], cli[name], rtol=0, atol=1e-6, equal_nan=True, err_msg=name)
    for name in ["flux", "snr"]:
        if name in cli:
            np.testing.assert_allclose(py[name], cli[name], rtol=1e-9, equal_nan=True, err_msg=name)
    if "flags" in cli:
        np.testing.assert_array_equal(py["flags"], cli["flags"].astype(np.uint32))


def test_simulated_fits_frames_match_the_cli(sim_images, tmp_path):
    root, manifest = sim_images
    paths = [os.path.join(root, f["image"]) for f in manifest["frames"]]
    cli = cli_detect(tmp_path, paths)
    for i, path in enumerate(paths):
        pixels, metadata = starcal.read_image(path)
        assert pixels.ndim == 2 and pixels.flags.c_contiguous
        py = starcal.detect(pixels, metadata=metadata)
        assert set(py) == set(COLUMNS)
        assert len({len(v) for v in py.values()}) == 1
        assert py["flags"].dtype == np.uint32
        assert_same_stars(py, cli[f"f{i}"])


def test_real_frame_matches_the_cli_with_options(tmp_path):
    if not os.path.isdir(REAL_TETRA3):
        pytest.skip("shared real frames absent")
    path = os.path.join(REAL_TETRA3, sorted(n for n in os.listdir(REAL_TETRA3) if n.endswith(".tiff"))[0])
    cli = cli_detect(tmp_path, [path], "--centroid", "windowed", "--threshold-sigma", 6, "--max-stars", 80)["f0"]
    pixels, metadata = starcal.read_image(path)
    assert pixels.dtype == np.uint16
    py, summary = starcal.detect(pixels, metadata=metadata, centroid="windowed", threshold_sigma=6, max_stars=80,
                                 summary=True)
    assert_same_stars(py, cli)
    assert summary["usable"] and summary["stars"] == len(py["x_px"])


def test_float32_and_uint8_arrays(sim_images):
    root, manifest = sim_images
    pixels, metadata = starcal.read_image(os.path.join(root, manifest["frames"][0]["image"]))
    as_u16 = starcal.detect(pixels, metadata=metadata)
    # The same values as float32 (the file's SATURATE keyword applies to both): the same stars.
    as_f32 = starcal.detect(pixels.astype(np.float32), metadata=metadata)
    assert len(as_f32["x_px"]) == len(as_u16["x_px"]) > 10
    for name in ["x_px", "y_px", "flags"]:
        np.testing.assert_array_equal(as_f32[name], as_u16[name], err_msg=name)
    # uint8 (widened into a copy) is accepted and finds stars on a scaled copy.
    scaled = np.clip(pixels.astype(np.float64) / 256.0, 0, 255).astype(np.uint8)
    assert len(starcal.detect(scaled)["x_px"]) > 0


def test_bad_images_raise_clear_errors():
    img = np.zeros((64, 64), np.uint16)
    with pytest.raises(ValueError, match="2-D"):
        starcal.detect(np.zeros((8, 8, 3), np.uint16))
    with pytest.raises(ValueError, match="dtype"):
        starcal.detect(img.astype(np.float64))
    with pytest.raises(ValueError, match="dtype"):
        starcal.detect(img.astype(">u2"))
    with pytest.raises(ValueError, match="C-contiguous"):
        starcal.detect(np.zeros((64, 128), np.uint16)[:, ::2])
    with pytest.raises(ValueError, match="C-contiguous"):
        starcal.detect(np.asfortranarray(np.zeros((64, 65), np.uint16)))
    with pytest.raises(ValueError, match="numpy array"):
        starcal.detect([[1, 2], [3, 4]])
    with pytest.raises(ValueError, match="size must be positive"):
        starcal.detect(np.zeros((0, 5), np.uint16))
    with pytest.raises(starcal.OptionsError, match="unknown option 'thresold_sigma'"):
        starcal.detect(img, thresold_sigma=3)
    with pytest.raises(ValueError, match="threshold_sigma"):
        starcal.detect(img, threshold_sigma=-1)
    with pytest.raises(ValueError, match="centroid"):
        starcal.detect(img, centroid="best")
    with pytest.raises(OSError, match="nothing.fits"):
        starcal.read_image("/nonexistent/nothing.fits")
    # An empty (flat) frame is not an error: no stars, reported unusable in the summary.
    dets, summary = starcal.detect(img, summary=True)
    assert len(dets["x_px"]) == 0 and not summary["usable"] and summary["reason"]


def test_mask_keeps_a_hot_pixel_out_of_the_centroid():
    """A pixel set hot beside a star and marked in `mask` leaves the centroid as on the clean frame with that mask."""
    rng = np.random.default_rng(4)
    h, w = 200, 240
    yy, xx = np.mgrid[0:h, 0:w]
    image = rng.normal(1000.0, 10.0, (h, w))
    stars = [(60.3, 50.7), (150.6, 120.2), (200.1, 160.9), (40.8, 150.4), (120.5, 40.1), (180.2, 60.6)]
    for x, y in stars:
        image += 20000.0 * np.exp(-((xx - x) ** 2 + (yy - y) ** 2) / (2 * 0.9 ** 2))
    clean = image.astype(np.float32)
    hot = clean.copy()
    mask = np.zeros((h, w), dtype=bool)
    for x, y in stars:
        hot[int(round(y)) + 1, int(round(x)) + 1] += 30000.0
        mask[int(round(y)) + 1, int(round(x)) + 1] = True
    ref, s0 = starcal.detect(clean, mask=mask, fwhm_px=2.1, summary=True)
    got, s1 = starcal.detect(hot, mask=mask, fwhm_px=2.1, summary=True)
    assert len(got["x_px"]) == len(stars) == len(ref["x_px"])
    np.testing.assert_allclose(got["x_px"], ref["x_px"], atol=1e-9)
    np.testing.assert_allclose(got["y_px"], ref["y_px"], atol=1e-9)
    assert s1["masked_pixels"] == len(stars)
    assert all(int(f) & 128 for f in got["flags"])
    with pytest.raises(ValueError):
        starcal.detect(clean, mask=np.zeros((5, 5)))
