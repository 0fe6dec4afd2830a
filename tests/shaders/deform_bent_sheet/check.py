# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""The bent sheet (testshade): a curved rest pose, so dPref/ds turns across the grid while the strain is constant.

Closed form: rolling is an isometry, so the principal stretches are those of the unrolling map, (1.1, 0.8):
eps_s = 0.1, eps_c = 1/0.8 - 1 = 0.25, area ratio 0.88; the compression direction is the arc's tangent
(cos a, 0, sin a) at the pixel's rest angle a = x / R, the stretch direction the cylinder's axis (0, 1, 0).
Tolerances as deform_planes: 1e-3 in strain, 1 degree in direction.
"""

from __future__ import annotations

import numpy as np

from rugakit.render.testshade import BENT_F, BENT_RADIUS, grid_strains, sample_points

STRAIN_TOL = 1e-3
ANGLE_TOL = 1.0


def _angle(a, b):
    a = a / np.linalg.norm(a, axis=-1, keepdims=True)
    b = b / np.linalg.norm(b, axis=-1, keepdims=True)
    return np.degrees(np.arccos(np.clip(np.abs((a * b).sum(-1)), 0, 1)))


def check_closed_form(ctx):
    s1, s2 = BENT_F[1], BENT_F[0]
    for name in ("bent", "bent.paper"):  # the UV map is conformal, so the paper's model is exact too
        es = ctx.images[f"{name}.stretch"][..., 0]
        ec = ctx.images[f"{name}.compression"][..., 0]
        assert np.abs(es - (s1 - 1)).max() < STRAIN_TOL, f"{name}: eps_s off by {np.abs(es - (s1 - 1)).max():.2g}"
        assert np.abs(ec - (1 / s2 - 1)).max() < STRAIN_TOL, f"{name}: eps_c off by {np.abs(ec - (1 / s2 - 1)).max():.2g}"
        ar = ctx.images[f"{name}.area_ratio"][..., 0]
        assert np.abs(ar - s1 * s2).max() < 1e-4, f"{name}: area ratio off by {np.abs(ar - s1 * s2).max():.2g}"
        h, w = es.shape
        rest = sample_points("bent_sheet", [w, h])["Pref"]
        a = np.arctan2(rest[..., 0], BENT_RADIUS - rest[..., 2])  # the rest angle of each pixel
        assert np.ptp(a) > 2.0, "the sheet should turn by more than 2 rad across the grid"
        arc = np.stack([np.cos(a), np.zeros_like(a), np.sin(a)], -1)
        err = _angle(ctx.images[f"{name}.compression_dir"].astype(np.float64), arc).max()
        assert err < ANGLE_TOL, f"{name}: compression direction off the arc by {err:.3g} degrees"
        err = _angle(ctx.images[f"{name}.stretch_dir"].astype(np.float64), np.array([0.0, 1.0, 0.0])).max()
        assert err < ANGLE_TOL, f"{name}: stretch direction off the axis by {err:.3g} degrees"
    t = ctx.images["bent.tension"]
    np.testing.assert_allclose(t[..., 0], ctx.images["bent.stretch"][..., 0], atol=1e-7)
    np.testing.assert_allclose(t[..., 1], ctx.images["bent.compression"][..., 0], atol=1e-7)


def check_matches_numpy_reference(ctx):
    for name, model in (("bent", "intrinsic"), ("bent.paper", "paper")):
        h, w = ctx.images[f"{name}.stretch"].shape[:2]
        ref = grid_strains("bent_sheet", [w, h], model)
        for out in ("stretch", "compression", "area_ratio"):
            err = np.abs(ctx.images[f"{name}.{out}"][..., 0] - ref[out]).max()
            assert err < STRAIN_TOL, f"{name}: {out} differs from NumPy by {err:.2g}"
        for out in ("stretch_dir", "compression_dir"):
            err = _angle(ctx.images[f"{name}.{out}"].astype(np.float64), ref[out]).max()
            assert err < ANGLE_TOL, f"{name}: {out} off NumPy by {err:.3g} degrees"
