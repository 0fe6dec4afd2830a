# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""Camera control (``--camera``, ``--look-at``, ``--fov``, ``--ortho``, ``--crop``) against analytic framing:
the probe shader renders the world position P it shades, and each pixel must see the point the camera model
says it sees."""

from __future__ import annotations

import math
import os
import sys

import numpy as np
import pytest

from clihelp import REPO, compile_probe, ruga

sys.path.insert(0, os.path.join(REPO, "tools"))
from rugakit.io.exr import read_exr  # noqa: E402
from rugakit.author.scenes import ELBOW_VIEWS  # noqa: E402

CAM_Z = 0.1597  # scenes/plane_rest.usda: its camera at (0, 0, CAM_Z) looking down -Z at the z = 0 plane


@pytest.fixture(scope="module")
def probe(tmp_path_factory):
    return compile_probe(tmp_path_factory.mktemp("probe"))


def _p(tmp_path, probe, scene, res, *args, name="p"):
    out = tmp_path / f"{name}.exr"
    proc = ruga("render", scene, "--shader", probe, "--output", "p_out", "--res", *map(str, res), *args,
                "-o", str(out))
    assert proc.returncode == 0, proc.stderr
    return read_exr(str(out)), proc


def _centres(n: int) -> np.ndarray:
    return (np.arange(n) + 0.5) / n


def test_ortho_width_and_centre(tmp_path, probe):
    """--ortho W on the plane's top camera: pixel (r, c) sees x = (c+0.5)/64 W - W/2, y = W/2 - (r+0.5)/64 W."""
    img, _ = _p(tmp_path, probe, "plane_rest", (64, 64), "--ortho", "0.05")
    w = 0.05
    x_ref = _centres(64) * w - w / 2
    np.testing.assert_allclose(img[32, :, 0], x_ref, atol=1e-5)
    np.testing.assert_allclose(img[:, 32, 1], -x_ref, atol=1e-5)
    np.testing.assert_allclose(img[..., 2], 0.0, atol=1e-6)


def test_fov(tmp_path, probe):
    """--fov 30 from CAM_Z: the image spans 2 CAM_Z tan(15 deg) of the 0.1 m plane, pixel centres by the pinhole."""
    img, _ = _p(tmp_path, probe, "plane_rest", (64, 64), "--fov", "30")
    half = CAM_Z * math.tan(math.radians(15))
    np.testing.assert_allclose(img[32, :, 0], (2 * _centres(64) - 1) * half, atol=1e-5)


def test_crop_is_the_region_at_full_scale(tmp_path, probe):
    """--crop X0 Y0 X1 Y1 renders that region of the frame at the full frame's pixel scale."""
    full, _ = _p(tmp_path, probe, "plane_rest", (64, 64), "--ortho", "0.05", name="full")
    crop, _ = _p(tmp_path, probe, "plane_rest", (64, 64), "--ortho", "0.05", "--crop", "0.25", "0.5", "0.75", "1",
                 name="crop")
    assert crop.shape == (32, 32, 3)
    np.testing.assert_allclose(crop, full[32:64, 16:48], atol=1e-6)


def test_look_at_centre_pixel_sees_the_target(tmp_path, probe):
    """An odd image's centre pixel looks straight down the view: it sees the target on the plane; and the
    camera is upright, without roll: its centre column sees the plane where the vertical plane through the eye
    and the target cuts it (the line through the target along the view's horizontal direction), the far side
    at the top."""
    img, _ = _p(tmp_path, probe, "plane_rest", (65, 65), "--look-at", "0.02,-0.1,0.2", "0.01,0.005,0")
    np.testing.assert_allclose(img[32, 32], [0.01, 0.005, 0.0], atol=2e-4)
    h = np.array([0.01 - 0.02, 0.005 + 0.1])  # target - eye, horizontal
    for r in (20, 26, 38, 44):
        q = img[r, 32, :2] - [0.01, 0.005]
        assert abs(q[0] * h[1] - q[1] * h[0]) / np.linalg.norm(h) < 2e-4, (r, img[r, 32])
    assert img[24, 32, 1] > img[40, 32, 1]


def test_named_view_and_its_frame(tmp_path, probe):
    """--camera NAME picks the scene's camera of that name and, without --frame, the frame it is meant for;
    the centre pixel sees a point on the camera's line of sight (eye -> target of rugakit.author.scenes.ELBOW_VIEWS)."""
    view = ELBOW_VIEWS[0]
    img, proc = _p(tmp_path, probe, "elbow", (33, 33), "--camera", view.name)
    assert f"camera {view.name} is meant for frame {view.frame:g}" in proc.stderr
    assert "rest pose" not in proc.stderr
    eye, d = np.array(view.eye), np.subtract(view.target, view.eye)
    d /= np.linalg.norm(d)
    p = img[16, 16].astype(np.float64)
    assert np.linalg.norm(np.cross(p - eye, d)) < 1e-3, p
    # an explicit --frame wins
    _, proc = _p(tmp_path, probe, "elbow", (9, 9), "--camera", view.name, "--frame", "1", name="f1")
    assert "meant for frame" not in proc.stderr and "rest pose" in proc.stderr


@pytest.mark.parametrize("args, needle", [
    (["--camera", "nosuch"], "has no camera of that name (cameras: Camera, inside, inside_close)"),
    (["--fov", "0"], "--fov 0: a field of view is between 0 and 180 degrees"),
    (["--ortho", "-1"], "--ortho -1: the width must be a positive number"),
    (["--fov", "30", "--ortho", "1"], "perspective or orthographic"),
    (["--crop", "0.5", "0", "0.2", "1"], "expected 0 <= X0 < X1 <= 1"),
    (["--camera", "inside", "--look-at", "0,0,1", "0,0,0"], "pick a scene camera or place one"),
    (["--look-at", "1,2", "0,0,0"], "--look-at 1,2: expected x,y,z"),
    (["--look-at", "0,0,1", "0,0,1"], "the eye and the target coincide"),
])
def test_bad_camera_options(tmp_path, args, needle):
    out = tmp_path / "x.exr"
    proc = ruga("render", "elbow", "--output", "tension", "--res", "8", *args, "-o", str(out))
    err = proc.stderr.strip().splitlines()
    assert proc.returncode == 1 and len(err) == 1 and needle in err[0], proc.stderr
    assert not out.exists() and os.listdir(tmp_path) == []
