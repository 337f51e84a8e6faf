"""Fixtures of the starcal Python tests: the CLI built beside the module, small simulated
series, and the shared real frames (skipped when absent). Run by ctest (python_bindings) with
PYTHONPATH=<build>/python and STARCAL_CLI=<build>/tools/starcal."""
import json
import os
import subprocess

import numpy as np
import pytest

import starcal

SOURCE_DIR = os.environ.get("STARCAL_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
SHARED_DIR = os.environ.get("STARCAL_SHARED_DIR", os.path.join(SOURCE_DIR, "..", "shared"))
REAL_TETRA3 = os.path.join(SHARED_DIR, "data", "real", "tetra3")


def cli_path():
    path = os.environ.get("STARCAL_CLI")
    if not path or not os.path.exists(path):
        pytest.skip("STARCAL_CLI (the starcal program) not set; run through ctest")
    return path


def cli_environment():
    """The environment of a starcal program run: this one without LD_PRELOAD. Under the
    sanitized build ctest preloads clang's shared ASan runtime into python3 for the module,
    while the starcal program carries its own static runtime: both in one process abort at
    start ("incompatible ASan runtimes")."""
    env = dict(os.environ)
    env.pop("LD_PRELOAD", None)
    return env


def run_cli(*args):
    """Runs the starcal program; returns the CompletedProcess (stdout, stderr as text)."""
    return subprocess.run([cli_path(), *map(str, args)], capture_output=True, text=True,
                          env=cli_environment())


def check_cli(*args):
    r = run_cli(*args)
    assert r.returncode == 0, f"starcal {' '.join(map(str, args))} failed:\n{r.stderr}"
    return r


def read_csv(path):
    """A CSV written by starcal as a dict of numpy arrays (numbers) or lists (text)."""
    with open(path) as f:
        header = f.readline().strip().split(",")
        rows = [line.rstrip("\n").split(",") for line in f if line.strip()]
    out = {}
    for i, name in enumerate(header):
        values = [r[i] for r in rows]
        try:
            out[name] = np.array([float(v) for v in values])
        except ValueError:
            out[name] = values
    return out


@pytest.fixture(scope="session")
def sim_series(tmp_path_factory):
    """A simulated tetra3 series (12 frames, 60 stars, detections CSVs) and its CLI calibration."""
    root = tmp_path_factory.mktemp("sim")
    check_cli("simulate", "--preset", "tetra3", "--frames", 12, "--stars", 60, "--out", root / "series")
    check_cli("calibrate", root / "series" / "manifest.json", "--out", root / "cal", "--quiet")
    return root


@pytest.fixture(scope="session")
def sim_images(tmp_path_factory):
    """Two rendered 16-bit FITS frames of the tetra3 preset."""
    root = tmp_path_factory.mktemp("simimg")
    check_cli("simulate", "--preset", "tetra3", "--frames", 2, "--stars", 60, "--images", "--out", root)
    with open(root / "manifest.json") as f:
        manifest = json.load(f)
    return root, manifest


@pytest.fixture(scope="session")
def real_manifest(tmp_path_factory):
    """The manifest of the 8 real tetra3 frames (scripts/real_tetra3_manifest.py); skipped when absent."""
    if not os.path.isdir(REAL_TETRA3):
        pytest.skip(f"{REAL_TETRA3}: shared real frames absent")
    root = tmp_path_factory.mktemp("real")
    subprocess.run(["/usr/bin/python3", os.path.join(SOURCE_DIR, "scripts", "real_tetra3_manifest.py"), str(root),
                    "--shared", os.path.abspath(SHARED_DIR)], check=True, capture_output=True)
    return root / "manifest_tiff.json"
