# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""``ruga analyze``: the stages recover known spacing, frequency and orientation, and the suggested
cell_density comes back from bakes of ruga_microstructure at known densities."""

from __future__ import annotations

import json
import math
import os

import numpy as np
import pytest
from PIL import Image

from clihelp import ruga
from rugakit.evaluate import analyze
from rugakit.evaluate.texstats import Prep
from test_iqa import SKIN, one_line_error, tool

TEXEL = 0.1e-3


def test_lattice_spacing_and_density():
    """Bumps on a jittered hexagonal lattice, 16 px apart: Delaunay spacing 16 px, density 2/(sqrt(3) s^2)."""
    n, s = 512, 16.0
    rng = np.random.default_rng(0)
    rows = np.arange(-1, n / (s * math.sqrt(3) / 2) + 1)
    pts = np.array([((i + 0.5 * (j % 2)) * s, j * s * math.sqrt(3) / 2) for j in rows for i in range(-1, int(n / s) + 2)])
    pts += rng.normal(scale=0.5, size=pts.shape)
    y, x = np.mgrid[0:n, 0:n].astype(np.float64)
    img = np.zeros((n, n))
    for px, py in pts:
        x0, y0 = int(px) - 12, int(py) - 12
        sl = (slice(max(y0, 0), max(min(y0 + 25, n), 0)), slice(max(x0, 0), max(min(x0 + 25, n), 0)))
        img[sl] += np.exp(-((x[sl] - px) ** 2 + (y[sl] - py) ** 2) / (2 * 3.0 ** 2))
    res = analyze.analyse(img, TEXEL, Prep())
    main = res["levels"][1]
    assert main["spacing_median_mm"] == pytest.approx(s * TEXEL * 1e3, rel=0.08)
    expected = 2 / (math.sqrt(3) * (s * TEXEL * 1e3) ** 2)  # features per mm^2 of a hexagonal lattice
    assert main["density_per_mm2"] == pytest.approx(expected, rel=0.15)
    assert main["nn_cv"] < 0.15  # a lattice: regular spacing
    assert res["cells_resolved"]


@pytest.mark.parametrize("angle", [0.0, 30.0, 90.0, 135.0])
def test_gabor_bank_frequency_and_orientation(angle):
    """A grating of 24 px wavelength at a known angle (image axes, y down), plus noise."""
    n, lam = 384, 24.0
    y, x = np.mgrid[0:n, 0:n].astype(np.float64)
    a = math.radians(angle)
    img = np.sin(2 * np.pi * (x * math.cos(a) + y * math.sin(a)) / lam)
    img += 0.5 * np.random.default_rng(1).normal(size=img.shape)
    res = analyze.analyse(img, TEXEL, Prep(), min_area=2)
    g = res["gabor"]
    assert g["dominant_wavelength_mm"] == pytest.approx(lam * TEXEL * 1e3, rel=0.1)
    assert abs((g["dominant_orientation_deg"] - angle + 90) % 180 - 90) <= 7.5
    assert g["anisotropy"] > 0.8
    sug = res["suggested"]["ruga_microstructure"]
    assert sug["gabor_frequency"] == pytest.approx(1.0 / (lam * TEXEL), rel=0.1)
    # the frequency direction on the bake plane: x to the right, y up (rows run down)
    d = np.array(sug["direction"][:2])
    assert abs(abs(float(d @ [math.cos(a), -math.sin(a)])) - 1.0) < 0.02, (d, angle)


@pytest.mark.parametrize("density", [100.0, 160.0])
def test_cell_density_from_bakes(tmp_path, density):
    """ruga_microstructure with one cell octave (no contrast bands, no pores) baked on plane_rest (0.1 m,
    512 px: 0.195 mm texel): the suggested cell_density is the baked one within 15%. The cell shape is the one
    analyze's factor was calibrated on (the hand-tuned skin shape before the first fit: jitter 1, sigma_t 0.05,
    distortion 0.25 at 0.5, furrow_profile 1, the difference measure, isotropic cells); the fitted skin shape
    splits cells into about 30% more plateaus."""
    exr = tmp_path / "micro.exr"
    proc = ruga("bake", "plane_rest", "--shader", "ruga_microstructure", "--preset", "skin", "--res", "512",
                "--param", "cell_octaves=1", "--param", "tau_s=0", "--param", "pore_depth=0",
                "--param", f"cell_density={density}", "--param", "jitter=1", "--param", "sigma_t=0.05",
                "--param", "distortion=0.25", "--param", "distortion_scale=0.5", "--param", "furrow_profile=1",
                "--param", "furrow_measure=difference", "--param", "cell_anisotropy=1",
                "-o", f"micro_height={exr}")
    assert proc.returncode == 0, proc.stderr
    out = tmp_path / "suggested.json"
    proc = tool("analyze", str(exr), "--texel-size", repr(0.1 / 512), "-o", str(out))
    assert proc.returncode == 0, proc.stderr
    entry = json.loads(out.read_text())
    assert entry["ruga_microstructure"]["cell_density"] == pytest.approx(density, rel=0.15), proc.stdout


def test_cli_on_the_skin_exemplar(tmp_path):
    js, fig, preset = tmp_path / "a.json", tmp_path / "a.png", tmp_path / "p.json"
    proc = tool("analyze", SKIN, "--json", str(js), "--figure", str(fig), "-o", str(preset))
    assert proc.returncode == 0, proc.stderr
    print(proc.stdout)
    res = json.loads(js.read_text())
    assert [lv["level"] for lv in res["levels"]] == list(analyze.DEFAULT_LEVELS)
    assert all(lv["features"] > 100 for lv in res["levels"])
    # the forehead's fine lines run across the image: the dominant frequency points up/down the image
    assert abs(res["gabor"]["dominant_orientation_deg"] - 90.0) <= 15.0
    entry = json.loads(preset.read_text())
    assert set(entry) == {"description", "ruga_microstructure"}
    sug = entry["ruga_microstructure"]
    assert set(sug) == {"cell_density", "gabor_frequency", "direction"}
    info = ruga("info", "--json", "ruga_microstructure")
    params = {p["name"]: p for p in json.loads(info.stdout) if not p["output"]}
    for k, v in sug.items():
        md = params[k]["metadata"]
        for comp in (v if isinstance(v, list) else [v]):
            assert md["min"] <= comp <= md["max"], (k, v)
    img = Image.open(fig)
    assert img.format == "PNG" and img.size[0] >= 1000
    assert "suggested ruga_microstructure parameters" in proc.stdout


def test_analyze_errors(tmp_path):
    proc = tool("analyze", str(tmp_path / "none.exr"))
    one_line_error(proc, "analyze", "none.exr", "no such file")
    bad = tmp_path / "bad.png"
    bad.write_bytes(b"\x89PNG\r\n\x1a\n" + b"\0" * 64)
    proc = tool("analyze", str(bad))
    one_line_error(proc, "analyze", "bad.png")
    proc = tool("analyze", SKIN, "--levels", "a,b")
    one_line_error(proc, "analyze", "--levels")
    proc = tool("analyze", SKIN, "--block", "8")
    one_line_error(proc, "analyze", "--block")
    assert sorted(os.listdir(tmp_path)) == ["bad.png"]
