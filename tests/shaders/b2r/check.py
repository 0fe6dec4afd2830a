# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""The bump-to-roughness proofs. The plane_rest/plane_uniaxial_compress planes are 0.1 m across st in [0, 1]."""

from __future__ import annotations

import os
import subprocess

import numpy as np

from rugakit.io.exr import write_exr
from rugakit.site.paths import REPO_ROOT as REPO

RUGA = os.path.join(REPO, "tools", "ruga")
A, K = 0.0004, 8.0  # sinusoid: 0.4 mm amplitude, 8 cycles across the 0.1 m plane (12.5 mm wavelength)
R0 = 0.3
#: the baked-height check reads the renderer's log (--verbose) and places pixels at Cycles' bake centres
BACKENDS = {"check_microstructure_baked_height": ["cycles"]}


def _moments(ctx, name, height):
    src = os.path.join(ctx.out_dir, f"{name}.exr")
    write_exr(src, height.astype(np.float32)[..., None] if height.ndim == 2 else height)
    tex = os.path.join(ctx.out_dir, f"{name}.tx")
    proc = subprocess.run([RUGA, "b2r", src, "-o", tex], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    return tex


def _sinusoid(n):
    s = (np.arange(n) + 0.5) / n
    return np.tile(A * np.sin(2 * np.pi * K * s)[None, :], (n, 1))


def check_flat_is_exactly_base(ctx):
    r = ctx.images["flat_wrinkles.roughness"]
    assert np.all(r == np.float32(0.45)), "flat (unwrinkled) surface: roughness differs from base_roughness"
    assert np.all(ctx.images["flat_wrinkles.anisotropy"] == 0)
    tex = _moments(ctx, "flat", np.zeros((64, 64)))
    ctx.bake("flat_moments", "plane_rest", ["roughness", "anisotropy", "found"], res=[16, 16],
             params={"moments": tex, "base_roughness": R0})
    assert np.all(ctx.images["flat_moments.found"] == 1)
    assert np.all(ctx.images["flat_moments.roughness"] == np.float32(R0))
    assert np.all(ctx.images["flat_moments.anisotropy"] == 0)


def check_sinusoid_resolved_and_unresolved(ctx):
    tex = _moments(ctx, "sin", _sinusoid(1024))
    # slope on the surface along x: dh/dx = A 2 pi K / 0.1 cos(...); its mean square (2 pi K A / 0.1)^2 / 2
    var = (2 * np.pi * K * A / 0.1) ** 2 / 2
    for name, res in (("resolved", 256), ("unresolved", 4)):
        ctx.bake(name, "plane_rest", ["cov_frame", "mean_slope", "second", "predicted", "roughness", "anisotropy",
                                      "aniso_direction"], res=[res, res],
                 params={"moments": tex, "base_roughness": R0, "amplitude": A, "cycles": K})
        cov = ctx.images[f"{name}.cov_frame"].reshape(-1, 3).astype(np.float64)
        sec = ctx.images[f"{name}.second"].reshape(-1, 3).astype(np.float64)
        pred = ctx.images[f"{name}.predicted"].reshape(-1, 3).astype(np.float64)
        inner = slice(None)
        print(f"  {name} ({res} px): unresolved C_TT mean {cov[inner, 0].mean():.4g}, total E[s_T^2] "
              f"{sec[inner, 0].mean():.4g}, analytic {var:.4g}")
        np.testing.assert_allclose(pred[:, 0], var, rtol=1e-4)  # in-shader formula: (2 pi k A)^2 / 2
        assert np.abs(pred[:, 1:]).max() < 1e-5 * var, "in-shader: slope variance across k must be 0"
        # total slope second moment is conserved whatever the footprint resolves
        assert abs(sec[:, 0].mean() / var - 1) < 0.05, f"{name}: total slope second moment off"
        assert np.abs(sec[:, 2]).max() < 1e-3 * var and np.abs(cov[:, 1]).max() < 1e-3 * var, \
            f"{name}: slopes across k should vanish"
        if name == "resolved":  # resolved: nothing left for roughness, the mean slope carries it
            assert cov[:, 0].mean() < 0.05 * var, "resolved sinusoid left in the covariance"
        else:  # unresolved: it all becomes slope variance along k (x), analytic roughness and anisotropy
            assert abs(cov[:, 0].mean() / var - 1) < 0.1, "unresolved sinusoid not in the covariance"
            a0 = R0 * R0
            au, av = np.sqrt(a0 * a0 + 2 * var), a0
            rough = ctx.images[f"{name}.roughness"].ravel().astype(np.float64)
            aniso = ctx.images[f"{name}.anisotropy"].ravel().astype(np.float64)
            assert abs(np.median(rough) / np.sqrt(np.sqrt(au * av)) - 1) < 0.05, "roughness not analytic"
            assert abs(np.median(aniso) - (1 - av / au)) < 0.03, "anisotropy not analytic"
            d = ctx.images[f"{name}.aniso_direction"].reshape(-1, 3)
            assert np.abs(np.abs(d[:, 0]) - 1).max() < 1e-3, "anisotropy direction should be along k (x)"


def check_baked_and_in_shader_agree(ctx):
    """Wrinkles on the compressed plane: the moments of a fine unfiltered bake, read at 8 px, against
    ruga_wrinkles' own analytic covariance at 8 px (total second moment, and how much is unresolved)."""
    ctx.bake("fine", "plane_uniaxial_compress", ["height"], res=[1024, 1024], params={"filter_width": 0},
             shader="ruga_wrinkles")
    tex = _moments(ctx, "wrinkles", ctx.images["fine.height"])
    ctx.bake("baked8", "plane_uniaxial_compress", ["cov_frame", "second"], res=[8, 8], params={"moments": tex})
    ctx.bake("shader8", "plane_uniaxial_compress", ["slope_covariance", "bump_normal"], res=[8, 8],
             shader="ruga_wrinkles")
    baked_total = ctx.images["baked8.second"].reshape(-1, 3)[:, 0].mean()
    baked_unres = ctx.images["baked8.cov_frame"].reshape(-1, 3)[:, 0].mean()
    shader_unres = ctx.images["shader8.slope_covariance"].reshape(-1, 3)[:, 0].mean()
    print(f"  wrinkles at 8 px: slope variance along T baked {baked_unres:.4g} (total {baked_total:.4g}), "
          f"in-shader {shader_unres:.4g}")
    assert baked_unres > 0.8 * baked_total, "at 8 px the folds should be unresolved in the baked path"
    assert abs(shader_unres / baked_total - 1) < 0.2, \
        f"in-shader and baked slope variance differ by {abs(shader_unres / baked_total - 1):.0%} (tolerance 20%)"


def check_microstructure_layers_roughness(ctx):
    """ruga_microstructure: a flat layer passes the wrinkles' covariance through the same b2r (analytic);
    its own relief turns into roughness only where the footprint cannot resolve it."""
    cov = (0.04, 0.01, 0.02)
    ctx.bake("micro_flat", "plane_rest", ["roughness", "anisotropy"], res=[8, 8], shader="ruga_microstructure",
             params={"micro_amplitude": 0.0, "pore_depth": 0.0, "base_roughness": R0,
                     "slope_covariance": "0.04 0.01 0.02"})
    a0 = R0 * R0
    S = np.array([[a0 * a0 / 2 + cov[0], cov[1]], [cov[1], a0 * a0 / 2 + cov[2]]])
    l2, l1 = np.linalg.eigvalsh(S)
    au, av = np.sqrt(2 * l1), np.sqrt(2 * l2)
    r = ctx.images["micro_flat.roughness"].astype(np.float64)
    a = ctx.images["micro_flat.anisotropy"].astype(np.float64)
    assert np.abs(r - np.sqrt(np.sqrt(au * av))).max() < 1e-4, "layered covariance: roughness not analytic"
    assert np.abs(a - (1 - av / au)).max() < 1e-4, "layered covariance: anisotropy not analytic"
    ctx.bake("micro_flat0", "plane_rest", ["roughness", "anisotropy"], res=[8, 8], shader="ruga_microstructure",
             params={"micro_amplitude": 0.0, "pore_depth": 0.0, "base_roughness": R0})
    assert np.all(ctx.images["micro_flat0.roughness"] == np.float32(R0))
    assert np.all(ctx.images["micro_flat0.anisotropy"] == 0)
    # the skin relief: resolved close up (1 cm patch at 1024 px would be; the 10 cm plane at 16 px is not)
    ctx.bake("micro_far", "plane_rest", ["roughness"], res=[16, 16], shader="ruga_microstructure")
    far = float(ctx.images["micro_far.roughness"].mean())
    print(f"  skin microstructure at 16 px over 10 cm: roughness {far:.3f} (base 0.3)")
    assert far > 0.35, "unresolved pores and furrows did not raise the roughness"


def check_microstructure_baked_height(ctx):
    """ruga_microstructure's Baked Height (a bump-slopes texture, its procedural relief off): the sinusoid's
    height and slope where the pixel resolves it (the bump normal tilts by the analytic slope), its slope
    variance as analytic roughness and anisotropy where it does not; a missing map, or a one-channel one, warns
    and changes nothing."""
    tex = _moments(ctx, "sin_micro", _sinusoid(1024))
    off = {"micro_amplitude": 0.0, "pore_depth": 0.0, "base_roughness": R0}
    var = (2 * np.pi * K * A / 0.1) ** 2 / 2
    ctx.bake("map_resolved", "plane_rest", ["height", "micro_height", "bump_normal", "roughness"], res=[128, 128],
             shader="ruga_microstructure", params=dict(off, height_map=tex, height_map_scale=2.0))
    s = (np.arange(128) + 0.5) / 128
    want_h = 2.0 * A * np.sin(2 * np.pi * K * s)[None, :]
    h = ctx.images["map_resolved.height"][..., 0].astype(np.float64)
    assert np.abs(ctx.images["map_resolved.micro_height"][..., 0] - h).max() == 0, "micro_height is not the height"
    # texture() filters over the pixel (1/128 of st): the box average of a sinusoid keeps sinc(K/128) = 0.9968
    assert np.abs(h - want_h).max() < 0.02 * 2 * A, f"baked height off by {np.abs(h - want_h).max():.3g}"
    slope = 2.0 * A * 2 * np.pi * K / 0.1 * np.cos(2 * np.pi * K * s)[None, :]  # dh/dx on the 0.1 m plane
    n = ctx.images["map_resolved.bump_normal"].astype(np.float64)
    tilt = -n[..., 0] / n[..., 2]  # a height field's normal is (-h_x, -h_y, 1) up to length
    # maketx --bumpslopes differentiates one-sidedly at the map's border: the edge columns are off by 7 %
    tilt, slope = tilt[:, 1:-1], slope[:, 1:-1]
    assert np.abs(tilt - slope).max() < 0.02 * np.abs(slope).max(), \
        f"bump slope off by {np.abs(tilt - slope).max():.3g} of {np.abs(slope).max():.3g}"
    ctx.bake("map_unresolved", "plane_rest", ["roughness", "anisotropy", "aniso_direction"], res=[4, 4],
             shader="ruga_microstructure", params=dict(off, height_map=tex, height_map_scale=2.0))
    a0 = R0 * R0
    au, av = np.sqrt(a0 * a0 + 2 * 4 * var), a0  # scale 2: four times the slope variance
    rough = ctx.images["map_unresolved.roughness"].ravel().astype(np.float64)
    aniso = ctx.images["map_unresolved.anisotropy"].ravel().astype(np.float64)
    assert abs(np.median(rough) / np.sqrt(np.sqrt(au * av)) - 1) < 0.05, "baked height: roughness not analytic"
    assert abs(np.median(aniso) - (1 - av / au)) < 0.03, "baked height: anisotropy not analytic"
    d = ctx.images["map_unresolved.aniso_direction"].reshape(-1, 3)
    assert np.abs(np.abs(d[:, 0]) - 1).max() < 1e-3, "anisotropy direction should be along k (x)"
    # a map that cannot be read: one warning, the same outputs as none
    missing = os.path.join(ctx.out_dir, "no_such_map.tx")
    refused = ctx.bake("map_refused", "plane_rest", ["height"], res=[8, 8], shader="ruga_microstructure",
                       params=dict(off, height_map=missing), expect_fail=True)  # the CLI's own check first
    assert refused.returncode == 1 and "no such file" in refused.stderr, refused.stderr
    proc = ctx.bake("map_missing", "plane_rest", ["height", "roughness"], res=[8, 8], shader="ruga_microstructure",
                    params=dict(off, height_map=missing), args=["--verbose", "--no-param-check"])
    assert f'height_map "{missing}" cannot be read' in proc.stdout + proc.stderr, "no warning for a missing map"
    # a plain one-channel height (the map's own source) is not a bump-slopes texture: the same warning, no effect
    plain = os.path.join(ctx.out_dir, "sin_micro.exr")
    proc = ctx.bake("map_plain", "plane_rest", ["height", "roughness"], res=[8, 8], shader="ruga_microstructure",
                    params=dict(off, height_map=plain), args=["--verbose"])
    assert f'height_map "{plain}" cannot be read' in proc.stdout + proc.stderr, "no warning for a one-channel map"
    ctx.bake("map_none", "plane_rest", ["height", "roughness"], res=[8, 8], shader="ruga_microstructure", params=off)
    for o in ("height", "roughness"):
        assert np.array_equal(ctx.images[f"map_missing.{o}"], ctx.images[f"map_none.{o}"]), f"missing map changed {o}"
        assert np.array_equal(ctx.images[f"map_plain.{o}"], ctx.images[f"map_none.{o}"]), f"one-channel map changed {o}"
