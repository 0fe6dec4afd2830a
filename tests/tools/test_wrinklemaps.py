# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""ruga_wrinklemaps' files, checked before anything renders, and `ruga wrinklemap`: a missing or unreadable
map, a missing UDIM tile, a map of the wrong channel count are one error line, a non-zero exit and nothing
written; the map tool records the direction it found, which the shader reads back."""

from __future__ import annotations

import os
import sys

import numpy as np
import pytest

from clihelp import REPO, SCENES, painted_layer, ruga

sys.path.insert(0, os.path.join(REPO, "tools"))
from rugakit.io.exr import read_exr, write_exr  # noqa: E402
from rugakit.author.wrinklemap import dominant_angle  # noqa: E402

PLANE = os.path.join(SCENES, "plane_uniaxial_compress.usda")


def _bake(tmp_path, *params):
    out = tmp_path / "out" / "w.exr"
    out.parent.mkdir(exist_ok=True)
    args = ["bake", PLANE, "--shader", "ruga_wrinklemaps", "--res", "8"]
    for p in params:
        args += ["--param", p]
    return ruga(*args, "-o", f"weight2={out}"), out


@pytest.fixture()
def files(tmp_path):
    rgb = tmp_path / "rgb.exr"
    write_exr(str(rgb), np.zeros((8, 8, 3), np.float32))
    grey = tmp_path / "grey.exr"
    write_exr(str(grey), np.zeros((8, 8, 1), np.float32))
    junk = tmp_path / "junk.tx"
    junk.write_text("not an image")
    return {"rgb": str(rgb), "grey": str(grey), "junk": str(junk), "tiles": str(tmp_path / "t.<UDIM>.exr")}


@pytest.mark.parametrize("params, needle", [
    (["map2={missing}"], "no such file"),
    (["map2={junk}"], "is not a readable image"),
    (["map2={tiles}"], "no such UDIM tile"),
    (["map2={rgb}"], "has 3 channels; a height map has 1, or 6"),
    (["map2={grey}", "map2_type=normal"], "has 1 channels; a normal map has 3"),
    (["map2_mask={missing}"], "no such file"),
])
def test_bad_maps_are_refused_before_rendering(tmp_path, files, params, needle):
    files = dict(files, missing=str(tmp_path / "nope.tx"))
    proc, out = _bake(tmp_path, *[p.format(**files) for p in params])
    err = proc.stderr.strip().splitlines()
    assert proc.returncode == 1 and len(err) == 1 and needle in err[0], proc.stderr
    assert not out.exists() and os.listdir(out.parent) == []


def test_good_maps_pass(tmp_path, files):
    proc, out = _bake(tmp_path, f"map2={files['grey']}", f"map3={files['rgb']}", "map3_type=normal")
    assert proc.returncode == 0, proc.stderr
    assert read_exr(str(out)).max() > 0.99  # the x map under x compression


def test_a_map_region_primvar_is_bound(tmp_path, files):
    """A mesh's ``map2_region`` primvar reaches Map 2 Region as a renderer binds a primvar by name: painted as a
    ramp across the plane (0 at one edge, 1 at the other), map 2's weight under the plane's full x compression
    follows it, where without the primvar it is 1 everywhere."""
    scene = painted_layer(PLANE, lambda unit: {"map2_region": unit[:, 0]}, tmp_path / "painted.usda")
    out = tmp_path / "w.exr"
    proc = ruga("bake", scene, "--shader", "ruga_wrinklemaps", "--res", "16", "--param", f"map2={files['grey']}",
                "-o", f"weight2={out}")
    assert proc.returncode == 0, proc.stderr
    w = read_exr(str(out))[..., 0].astype(np.float64)
    cols = w.mean(axis=0)
    ramp = (np.arange(16) + 0.5) / 16  # the ramp at the pixel centres (the plane fills its UV tile)
    assert np.abs(np.sort(cols) - ramp).max() < 0.05, cols
    assert abs(np.corrcoef(cols, ramp)[0, 1]) > 0.99, cols


@pytest.mark.parametrize("angle", [0.0, 30.0, 90.0, 135.0])
def test_dominant_angle_of_a_fold_pattern(angle):
    """Folds across direction angle (height varying along it): the structure tensor's axis is that angle."""
    n = 128
    s, t = np.meshgrid((np.arange(n) + 0.5) / n, 1 - (np.arange(n) + 0.5) / n)
    a = np.radians(angle)
    h = np.sin(2 * np.pi * 8 * (s * np.cos(a) + t * np.sin(a)))
    got = dominant_angle(h, np.ones_like(h, bool))
    assert min(abs(got - angle), 180 - abs(got - angle)) < 1.0, got


def test_wrinklemap_records_its_direction(tmp_path):
    out = tmp_path / "m.tx"
    proc = ruga("wrinklemap", PLANE, "--frame", "1", "--res", "64", "-o", str(out))
    assert proc.returncode == 0, proc.stderr
    from rugakit.site.bpyenv import ensure_bpy_site

    ensure_bpy_site()
    import OpenImageIO as oiio

    inp = oiio.ImageInput.open(str(out))
    spec = inp.spec()
    inp.close()
    angle = spec.getattribute("ruga:compression_angle")
    assert spec.nchannels == 6 and min(angle, 180 - angle) < 5.0, angle  # compressed along x (s): 0 degrees
    # the shader reads it: a map set to 90 degrees but told to take the map's own answers to x compression
    w = tmp_path / "w.exr"
    proc = ruga("bake", PLANE, "--shader", "ruga_wrinklemaps", "--res", "8", "--param", f"map2={out}",
                "--param", "map2_angle=90", "--param", "map2_direction=map", "-o", f"weight2={w}")
    assert proc.returncode == 0 and read_exr(str(w)).min() > 0.99, proc.stderr
    bad = ruga("wrinklemap", PLANE, "--res", "16", "-o", str(tmp_path / "n.tx"))
    assert bad.returncode == 1 and "--frame" in bad.stderr and not (tmp_path / "n.tx").exists()
