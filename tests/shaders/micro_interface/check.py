# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""ruga_microstructure's interface and layering."""

from __future__ import annotations

import json
import os
import subprocess

import numpy as np

from rugakit.contract.interface import ShaderInterface
from rugakit.contract.presets import load_presets
from rugakit.site.paths import REPO_ROOT as REPO

RUGA = os.path.join(REPO, "tools", "ruga")
SHADER = "ruga_microstructure"
PLANE = 0.1
SCALE = {"cell_density": 150, "pore_radius": 0.0005, "gabor_frequency": 48}  # as test.toml


def _info():
    proc = subprocess.run([RUGA, "info", "--json", SHADER], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    return {p["name"]: p for p in json.loads(proc.stdout)}


def _img(ctx, key):
    return ctx.images[key][..., 0].astype(np.float64)


def check_defaults_are_the_skin_preset(ctx):
    info = _info()
    skin = load_presets()["skin"][SHADER]
    for name, want in skin.items():
        assert name in info and not info[name]["output"], f"skin preset sets unknown parameter {name}"
        got = info[name]["default"]
        if isinstance(want, str):
            assert got == want, f"{name}: default {got!r}, skin preset {want!r}"
        else:
            np.testing.assert_allclose(np.asarray(got, float), np.asarray(want, float), rtol=1e-6,
                                       err_msg=f"{name}: default differs from the skin preset")
    # and the skin preset sets every parameter that shapes the look, but for those its settings do not read
    # (read_when: a distortion of 0 reads no distortion scale, a euclidean metric no exponent)
    unread = set(ShaderInterface.load(SHADER).unread({n: p["default"] for n, p in info.items() if not p["output"]}))
    assert {"distortion_scale", "exponent"} <= unread, sorted(unread)
    layout = {"Pref", "st", "pref_space", "uv_source", "seed", "noise_space", "uv_scale", "base_height", "base_gradient", "wrinkle_amount",
              "compression_dir", "slope_covariance", "filter_width",
              "stretch", "compression", "stretch_dir",  # the wrinkles' strain, linked in a network
              "height_map", "height_map_scale",  # an asset's baked map, not a look
              "strain_source", "strain_diag", "strain_offdiag"}  # the host's strain, bound per mesh
    missing = {n for n, p in info.items() if not p["output"]} - layout - set(skin) - unread
    assert not missing, f"skin preset leaves out {sorted(missing)}"


def check_presets_within_metadata_ranges(ctx):
    info = _info()
    for preset, body in load_presets().items():
        for name, v in body.get(SHADER, {}).items():
            md = info[name]["metadata"]
            if "options" in md:
                assert v in md["options"].split("|"), f"{preset}.{name} = {v!r} is not one of {md['options']}"
            for x in np.atleast_1d(np.asarray(v, float)) if not isinstance(v, str) else ():
                assert md.get("min", -np.inf) <= x <= md.get("max", np.inf), f"{preset}.{name} = {v} out of range"


def check_unknown_strings_are_rejected(ctx):
    for param, value, valid in (("metric", "taxicab", ('"euclidean"', '"manhattan"', '"chebyshev"', '"minkowski"')),
                                ("noise_space", "object", ('"rest"', '"uv"'))):
        name = f"bad_{param}"
        proc = ctx.bake(name, "plane_rest", ["cells"], res=[16, 16], params=dict(SCALE, **{param: value}),
                        args=["--verbose", "--no-param-check"])  # the shader's own guard, past the CLI's
        log = proc.stdout + proc.stderr
        line = next((ln for ln in log.splitlines() if f'"{value}"' in ln), "")
        assert param in line and all(v in line for v in valid), f"no error naming {param} and its values: {line!r}"
        ctx.bake(f"{name}_ok", "plane_rest", ["cells"], res=[16, 16], params=SCALE)
        # ... and the shader goes on with the default (to rounding: the runtime optimiser folds the two differently)
        d = np.abs(ctx.images[f"{name}.cells"] - ctx.images[f"{name}_ok.cells"]).max()
        assert d < 1e-5, f"{param} = {value!r}: the fallback differs from the default by {d:.3g}"


def check_layering(ctx):
    info = _info()
    A = info["micro_amplitude"]["default"]
    pd = info["pore_depth"]["default"]
    cov = ctx.images["default.coverage"][..., 0] > 0
    assert cov.all()
    h, m, c = _img(ctx, "default.height"), _img(ctx, "default.micro_height"), _img(ctx, "default.cells")
    assert np.abs(h - (0.001 + m)).max() < 1e-9, "height is not base_height + micro_height"
    assert c.min() >= 0 and c.max() <= 1 + 1e-6, "cells (eta) outside [0, 1]"
    # cells may exceed 1 by float32 rounding (1 + 1.2e-7 with the fitted defaults), so micro_height by A times that
    assert m.max() <= A * 1e-6 and m.min() >= -(A + pd) - 1e-9, "micro_height outside [-(A + pore depth), 0]"
    assert c.max() > 0.95 and c.min() < 0.05, "no plateaus or no furrows at the default scale"
    # without pores the layer is exactly A (eta - 1)
    m0, c0 = _img(ctx, "nopores.micro_height"), _img(ctx, "nopores.cells")
    assert np.abs(m0 - A * (c0 - 1)).max() < 1e-9
    # the pores are extra pits, never bumps
    m1 = _img(ctx, "small.micro_height")
    assert np.all(m1 <= m0 + 1e-12) and (m1 < m0 - 1e-7).any(), "pores should only deepen the layer"
    # full wrinkle amount with flattening 0.5 halves the layer
    assert np.abs(_img(ctx, "flattened.micro_height") - 0.5 * m1).max() < 1e-9


def check_direction_and_compression_dir(ctx):
    dy, cy, dx = _img(ctx, "dir_y.cells"), _img(ctx, "comp_y.cells"), _img(ctx, "dir_x.cells")
    assert np.array_equal(dy, cy), "a connected compression_dir should act as the direction"
    assert np.abs(dy - dx).max() > 0.1, "the direction has no effect"
    rest, comp, turned = (_img(ctx, f"{n}.cells") for n in ("cells_dir", "cells_comp_y", "cells_dir_y"))
    assert np.array_equal(rest, comp), "a connected compression_dir turned the cells (they follow Direction only)"
    assert np.abs(rest - turned).max() > 0.1, "Cell Anisotropy does not follow Direction"


def check_uv_space(ctx):
    u, r = _img(ctx, "uv.cells"), _img(ctx, "small.cells")
    assert np.isfinite(u).all() and u.std() > 0.1 and np.abs(u - r).mean() > 0.05


def check_bump_normal_follows_the_slope(ctx):
    """The bump normal against finite differences of the baked height, on a pattern smooth over many pixels
    (2.5 cm cells, wide V furrows, no pores, constant contrast), and unit, outward, everywhere."""
    for name in ("default", "smooth"):
        n = ctx.images[f"{name}.bump_normal"].reshape(-1, 3).astype(np.float64)
        assert np.abs(np.linalg.norm(n, axis=1) - 1).max() < 1e-4 and (n[:, 2] > 0).all(), f"{name}: not unit/outward"
    n = ctx.images["smooth.bump_normal"].reshape(-1, 3).astype(np.float64)
    h = _img(ctx, "smooth.height")
    W = h.shape[0]
    g_row, g_col = np.gradient(h, PLANE / W, PLANE / W)
    dhdx, dhdy = g_col.ravel(), -g_row.ravel()  # row 0 is the top (+y)
    tilt = np.hypot(n[:, 0], n[:, 1]) / n[:, 2]
    fd = np.hypot(dhdx, dhdy)
    r = np.corrcoef(tilt, fd)[0, 1]
    sloped = fd > np.percentile(fd, 20)
    ratio = float(np.median(tilt[sloped] / fd[sloped]))
    rx, ry = np.corrcoef(n[:, 0], -dhdx)[0, 1], np.corrcoef(n[:, 1], -dhdy)[0, 1]
    print(f"  bump normal vs finite differences of height: |slope| r = {r:.3f}, median ratio {ratio:.3f}; "
          f"n_x ~ -dh/dx r = {rx:.3f}, n_y ~ -dh/dy r = {ry:.3f}")
    assert r > 0.9 and rx > 0.9 and ry > 0.9, "bump normal does not follow the height's slope"
    assert abs(ratio - 1) < 0.1, f"bump normal slope off by {ratio:.3f}"
