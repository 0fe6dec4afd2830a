# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""ruga_microstructure's baked height (height_map, a bump-slopes map made by ``ruga b2r``) through ``ruga bake
--backend glsl`` against the OSL bake of the same command, on the compressed plane: magnified (a pixel's footprint
within a map texel) and minified (spanning several: the MIP levels, and the slopes the pixel averages out becoming
roughness). Over the pixels both backends cover:

- height and roughness: rms difference within 1 % of the OSL output's standard deviation;
- bump_normal: within 0.5 degree, off the charts' edge pixels;
- and the map matters: the OSL bake without it differs from the GLSL bake with it by more than 20 times those bars
  (height and bump_normal magnified, roughness minified), so a GLSL path that dropped the map would fail.

And what the GLSL path refuses for it: a missing file, a UDIM name and a map of fewer than six channels; one line,
a non-zero exit, nothing written. Skipped, saying why, where no OpenGL can be had.
"""

from __future__ import annotations

import os

import numpy as np
import pytest

from clihelp import ruga
from rugakit.io.exr import write_exr
from test_glsl_bake import GL_MISSING, _angle, _bake, _check_spread, _covered, _interior

pytestmark = pytest.mark.skipif(GL_MISSING is not None, reason=f"no GLSL path here: {GL_MISSING}")
OUTPUTS = ("height", "bump_normal", "roughness")
#: texels per side of the height map: at 48 px a pixel spans 2/3 of a texel, at 12 px 2.7 texels
TEXELS = 32
SCENE = "plane_uniaxial_compress"


@pytest.fixture(scope="module")
def maps(tmp_path_factory) -> dict[str, str]:
    """A smooth periodic height (scene units) and its bump-slopes map: paths by kind."""
    d = tmp_path_factory.mktemp("maps")
    c = (np.arange(TEXELS) + 0.5) / TEXELS
    s, t = np.meshgrid(c, c)
    height = 0.002 * np.sin(2 * np.pi * 3 * t + 1.0) * (1 + 0.3 * np.cos(2 * np.pi * s)) \
        + 0.0008 * np.sin(2 * np.pi * (5 * s + 2 * t))
    paths = {"height": str(d / "height.exr"), "slopes": str(d / "slopes.tx")}
    write_exr(paths["height"], height[..., None].astype(np.float32))
    proc = ruga("b2r", paths["height"], "-o", paths["slopes"])
    assert proc.returncode == 0, proc.stderr
    return paths


@pytest.mark.parametrize("res", [48, 12], ids=["magnified", "minified"])
def test_glsl_baked_height_matches_osl(tmp_path, maps, res):
    extra = ("--param", f"height_map={maps['slopes']}", "--param", "height_map_scale=1.5")
    osl = _bake(tmp_path, "osl", SCENE, res, extra, "ruga_microstructure", OUTPUTS)
    glsl = _bake(tmp_path, "glsl", SCENE, res, extra, "ruga_microstructure", OUTPUTS)
    both = _covered(osl, glsl, res)
    for o in ("height", "roughness"):
        _check_spread(o, osl[o], glsl[o], both)
    inner = _interior(both)
    ang = _angle(osl["bump_normal"], glsl["bump_normal"])[inner]
    assert ang.max() <= 0.5, f"bump_normal: {ang.max():.3f} degrees apart"

    # without the map (an OSL bake): the GLSL bake with it is far from that
    (tmp_path / "none").mkdir()
    plain = _bake(tmp_path / "none", "osl", SCENE, res, (), "ruga_microstructure", OUTPUTS)
    if res > TEXELS:  # magnified: the map's relief and its bump
        sd = osl["height"][..., 0][both].std()
        rms = np.sqrt(np.mean((glsl["height"] - plain["height"])[..., 0][both] ** 2))
        assert rms > 0.2 * sd, f"the map changes the height by {100 * rms / sd:.2f} % of its sd only"
        turned = _angle(glsl["bump_normal"], plain["bump_normal"])[inner]
        assert np.median(turned) > 10 * 0.5, f"the map turns the bump normal by {np.median(turned):.3f} degrees"
    else:  # minified: the slopes the pixel averages out, as roughness
        sd = osl["roughness"][..., 0][both].std()
        rms = np.sqrt(np.mean((glsl["roughness"] - plain["roughness"])[..., 0][both] ** 2))
        assert rms > 0.2 * sd, f"the map changes the roughness by {100 * rms / sd:.2f} % of its sd only"


@pytest.mark.parametrize("what", ["missing", "missing-unchecked", "udim", "one-channel"])
def test_glsl_refuses_a_baked_height_it_cannot_bind(tmp_path, maps, what):
    """A missing file (refused by the CLI's check before anything loads, and with --no-param-check by the GLSL bake
    itself), a UDIM name and a one-channel map: one line, exit 1, nothing written."""
    tiles = tmp_path / "tiles"
    tiles.mkdir()
    write_exr(str(tiles / "m.1001.exr"), np.zeros((8, 8, 6), np.float32))
    value, needle = {"missing": (str(tmp_path / "none.exr"), "no such file"),
                     "missing-unchecked": (str(tmp_path / "none.exr"), "no such file"),
                     "udim": (str(tiles / "m.<UDIM>.exr"), "binds one texture per map"),
                     "one-channel": (maps["height"], "as a bump-slopes map (6 channels")}[what]
    out = tmp_path / "out"
    out.mkdir()
    proc = ruga("bake", "--backend", "glsl", "--shader", "ruga_microstructure", SCENE, "--res", "16",
                *(() if what == "missing" else ("--no-param-check",)), "--param", f"height_map={value}",
                "-o", f"height={out}/h.exr")
    err = proc.stderr.strip().splitlines()
    assert proc.returncode == 1 and len(err) == 1 and needle in err[0], proc.stderr
    assert os.listdir(out) == [], "a refused bake left files behind"
