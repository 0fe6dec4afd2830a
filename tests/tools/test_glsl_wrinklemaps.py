# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""ruga_wrinklemaps through ``ruga bake --backend glsl`` against the OSL bake of the same command: authored maps of
every kind on the shipped planes and the bent elbow, magnified (a pixel's footprint within a map texel), minified
(spanning several: the MIP levels and their blend) and anisotropic (the probes along the footprint's major axis),
OpenImageIO's lookups as ruga/glsl/texture.h reproduces them.
Over the pixels both backends cover:

- height: rms difference within 1 % of the OSL height's standard deviation;
- each weight (dimensionless): rms difference within 1 % of the OSL weight's rms, and of its standard deviation
  where it varies (a mask, a partial response);
- roughness and slope_covariance: within 1 % of the OSL output's standard deviation (of its rms where uniform);
- bump_normal: within 0.5 degree, off the charts' edge pixels.

The maps: a plain one-channel height map, a bump-slopes map made by ``ruga b2r`` (its six channels: two textures
in GLSL, and the covariance they give), a tangent-space normal map, a mask read from one channel of a four-channel
file, and a map made by ``ruga wrinklemap`` whose recorded direction the shader follows (map_direction = map), at
four angles, under weight_mode strain and multiply. And what the GLSL path refuses: a UDIM map, a missing
file; one line, a non-zero exit, nothing written. And the public node as a real-time viewer binds it (a camera, its
real-time inputs set). Skipped, saying why, where no OpenGL can be had.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from clihelp import DATA, REPO, SCENES, painted_layer, ruga
from rugakit.io.exr import write_exr
from rugakit.io.usdmesh import read_stage
from rugakit.render.glslbake import corner_arrays, library_dir
from rugakit.render.harness import Session
from test_glsl_bake import GL_MISSING, _angle, _bake, _check_spread, _covered, _interior

pytestmark = pytest.mark.skipif(GL_MISSING is not None, reason=f"no GLSL path here: {GL_MISSING}")
OUTPUTS = ("height", "bump_normal", "weight1", "weight2", "weight3", "weight4", "roughness", "slope_covariance")
#: texels per side of the test maps: at 64 and 96 px half a pixel's step is within a texel, at 12 px it spans 2.7
TEXELS = 64


def _grid() -> tuple[np.ndarray, np.ndarray]:
    """The texel centres (s, t) of a map, t running down the image as the lookups' t does."""
    c = (np.arange(TEXELS) + 0.5) / TEXELS
    return np.meshgrid(c, c)


@pytest.fixture(scope="module")
def maps(tmp_path_factory) -> dict[str, str]:
    """The authored maps (smooth, periodic over the tile, scene units): paths by kind."""
    d = tmp_path_factory.mktemp("maps")
    s, t = _grid()
    paths = {k: str(d / f"{k}.exr") for k in ("height", "folds", "normal", "mask")}
    height = 0.002 * (np.sin(2 * np.pi * 2 * s + 0.3) * np.cos(2 * np.pi * t) + 0.5 * np.sin(2 * np.pi * (s + 2 * t)))
    write_exr(paths["height"], height[..., None].astype(np.float32))
    folds = 0.003 * np.sin(2 * np.pi * 3 * t + 1.0) * (1 + 0.3 * np.cos(2 * np.pi * s))
    write_exr(paths["folds"], folds[..., None].astype(np.float32))
    phase = 2 * np.pi * (2 * s - t)  # a normal map of the height 0.4 sin(phase), in its texture's units
    n = np.stack([-0.8 * np.pi * 2 * np.cos(phase), -0.8 * np.pi * np.cos(phase), np.ones_like(s)], -1)
    write_exr(paths["normal"], (0.5 + 0.5 * n / np.linalg.norm(n, axis=-1, keepdims=True)).astype(np.float32))
    ramp = 0.2 + 0.8 * (0.5 + 0.5 * np.sin(2 * np.pi * s) * np.cos(2 * np.pi * t))
    mask = np.stack([np.zeros_like(s), np.ones_like(s), ramp, np.ones_like(s)], -1)  # the ramp in channel 2 of 4
    write_exr(paths["mask"], mask.astype(np.float32))
    paths["slopes"] = str(d / "slopes.tx")
    proc = ruga("b2r", paths["folds"], "-o", paths["slopes"])
    assert proc.returncode == 0, proc.stderr
    paths["recorded"] = str(d / "recorded.tx")  # ruga wrinklemap records the direction it finds (about 0 here)
    proc = ruga("wrinklemap", "plane_uniaxial_compress", "--frame", "1", "--res", str(TEXELS), "-o", paths["recorded"])
    assert proc.returncode == 0, proc.stderr
    return paths


def _params(**values: str) -> tuple[str, ...]:
    """--param arguments."""
    return tuple(a for k, v in values.items() for a in ("--param", f"{k}={v}"))


def _four_maps(m: dict[str, str]) -> tuple[str, ...]:
    """Four maps at four angles, the weights from the strain, a mask on map 4."""
    return _params(map1=m["height"], map1_angle="70", map2=m["slopes"], map2_angle="0", map2_onset="0.01",
                   map2_full="0.3", map3=m["normal"], map3_type="normal", map3_angle="45", map3_scale="0.8",
                   map4=m["folds"], map4_angle="30", map4_mask=m["mask"], map4_mask_channel="2", map4_curve="linear")


def _recorded_and_masked(m: dict[str, str]) -> tuple[str, ...]:
    """A map following its recorded direction, and a masked one under weight_mode multiply."""
    return _params(map1=m["recorded"], map1_direction="map", map1_angle="90", map2=m["height"], map2_angle="135",
                   map2_mask=m["mask"], map2_mask_channel="2", weight_mode="multiply", map2_external="0.6",
                   map2_scale="2", map2_gamma="2")


#: (scene, resolution, parameters from the maps' paths, arguments after them): magnified, then minified, then the
#: elbow bent 120 degrees (Catmull-Clark: footprints of every shape), its bump-slopes map turned to its compression,
#: and the compressed plane with its UV map stretched (_scene)
CASES = [
    ("plane_uniaxial_compress", 96, _four_maps, ()),
    ("plane_nonconformal", 64, _recorded_and_masked, ()),
    ("plane_uniaxial_compress", 12, _four_maps, ()),
    ("plane_nonconformal", 16, _recorded_and_masked, ()),
    ("elbow", 64, _four_maps, ("--frame", "24", "--param", "map2_angle=90")),
    ("stretched_uv", 48, _four_maps, ()),
]


def _scene(tmp_path, scene: str) -> str:
    """A shipped scene by name, or ``stretched_uv``: the compressed plane with its UV map stretched 4 times along s,
    so that the footprints' aspect reaches 5.7 (up to 10 probes along the major axis, their Gaussian weights)."""
    if scene != "stretched_uv":
        return scene
    return painted_layer(os.path.join(SCENES, "plane_uniaxial_compress.usda"),
                         lambda unit: {"st": unit[:, :2] * (4.0, 1.0)}, tmp_path / "stretched_uv.usda")


def _check_weight(name: str, osl: np.ndarray, glsl: np.ndarray, both: np.ndarray) -> None:
    """A weight's rms difference within 1 % of the OSL weight's rms, and of its sd where it varies."""
    ref, got = osl[..., 0][both], glsl[..., 0][both]
    rms = np.sqrt(np.mean((got - ref) ** 2))
    scale = np.sqrt(np.mean(ref ** 2))
    if ref.std() > 1e-3:
        scale = min(scale, ref.std())
    assert rms <= 0.01 * scale or rms == 0, f"{name}: rms {rms:.3g}, {100 * rms / scale:.3f} % of {scale:.3g}"


@pytest.mark.parametrize("scene, res, params, more", CASES, ids=[f"{c[0]}-{c[1]}" for c in CASES])
def test_glsl_maps_match_osl(tmp_path, maps, scene, res, params, more):
    extra = params(maps) + more
    scene = _scene(tmp_path, scene)
    osl = _bake(tmp_path, "osl", scene, res, extra, "ruga_wrinklemaps", OUTPUTS)
    glsl = _bake(tmp_path, "glsl", scene, res, extra, "ruga_wrinklemaps", OUTPUTS)
    both = _covered(osl, glsl, res)
    assert osl["height"][..., 0][both].std() > 0, "the maps add no height: nothing is compared"
    weights = [osl[f"weight{n}"][..., 0][both] for n in range(1, 5)]
    assert sum(w.mean() > 0.01 for w in weights) >= 2, "fewer than two maps answer"
    _check_spread("height", osl["height"], glsl["height"], both)
    for n in range(1, 5):
        _check_weight(f"weight{n}", osl[f"weight{n}"], glsl[f"weight{n}"], both)
    for o in ("roughness", "slope_covariance"):
        _check_spread(o, osl[o], glsl[o], both, uniform_ok=True)
    ang = _angle(osl["bump_normal"], glsl["bump_normal"])[_interior(both)]
    assert ang.max() <= 0.5, f"bump_normal: {ang.max():.3f} degrees apart"


@pytest.mark.parametrize("what", ["udim", "missing", "missing-unchecked"])
def test_glsl_refuses_maps_it_cannot_bind(tmp_path, maps, what):
    """A UDIM map (its tile there: the OSL backend would read it), a missing map file (refused before anything
    loads) and the same with --no-param-check (refused by the GLSL bake itself): one line, exit 1, nothing
    written."""
    tiles = tmp_path / "tiles"
    tiles.mkdir()
    write_exr(str(tiles / "m.1001.exr"), np.zeros((8, 8, 1), np.float32))
    value = str(tiles / "m.<UDIM>.exr") if what == "udim" else str(tmp_path / "none.exr")
    out = tmp_path / "out"
    out.mkdir()
    extra = ("--no-param-check",) if what == "missing-unchecked" else ()
    proc = ruga("bake", "--backend", "glsl", "--shader", "ruga_wrinklemaps", "plane_uniaxial_compress", "--res", "16",
                *extra, "--param", f"map2_mask={value}" if what == "missing" else f"map2={value}",
                "-o", f"height={out}/h.exr", "-o", f"weight2={out}/w.exr")
    err = proc.stderr.strip().splitlines()
    needle = "binds one texture per map" if what == "udim" else "no such file"
    assert proc.returncode == 1 and len(err) == 1 and needle in err[0], proc.stderr
    assert os.listdir(out) == [], "a refused bake left files behind"


def _bspline(texels: np.ndarray, s: np.ndarray, t: np.ndarray) -> np.ndarray:
    """The uniform cubic B-spline of a periodic (H, W) map at (s, t), t down the image: OpenImageIO's lookup on the
    full-resolution level."""
    h, w = texels.shape
    x, y = s * w - 0.5, t * h - 0.5
    i, j = np.floor(x).astype(int), np.floor(y).astype(int)

    def weights(f: np.ndarray) -> list[np.ndarray]:
        g = 1 - f
        return [g ** 3 / 6, 2 / 3 - 0.5 * f * f * (2 - f), 2 / 3 - 0.5 * g * g * (2 - g), f ** 3 / 6]

    wx, wy = weights(x - i), weights(y - j)
    return sum(wy[b] * wx[a] * texels[(j + b - 1) % h, (i + a - 1) % w] for a in range(4) for b in range(4))


def test_public_node_through_a_camera(tmp_path):
    """ND_ruga_wrinklemaps as a real-time viewer binds it, in a camera render (screen derivatives): map 2's texture
    on its real-time input (map2_image, map2_channels = 1) and nothing on map2 itself, the compressed plane's full
    compression along x giving it weight 1; each pixel's height is the map's B-spline at its st (t = 1 - v, wrapped
    periodically), so the texture's rows, orientation and filter are what OSL reads."""
    n = 16
    c = (np.arange(n) + 0.5) / n
    s, t = np.meshgrid(c, c)
    texels = 0.002 * np.sin(2 * np.pi * s + 0.3) * np.cos(2 * np.pi * t) + 0.001 * np.sin(2 * np.pi * 2 * t)
    np.save(tmp_path / "map.npy", np.repeat(texels[..., None], 3, axis=2).astype(np.float32))
    session = Session(threads=1)
    session.load_stage(read_stage(os.path.join(SCENES, "plane_uniaxial_compress.usda")))
    np.savez(tmp_path / "mesh.npz", **corner_arrays(session))
    setup = {"shader": "ruga_wrinklemaps", "outputs": ["height", "weight2", "st.0", "st.1"],
             "inputs": {"map2_channels": 1}, "textures": {"map2_image": str(tmp_path / "map.npy")}}
    (tmp_path / "setup.json").write_text(json.dumps(setup))
    env = dict(os.environ, PYTHONPATH=os.path.join(REPO, "tools"))
    proc = subprocess.run([sys.executable, os.path.join(DATA, "glsl_camera_probe.py"), library_dir(),
                           str(tmp_path / "mesh.npz"), str(tmp_path / "out.json"), str(tmp_path / "setup.json")],
                          capture_output=True, text=True, env=env, timeout=300)
    assert proc.returncode == 0, proc.stderr
    got = {k: np.asarray(v) for k, v in json.loads((tmp_path / "out.json").read_text()).items()}
    assert len(got["height"]) > 1000 and np.abs(got["weight2"] - 1).max() < 1e-5
    want = _bspline(texels, got["st.0"], 1 - got["st.1"])
    assert np.abs(got["height"] - want).max() <= 1e-3 * np.ptp(texels), np.abs(got["height"] - want).max()
