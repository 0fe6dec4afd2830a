# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""Binding proofs: the same deformation, delivered every way a host delivers it, gives the same
strain as the plain scene (and the closed form), and zero strain at rest.

References: reference.motions.plane_analytic (closed-form principal stretches of the affine planes) and the plain,
untransformed bake. Tolerance 1e-4 on strains (the issue's), 0.5 degree on directions.
"""

from __future__ import annotations

import os

import numpy as np

from rugakit.reference.motions import plane_analytic
from rugakit.site.paths import REPO_ROOT as REPO

RES = [24, 24]
OUTS = ["stretch", "compression", "area_ratio", "compression_dir", "rest_binding", "uv_binding", "wrinkle_amount",
        "coverage"]
TOL = 1e-4


def _rot(axis, deg):
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    t = np.radians(deg)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(t) * k + (1 - np.cos(t)) * k @ k


def _xform(linear, translate):
    """A USD row-vector 4x4 for p' = linear @ p + translate."""
    m = np.eye(4)
    m[:3, :3] = np.asarray(linear, float).T
    m[3, :3] = translate
    return m


#: Object transforms a production scene has: rigid, the cm -> m export scale (the mesh authored in cm, the
#: points and rest pose x100 under a 0.01 transform), a rig's non-uniform scale.
TRANSFORMS = {
    "identity": _xform(np.eye(3), [0, 0, 0]),
    "rigid": _xform(_rot((1, 2, 3), 37.0), [0.3, -0.2, 0.5]),
    "cm": _xform(0.01 * _rot((0, 0, 1), 90.0), [1.0, 2.0, 0.0]),
    "nonuniform": _xform(_rot((0, 1, 1), 25.0) @ np.diag([2.0, 0.5, 1.3]), [-1.0, 0.0, 0.4]),
}


def _variant(ctx, base, tag, rest_name="Pref", xform="identity", rest_world=False):
    """scenes/<base>.usda with its mesh under TRANSFORMS[xform] and its rest pose stored as primvars:<rest_name>
    (in world space when `rest_world`); returns the path written into the test's output directory."""
    from pxr import Gf, Sdf, Usd, UsdGeom, Vt

    stage = Usd.Stage.Open(os.path.join(REPO, "scenes", f"{base}.usda"))
    prim = next(p for p in stage.Traverse() if p.IsA(UsdGeom.Mesh))
    api = UsdGeom.PrimvarsAPI(prim)
    rest = np.array(api.GetPrimvar("Pref").Get(), dtype=np.float64)
    m = TRANSFORMS[xform]
    if xform == "cm":
        pts_attr = UsdGeom.Mesh(prim).GetPointsAttr()
        pts = np.array(pts_attr.Get(), dtype=np.float64) * 100.0
        pts_attr.Set(Vt.Vec3fArray.FromNumpy(np.ascontiguousarray(pts, dtype=np.float32)))
        rest = rest * 100.0
    UsdGeom.Xformable(prim).AddTransformOp().Set(Gf.Matrix4d(m.tolist()))
    if rest_world:
        rest = rest @ m[:3, :3] + m[3, :3]
    prim.RemoveProperty("primvars:Pref")
    pv = api.CreatePrimvar(rest_name, Sdf.ValueTypeNames.Point3fArray, UsdGeom.Tokens.vertex)
    pv.Set(Vt.Vec3fArray.FromNumpy(np.ascontiguousarray(rest, dtype=np.float32)))
    path = os.path.join(ctx.out_dir, f"{base}.{tag}.usda")
    stage.GetRootLayer().Export(path)
    return path


def _bake(ctx, base, tag, bind="param", params=None, **kw):
    name = f"{base}.{tag}"
    ctx.bake(name, _variant(ctx, base, tag, **kw), OUTS, RES, params=params, args=["--bind", bind])
    return name


def _px(ctx, name, out):
    cov = ctx.images[f"{name}.coverage"][..., 0] > 0
    assert cov.all(), f"{name}: plane not fully covered"
    return ctx.images[f"{name}.{out}"][cov].astype(np.float64)


def _same_strain(ctx, name, ref, what):
    for out in ("stretch", "compression", "area_ratio"):
        err = np.abs(_px(ctx, name, out) - _px(ctx, ref, out)).max()
        assert err < TOL, f"{what}: {out} differs from the plain scene by {err:.3g}"
    a, b = _px(ctx, name, "compression_dir"), _px(ctx, ref, "compression_dir")
    ang = np.degrees(np.arccos(np.clip(np.abs((a * b).sum(1)), 0, 1))).max()
    assert ang < 0.5, f"{what}: compression_dir turned by {ang:.3g} degrees (object space)"


def _zero_strain(ctx, name, what):
    for out in ("stretch", "compression"):
        err = np.abs(_px(ctx, name, out)).max()
        assert err < TOL, f"{what}: {out} at rest is {err:.3g} (false strain)"
    amount = _px(ctx, name, "wrinkle_amount").max()
    assert amount == 0.0, f"{what}: wrinkles at rest (wrinkle_amount {amount:.3g})"


#: (tag, rest primvar name, binding, expected rest_binding output)
ALIASES = [("param", "Pref", "param", 1), ("lookup_Pref", "Pref", "lookup", 2), ("lookup___Pref", "__Pref", "lookup", 3),
           ("lookup_pref", "pref", "lookup", 4), ("lookup_rest_position", "rest_position", "lookup", 5),
           ("param___Pref", "__Pref", "param", 1)]


def check_aliases_and_transforms(ctx):
    """Every alias and binding under every transform: the plain scene's strain, and the closed form."""
    a = plane_analytic("plane_uniaxial_compress")
    for base in ("plane_uniaxial_compress", "plane_rest"):
        ref = _bake(ctx, base, "plain")
        for tag, rest_name, bind, code in ALIASES:
            for xform in TRANSFORMS:
                if tag != "param" and xform != "nonuniform":
                    continue  # the parameter binding under all four transforms, the aliases under the hardest
                name = _bake(ctx, base, f"{tag}.{xform}", bind, rest_name=rest_name, xform=xform)
                what = f"{base}, rest as {rest_name} ({bind}), {xform} transform"
                got = np.unique(_px(ctx, name, "rest_binding"))
                assert got.tolist() == [code], f"{what}: rest_binding {got.tolist()}, expected {code}"
                if base == "plane_rest":
                    _zero_strain(ctx, name, what)
                else:
                    _same_strain(ctx, name, ref, what)
        if base == "plane_uniaxial_compress":
            ec = _px(ctx, ref, "compression")
            assert np.abs(ec - (1 / a["sigma2"] - 1)).max() < 1e-3, "plain scene off the closed form"


def check_rest_in_world_space(ctx):
    """P world, Pref authored in world space (pref_space world/common): the same strain as object space."""
    for base in ("plane_uniaxial_compress", "plane_rest"):
        ref = f"{base}.plain" if f"{base}.plain.stretch" in ctx.images else _bake(ctx, base, "plain")
        for xform in ("rigid", "cm", "nonuniform"):
            for space in ("world", "common") if xform == "nonuniform" else ("world",):
                name = _bake(ctx, base, f"world_{space}.{xform}", params={"pref_space": space}, xform=xform,
                             rest_world=True)
                what = f"{base}, Pref in {space} space, {xform} transform"
                if base == "plane_rest":
                    _zero_strain(ctx, name, what)
                else:
                    _same_strain(ctx, name, ref, what)
        # ...and the wrong space declared is caught by the test itself: Pref in world space read as object
        # space reads the transform as strain (so the tests above can fail)
        name = _bake(ctx, base, "world_as_object.cm", xform="cm", rest_world=True)
        assert np.abs(_px(ctx, name, "compression")).max() > 0.1 or np.abs(_px(ctx, name, "stretch")).max() > 0.1, \
            f"{base}: a world-space Pref read as object space showed no strain: the space test cannot fail"


def check_uv_sources(ctx):
    """The UV map as the st parameter and as the st primvar found by getattribute: identical analysis."""
    base = "plane_uniaxial_compress"
    ref = f"{base}.plain" if f"{base}.plain.stretch" in ctx.images else _bake(ctx, base, "plain")
    for source, code in (("st", 1), ("primvar", 2), ("auto", 1)):
        name = _bake(ctx, base, f"uv_{source}.rigid", params={"uv_source": source}, xform="rigid")
        got = np.unique(_px(ctx, name, "uv_binding"))
        assert got.tolist() == [code], f"uv_source {source}: uv_binding {got.tolist()}, expected {code}"
        _same_strain(ctx, name, ref, f"uv_source {source}")


def check_no_binding(ctx):
    """No rest pose anywhere: zero strain and no wrinkles (never false strain), one warning for the whole bake."""
    import subprocess

    for base in ("plane_uniaxial_compress", "plane_rest"):
        name = _bake(ctx, base, "none.cm", "none", xform="cm")
        assert np.unique(_px(ctx, name, "rest_binding")).tolist() == [0], f"{base}: rest_binding not 0 unbound"
        _zero_strain(ctx, name, f"{base} with no rest pose")
    # the shader's own warning, once (OSL suppresses identical repeats), through the renderer's log
    from rugakit.io.exr import read_exr  # noqa: F401  (bpy site first)

    path = _variant(ctx, "plane_uniaxial_compress", "none_verbose", xform="cm")
    out = os.path.join(ctx.out_dir, "none_verbose.exr")
    proc = subprocess.run([os.path.join(REPO, "tools", "ruga"), "bake", path, "--shader", "ruga_wrinkles", "--res", "16",
                           "--bind", "none", "--verbose", "-o", f"compression={out}"], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr[-2000:]
    lines = [ln for ln in (proc.stdout + proc.stderr).splitlines() if "ruga_wrinkles: no rest pose" in ln]
    assert len(lines) == 1, f"expected one 'no rest pose' warning over 256 pixels, got {len(lines)}"
