# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""ruga_wrinkles' analysis outputs on the affine planes against closed-form strains and the NumPy reference.

Tolerances: strains within 1e-3 absolute, directions within 1 degree, rigid motion |eps| < 1e-4.
Directions are compared where the principal stretches differ (sigma1 - sigma2 > 1e-3); where they are
equal every direction is principal and the output only has to be a unit tangent.
"""

from __future__ import annotations

import os

import numpy as np

from rugakit.reference import strain as R
from rugakit.reference.motions import plane_analytic
from rugakit.io.usdmesh import read_stage
from rugakit.site.paths import REPO_ROOT as REPO

SCENES = ["plane_rest", "plane_uniaxial_stretch", "plane_uniaxial_compress", "plane_biaxial", "plane_pure_shear",
          "plane_simple_shear", "plane_rigid", "plane_nonconformal"]
STRAIN_TOL = 1e-3
ANGLE_TOL = 1.0
# The mesh reference rasterises the scenes' triangles (Cycles); testshade's grids have their own NumPy twin.
BACKENDS = {"check_matches_numpy_reference": ("cycles",), "check_grid_matches_numpy_reference": ("testshade",)}
VARIANTS = (("", "intrinsic", "cauchy_green"), (".paper", "paper", "cauchy_green"),
            (".paper_ea", "paper", "euler_almansi"), (".ea", "intrinsic", "euler_almansi"))


def _px(ctx, name, out):
    img = ctx.images[f"{name}.{out}"]
    cov = ctx.images[f"{name}.coverage"][..., 0] > 0
    return img[cov].astype(np.float64)


def _angle(a, b):
    """Angle in degrees between unit directions, ignoring sign (a principal direction has none)."""
    a = a / np.linalg.norm(a, axis=-1, keepdims=True)
    b = b / np.linalg.norm(b, axis=-1, keepdims=True)
    return np.degrees(np.arccos(np.clip(np.abs((a * b).sum(-1)), 0, 1)))


def _rest_frame_dir(scene, d2):
    """The analytic XY direction of plane_analytic expressed in the rest pose (the planes' rest is the XY plane)."""
    return np.array([d2[0], d2[1], 0.0])


def check_closed_form(ctx):
    for scene in SCENES:
        a = plane_analytic(scene)
        for variant in (scene, f"{scene}.ea") if f"{scene}.ea.coverage" in ctx.images else (scene,):
            cov = ctx.images[f"{variant}.coverage"][..., 0] > 0
            assert cov.all(), f"{variant}: plane not fully covered"
            es, ec = _px(ctx, variant, "stretch")[:, 0], _px(ctx, variant, "compression")[:, 0]
            tol = 1e-4 if scene in ("plane_rest", "plane_rigid") else STRAIN_TOL
            assert np.abs(es - (a["sigma1"] - 1)).max() < tol, f"{variant}: eps_s off by {np.abs(es - (a['sigma1'] - 1)).max():.2g}"
            assert np.abs(ec - (1 / a["sigma2"] - 1)).max() < tol, f"{variant}: eps_c off by {np.abs(ec - (1 / a['sigma2'] - 1)).max():.2g}"
            ar = _px(ctx, variant, "area_ratio")[:, 0]
            assert np.abs(ar - a["sigma1"] * a["sigma2"]).max() < 1e-4, f"{variant}: area ratio"
            t = _px(ctx, variant, "tension")
            np.testing.assert_allclose(t[:, 0], es, atol=1e-7)
            np.testing.assert_allclose(t[:, 1], ec, atol=1e-7)
            assert np.all(t[:, 2] == 0)
            sd, cd = _px(ctx, variant, "stretch_dir"), _px(ctx, variant, "compression_dir")
            for d in (sd, cd):
                assert np.abs(np.linalg.norm(d, axis=1) - 1).max() < 1e-5, f"{variant}: direction not unit"
                assert np.abs(d[:, 2]).max() < 1e-5, f"{variant}: direction leaves the rest (XY) plane"
            assert np.abs((sd * cd).sum(1)).max() < 1e-5, f"{variant}: directions not orthogonal"
            if a["stretch_dir"] is not None:
                for got, key in ((sd, "stretch_dir"), (cd, "compression_dir")):
                    err = _angle(got, _rest_frame_dir(scene, a[key])).max()
                    assert err < ANGLE_TOL, f"{variant}: {key} off by {err:.3g} degrees"


def check_matches_numpy_reference(ctx):
    """Every pixel against the exact strain of the mesh's piecewise-linear map (reference.triangle_strains)."""
    for scene in SCENES:
        mesh = read_stage(os.path.join(REPO, "scenes", scene + ".usda")).meshes[0]
        for variant, model, measure in ((scene, "intrinsic", "cauchy_green"), (f"{scene}.paper", "paper", "cauchy_green"),
                                        (f"{scene}.paper_ea", "paper", "euler_almansi"), (f"{scene}.ea", "intrinsic", "euler_almansi")):
            if f"{variant}.coverage" not in ctx.images:
                continue
            ref, tri_st = R.triangle_strains(mesh, model, measure)
            h, w = ctx.images[f"{variant}.coverage"].shape[:2]
            idx, _ = R.rasterize_uv(tri_st, w, h)
            cov = ctx.images[f"{variant}.coverage"][..., 0] > 0
            assert np.array_equal(cov, idx >= 0), f"{variant}: coverage differs from the UV rasterisation"
            k = idx[cov]
            for out, key in (("stretch", "stretch"), ("compression", "compression"), ("area_ratio", "area_ratio")):
                err = np.abs(_px(ctx, variant, out)[:, 0] - ref[key][k]).max()
                assert err < STRAIN_TOL, f"{variant} ({model}/{measure}): {out} differs from NumPy by {err:.2g}"
            distinct = (ref["lam1"][k] - ref["lam2"][k]) > 1e-3
            for out in ("stretch_dir", "compression_dir"):
                if distinct.any():
                    err = _angle(_px(ctx, variant, out)[distinct], ref[out][k][distinct]).max()
                    assert err < ANGLE_TOL, f"{variant} ({model}/{measure}): {out} off by {err:.3g} degrees"


def check_grid_matches_numpy_reference(ctx):
    """testshade: every pixel against the exact strain of the grid's maps (rugakit.render.testshade.grid_strains:
    NumPy Jacobians of the layer's rest pose and UV map and of testshade's P, eigensolved by rugakit.reference.strain)."""
    from rugakit.render.testshade import grid_strains

    for scene in SCENES:
        for suffix, model, measure in VARIANTS:
            variant = scene + suffix
            if f"{variant}.coverage" not in ctx.images:
                continue
            h, w = ctx.images[f"{variant}.coverage"].shape[:2]
            ref = grid_strains(scene, [w, h], model, measure)
            assert ref["valid"].all(), f"{variant}: degenerate reference"
            for out in ("stretch", "compression", "area_ratio"):
                err = np.abs(ctx.images[f"{variant}.{out}"][..., 0] - ref[out]).max()
                assert err < STRAIN_TOL, f"{variant} ({model}/{measure}): {out} differs from NumPy by {err:.2g}"
            distinct = (ref["lam1"] - ref["lam2"]) > 1e-3
            for out in ("stretch_dir", "compression_dir"):
                if distinct.any():
                    err = _angle(ctx.images[f"{variant}.{out}"][distinct].astype(np.float64), ref[out][distinct]).max()
                    assert err < ANGLE_TOL, f"{variant} ({model}/{measure}): {out} off by {err:.3g} degrees"


def check_paper_model_differs_on_nonconformal_uvs(ctx):
    """Where the UV map is not conformal, only the intrinsic model is exact (documented in strain.h)."""
    a = plane_analytic("plane_nonconformal")
    es = _px(ctx, "plane_nonconformal.paper", "stretch")[:, 0]
    ec = _px(ctx, "plane_nonconformal.paper", "compression")[:, 0]
    dev = max(np.abs(es - (a["sigma1"] - 1)).max(), np.abs(ec - (1 / a["sigma2"] - 1)).max())
    assert dev > 0.01, f"paper model unexpectedly exact on a 2:1 UV layout (deviation {dev:.3g})"
    # ...and both models agree on conformal UVs, including a rotation of the principal axes off the UV axes
    for scene in ("plane_pure_shear", "plane_rigid"):
        for out in ("stretch", "compression"):
            d = np.abs(_px(ctx, f"{scene}.paper", out) - _px(ctx, scene, out)).max()
            assert d < STRAIN_TOL, f"{scene}: paper and intrinsic differ by {d:.2g} on a conformal layout"


def check_measures_agree(ctx):
    """Cauchy-Green (Eq. 3) and Euler-Almansi (Eq. 4) give the same strains and directions."""
    for base, other in (("plane_pure_shear", "plane_pure_shear.ea"), ("plane_nonconformal", "plane_nonconformal.ea"),
                        ("plane_nonconformal.paper", "plane_nonconformal.paper_ea")):
        for out in ("stretch", "compression"):
            d = np.abs(_px(ctx, base, out) - _px(ctx, other, out)).max()
            assert d < 1e-4, f"{base} vs {other}: {out} differs by {d:.2g}"
        assert _angle(_px(ctx, base, "compression_dir"), _px(ctx, other, "compression_dir")).max() < 0.1
