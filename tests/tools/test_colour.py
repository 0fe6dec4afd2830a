# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""Colour: every EXR names its colour space (Color Interop Forum ``colorInteropID``, OpenEXR ``chromaticities``
for linear Rec.709; ``data`` for bakes), and a beauty render's PNG goes through the OpenColorIO config, display
and view chosen (``--ocio``, ``$OCIO``, Blender's) — checked against a NumPy reference of the view's transform."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from clihelp import DATA, REPO, RUGA, SCENES, ruga

sys.path.insert(0, os.path.join(REPO, "tools"))
from rugakit.site.bpyenv import ensure_bpy_site  # noqa: E402
from rugakit.io.exr import read_exr  # noqa: E402

STUDIO = os.path.join(DATA, "studio.ocio")  # one ACES-named view: a 1/2.2 power; and Raw; scene_linear ACEScg
BEAUTY = ["render", "elbow", "--beauty", "--camera", "inside", "--res", "48", "--spp", "4", "--no-denoise"]


def _attrs(path) -> dict:
    ensure_bpy_site()
    import OpenImageIO as oiio

    inp = oiio.ImageInput.open(str(path))
    spec = inp.spec()
    inp.close()
    return {a.name: a.value for a in spec.extra_attribs}


def _beauty(tmp_path, *args, env=None):
    out = tmp_path / "b.png"
    if env:
        proc = subprocess.run([RUGA, *BEAUTY, *args, "-o", str(out)], capture_output=True, text=True,
                              env=dict(os.environ, **env))
    else:
        proc = ruga(*BEAUTY, *args, "-o", str(out))
    assert proc.returncode == 0, proc.stderr
    png = np.asarray(Image.open(out).convert("RGB"), dtype=np.float64) / 255.0
    return png, read_exr(str(out.with_suffix(".exr"))).astype(np.float64), _attrs(out.with_suffix(".exr")), proc


def test_default_beauty_is_tagged_linear_rec709_and_reports_agx(tmp_path):
    _, _, attrs, proc = _beauty(tmp_path)
    assert attrs["colorInteropID"] == "lin_rec709_scene"
    np.testing.assert_allclose(attrs["chromaticities"], [0.64, 0.33, 0.30, 0.60, 0.15, 0.06, 0.3127, 0.3290], atol=1e-6)
    assert "(Blender's), display sRGB, view AgX" in proc.stderr


def test_data_outputs_are_tagged_data(tmp_path):
    out = tmp_path / "h.exr"
    proc = ruga("bake", os.path.join(SCENES, "plane_uniaxial_compress.usda"), "--shader", "ruga_wrinkles",
                "--res", "8", "-o", f"height={out}")
    assert proc.returncode == 0, proc.stderr
    assert _attrs(out)["colorInteropID"] == "data" and "chromaticities" not in _attrs(out)
    proc = ruga("render", "elbow", "--output", "tension", "--res", "8", "-o", str(tmp_path / "t.exr"))
    assert proc.returncode == 0 and _attrs(tmp_path / "t.exr")["colorInteropID"] == "data"


@pytest.mark.parametrize("how", ["--ocio", "$OCIO"])
def test_a_studio_config_is_honoured(tmp_path, how):
    """With no AgX the default view is the config's ACES one; its PNG is the linear EXR through that view's
    transform (x^(1/2.2), clipped, 8 bits with Blender's dither)."""
    args, env = (["--ocio", STUDIO], None) if how == "--ocio" else ([], {"OCIO": STUDIO})
    png, exr, attrs, proc = _beauty(tmp_path, *args, env=env)
    assert f"config {STUDIO} ({how}), display sRGB - Display, view ACES 1.0 - SDR Video" in proc.stderr
    ref = np.clip(np.maximum(exr, 0.0), 0, None) ** (1 / 2.2)
    err = np.abs(png - np.clip(ref, 0, 1))
    assert err.max() < 0.01 and err.mean() < 0.003, (err.max(), err.mean())
    assert attrs["colorInteropID"] == "lin_ap1_scene" and "chromaticities" not in attrs


def test_the_view_is_selectable(tmp_path):
    png, exr, _, proc = _beauty(tmp_path, "--ocio", STUDIO, "--view", "Raw")
    assert "view Raw" in proc.stderr
    assert np.abs(png - np.clip(exr, 0, 1)).max() < 0.01


@pytest.mark.parametrize("args, needle", [
    (["--view", "Filmic Blue"], "--view Filmic Blue: display sRGB of"),
    (["--ocio", STUDIO, "--view", "AgX"], "(views: ACES 1.0 - SDR Video, Raw)"),
    (["--display", "Cinema"], "--display Cinema: "),
    (["--ocio", "/no/such.ocio"], "--ocio /no/such.ocio: no such OpenColorIO config"),
    (["--ocio", os.path.join(DATA, "probe.osl")], "not a valid OpenColorIO config"),
])
def test_bad_colour_options(tmp_path, args, needle):
    out = tmp_path / "b.png"
    proc = ruga(*BEAUTY, *args, "-o", str(out))
    err = proc.stderr.strip().splitlines()
    assert proc.returncode == 1 and len(err) == 1 and needle in err[0], proc.stderr
    assert os.listdir(tmp_path) == []


def test_bake_png_previews_on_request(tmp_path):
    """--png writes a preview beside each EXR: signed data centred on grey at 0.5/max|value|, sRGB-encoded
    (recomputed here in NumPy); the EXR is unchanged data."""
    h = tmp_path / "h.exr"
    proc = ruga("bake", os.path.join(SCENES, "plane_uniaxial_compress.usda"), "--shader", "ruga_wrinkles",
                "--res", "32", "--png", "-o", f"height={h}")
    assert proc.returncode == 0, proc.stderr
    data = read_exr(str(h))[..., 0].astype(np.float64)
    assert data.min() < 0 < data.max()
    x = np.clip(0.5 + 0.5 * data / np.abs(data).max(), 0, 1)
    srgb = np.where(x <= 0.0031308, 12.92 * x, 1.055 * x ** (1 / 2.4) - 0.055)
    png = np.asarray(Image.open(tmp_path / "h.png").convert("RGB"), dtype=np.float64) / 255.0
    assert np.abs(png - srgb[..., None]).max() <= 1 / 255 + 1e-9
    assert _attrs(h)["colorInteropID"] == "data"
