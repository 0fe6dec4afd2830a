# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""The harness (``ruga bake`` / ``ruga render``) against analytic values, and its error handling.

The probe shader returns st, Pref, P and the UV metrics (Eq. 1) it computes from Dx/Dy. On the affine plane
scenes all of them are known in closed form from the pixel's st: that checks the pixel convention, the
binding contract (Pref through its parameter, st through its parameter, P = the deformed pose) and the
derivatives in one go.
"""

from __future__ import annotations

import hashlib
import os

import numpy as np
import pytest

from clihelp import SCENES, compile_probe, ruga
from rugakit.io.exr import read_exr

W, H = 48, 40
PLANE_SIDE = 0.1


def _rot_axis(axis, degrees):
    """Rodrigues' rotation matrix."""
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    a = np.radians(degrees)
    return np.eye(3) + np.sin(a) * K + (1 - np.cos(a)) * K @ K


def _rot2(degrees):
    a = np.radians(degrees)
    return np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])


def _in_plane(F2):
    A = np.eye(3)
    A[:2, :2] = F2
    return A


# The reference scenes' affine maps P = A Pref + b and rest sizes, as their documentation states them
# (written out here independently of the generator).
AFFINE = {
    "plane_rest": dict(A=np.eye(3), b=np.zeros(3), size=(0.1, 0.1)),
    "plane_biaxial": dict(A=np.diag([1.3, 0.8, 1.0]), b=np.zeros(3), size=(0.1, 0.1)),
    "plane_simple_shear": dict(A=_in_plane([[1, 0.4], [0, 1]]), b=np.zeros(3), size=(0.1, 0.1)),
    "plane_rigid": dict(A=_rot_axis((1, 2, 3), 37), b=np.array([0.3, -0.2, 0.5]), size=(0.1, 0.1)),
    "plane_nonconformal": dict(A=_in_plane(_rot2(30) @ np.diag([0.6, 1]) @ _rot2(-30)), b=np.zeros(3),
                               size=(0.1, 0.05)),
}


@pytest.fixture(scope="module")
def probe(tmp_path_factory):
    return compile_probe(tmp_path_factory.mktemp("probe"))


def _bake(probe, tmp_path, scene, outputs, *extra):
    args = ["bake", scene, "--shader", probe, "--res", str(W), str(H), *extra]
    for o in outputs:
        args += ["-o", f"{o}={tmp_path / (o + '.exr')}"]
    proc = ruga(*args)
    assert proc.returncode == 0, proc.stderr
    return {o: read_exr(str(tmp_path / (o + ".exr"))) for o in outputs}


@pytest.mark.parametrize("scene", ["plane_biaxial", "plane_simple_shear", "plane_rigid", "plane_nonconformal"])
def test_probe_reproduces_binding_and_metrics(probe, tmp_path, scene):
    a = AFFINE[scene]
    out = _bake(probe, tmp_path, scene, ["st_out", "pref_out", "p_out", "metric_rest", "metric_def", "coverage"])
    cov = out["coverage"][..., 0] > 0
    assert cov.all(), "the plane's UV chart covers the whole square"
    c, r = np.meshgrid(np.arange(W), np.arange(H))
    st = np.stack([(c + 0.5) / W, 1.0 - (r + 0.5) / H], -1)
    np.testing.assert_allclose(out["st_out"][..., :2], st, atol=1e-4)
    np.testing.assert_allclose(out["st_out"][..., 2], 0, atol=1e-7)
    # rest pose: the plane of size (width, height) centred at the origin, st spanning it
    width, height = a["size"]
    rest = np.stack([(st[..., 0] - 0.5) * width, (st[..., 1] - 0.5) * height, 0 * st[..., 0]], -1)
    np.testing.assert_allclose(out["pref_out"], rest, atol=1e-4 * PLANE_SIDE)
    deformed = rest @ a["A"].T + a["b"]  # P = A Pref + b, the scene's affine map
    np.testing.assert_allclose(out["p_out"], deformed, atol=1e-4 * PLANE_SIDE)
    # Eq. 1 from the derivatives: G = Jr^T Jr with Jr = diag(width, height); g = (A Jr)^T (A Jr)
    Jr = np.array([[width, 0], [0, height], [0, 0]])
    for key, J in (("metric_rest", Jr), ("metric_def", a["A"] @ Jr)):
        M = J.T @ J
        want = np.array([M[0, 0], M[0, 1], M[1, 1]])
        got = out[key].reshape(-1, 3)
        np.testing.assert_allclose(got, np.broadcast_to(want, got.shape), rtol=1e-4, atol=1e-4 * np.abs(want).max())


def test_parameters_reach_the_shader(probe, tmp_path):
    out = _bake(probe, tmp_path, "plane_rest", ["gain_out", "label_len"], "--param", "gain=2.5", "--param", "label=abcdefg")
    assert out["gain_out"].shape == (H, W, 1)
    np.testing.assert_array_equal(out["gain_out"], 2.5)
    np.testing.assert_array_equal(out["label_len"], 7)


def test_float_outputs_are_one_Y_channel_and_triples_are_RGB(probe, tmp_path):
    import OpenImageIO as oiio

    _bake(probe, tmp_path, "plane_rest", ["gain_out", "st_out"])
    for name, chans in (("gain_out", ("Y",)), ("st_out", ("R", "G", "B"))):
        spec = oiio.ImageInput.open(str(tmp_path / f"{name}.exr")).spec()
        assert tuple(spec.channelnames) == chans
        assert spec.format == oiio.FLOAT


def test_uncovered_pixels_are_zero(probe, tmp_path):
    from pxr import Usd, UsdGeom

    # plane_rest with its UVs squeezed into [0.25, 0.75] x [0, 0.5]: the rest of UV space is uncovered
    stage = Usd.Stage.Open(os.path.join(SCENES, "plane_rest.usda"))
    pv = UsdGeom.PrimvarsAPI(stage.GetPrimAtPath("/World/Plane")).GetPrimvar("st")
    st = np.array(pv.Get()) * 0.5 + [0.25, 0.0]
    pv.Set([tuple(x) for x in st])
    scene = tmp_path / "half.usda"
    stage.GetRootLayer().Export(str(scene))
    out = _bake(probe, tmp_path, str(scene), ["st_out", "coverage"])
    cov = out["coverage"][..., 0] > 0
    c, r = np.meshgrid(np.arange(W), np.arange(H))
    s, t = (c + 0.5) / W, 1.0 - (r + 0.5) / H
    inside = (s > 0.25) & (s < 0.75) & (t < 0.5)
    assert np.array_equal(cov, inside)
    assert np.all(out["st_out"][~cov] == 0)


def test_deterministic_bytes(probe, tmp_path):
    digests = []
    for i in range(2):
        d = tmp_path / str(i)
        d.mkdir()
        _bake(probe, d, "plane_pure_shear", ["metric_def"])
        digests.append(hashlib.sha256((d / "metric_def.exr").read_bytes()).hexdigest())
    assert digests[0] == digests[1]


def test_render_through_camera(probe, tmp_path):
    out = tmp_path / "st.png"
    proc = ruga("render", "plane_rest", "--shader", probe, "--output", "st_out", "--res", "64", "64", "-o", str(out))
    assert proc.returncode == 0, proc.stderr
    img = read_exr(str(tmp_path / "st.exr"))
    assert out.exists() and img.shape == (64, 64, 3)
    # the camera looks down -Z at the plane: s grows to the right, t upwards
    row = img[32, :, 0]
    col = img[:, 32, 1]
    covered = img[..., 0] > 0
    assert covered.mean() > 0.2
    assert np.all(np.diff(row[row > 0]) > 0) and np.all(np.diff(col[col > 0]) < 0)


# ------------------------------------------------------------------------------------------- errors
def _no_outputs(tmp_path):
    return [f for f in os.listdir(tmp_path) if f.endswith(".exr") or ".tmp" in f]


def test_missing_rest_pose(probe, tmp_path):
    scene = tmp_path / "norest.usda"
    text = open(os.path.join(SCENES, "plane_biaxial.usda")).read()
    start = text.index("point3f[] primvars:Pref")
    end = text.index(")", text.index("interpolation", start)) + 1
    scene.write_text(text[:start] + text[end:])
    proc = ruga("bake", str(scene), "--shader", probe, "-o", f"st_out={tmp_path / 'x.exr'}")
    assert proc.returncode != 0
    assert "no rest pose" in proc.stderr and "norest.usda" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    assert _no_outputs(tmp_path) == []


def test_bad_parameter_name_lists_valid_ones(probe, tmp_path):
    proc = ruga("bake", "plane_rest", "--shader", probe, "--param", "gian=2", "-o", f"st_out={tmp_path / 'x.exr'}")
    assert proc.returncode != 0
    assert "no parameter 'gian'" in proc.stderr and "gain" in proc.stderr and "label" in proc.stderr
    assert _no_outputs(tmp_path) == []


def test_bad_parameter_value_and_output(probe, tmp_path):
    proc = ruga("bake", "plane_rest", "--shader", probe, "--param", "gain=lots", "-o", f"st_out={tmp_path / 'x.exr'}")
    assert proc.returncode != 0 and "'gain' is a float" in proc.stderr
    proc = ruga("bake", "plane_rest", "--shader", probe, "-o", f"nope={tmp_path / 'x.exr'}")
    assert proc.returncode != 0 and "no output 'nope'" in proc.stderr and "st_out" in proc.stderr
    assert _no_outputs(tmp_path) == []


def test_missing_and_corrupt_scene(probe, tmp_path):
    proc = ruga("bake", str(tmp_path / "missing.usda"), "--shader", probe, "-o", f"st_out={tmp_path / 'x.exr'}")
    assert proc.returncode != 0 and "missing.usda" in proc.stderr
    bad = tmp_path / "corrupt.usda"
    bad.write_text("#usda 1.0\ndef Mesh \"M\" {\n  point3f[] points = [(0, 0\n")
    proc = ruga("bake", str(bad), "--shader", probe, "-o", f"st_out={tmp_path / 'x.exr'}")
    assert proc.returncode != 0 and "corrupt.usda" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1, proc.stderr
    assert _no_outputs(tmp_path) == []


def test_unwritable_output_leaves_nothing(probe, tmp_path):
    proc = ruga("bake", "plane_rest", "--shader", probe, "-o", f"st_out={tmp_path / 'no' / 'x.exr'}")
    assert proc.returncode != 0 and "does not exist" in proc.stderr


def test_udim_tiles_and_offsets():
    """UDIM numbering 1001 + u + 10 v; 'auto' finds the tiles the UVs touch (a coordinate on a tile's upper
    edge belongs to the tile below it); ranges and lists parse, junk is refused."""
    from types import SimpleNamespace

    from rugakit.render.bake import parse_udim, tile_path
    from rugakit.site.errors import RugaError
    from rugakit.io.udim import udim_offset, udim_tiles

    assert udim_offset(1001) == (0, 0) and udim_offset(1002) == (1, 0) and udim_offset(1011) == (0, 1)
    assert udim_offset(1020) == (9, 1)
    assert udim_tiles(np.array([[0.0, 0.0], [1.0, 1.0], [0.5, 0.5]])) == [1001]
    assert udim_tiles(np.array([[1.5, 0.2], [0.2, 1.5], [np.nan, 0.0]])) == [1002, 1011]
    md = SimpleNamespace(st=np.array([[0.5, 0.5], [1.5, 0.5]]), st_indices=np.array([0, 1, 1]))
    stage = SimpleNamespace(meshes=[md])
    assert parse_udim("auto", stage) == [1001, 1002]
    assert parse_udim("1001-1003,1012", stage) == [1001, 1002, 1003, 1012]
    assert tile_path("h.<UDIM>.exr", 1002) == "h.1002.exr"
    for bad in ("abc", "1003-1001", "999"):
        with pytest.raises(RugaError):
            parse_udim(bad, stage)


def test_udim_needs_the_token(probe, tmp_path):
    """--udim without <UDIM> in an output name (or the token without --udim) is refused before rendering."""
    proc = ruga("bake", SCENES + "/plane_rest.usda", "--shader", "ruga_wrinkles", "--udim", "1001",
                "-o", f"height={tmp_path}/h.exr")
    assert proc.returncode != 0 and "<UDIM>" in proc.stderr
    proc = ruga("bake", SCENES + "/plane_rest.usda", "--shader", "ruga_wrinkles",
                "-o", f"height={tmp_path}/h.<UDIM>.exr")
    assert proc.returncode != 0 and "--udim" in proc.stderr
    assert not list(tmp_path.iterdir())
