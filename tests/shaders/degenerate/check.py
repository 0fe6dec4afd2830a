# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""Broken geometry through the harness: nothing may come out non-finite."""

from __future__ import annotations

import os

import numpy as np
from rugakit.site.paths import REPO_ROOT as REPO

OUTPUTS = ["tension", "stretch", "compression", "stretch_dir", "compression_dir", "area_ratio", "height",
           "displacement", "bump_normal", "wrinkle_amount", "coverage"]


def _variant(ctx, name, edit):
    """plane_uniaxial_compress with `edit(points, pref, st)` applied; returns the new scene path."""
    from pxr import Usd, UsdGeom, Vt

    stage = Usd.Stage.Open(os.path.join(REPO, "scenes", "plane_uniaxial_compress.usda"))
    mesh = UsdGeom.Mesh(stage.GetPrimAtPath("/World/Plane"))
    api = UsdGeom.PrimvarsAPI(mesh.GetPrim())
    pts = np.array(mesh.GetPointsAttr().Get(), dtype=np.float32)
    pref = np.array(api.GetPrimvar("Pref").Get(), dtype=np.float32)
    st = np.array(api.GetPrimvar("st").Get(), dtype=np.float32)
    pts, pref, st, drop_pref = edit(pts, pref, st)
    mesh.GetPointsAttr().Set(Vt.Vec3fArray.FromNumpy(np.ascontiguousarray(pts)))
    api.GetPrimvar("st").Set(Vt.Vec2fArray.FromNumpy(np.ascontiguousarray(st)))
    if drop_pref:
        mesh.GetPrim().RemoveProperty("primvars:Pref")
    else:
        api.GetPrimvar("Pref").Set(Vt.Vec3fArray.FromNumpy(np.ascontiguousarray(pref)))
    path = os.path.join(ctx.out_dir, f"{name}.usda")
    stage.GetRootLayer().Export(path)
    return path


def _check_finite(ctx, name):
    for o in OUTPUTS:
        img = ctx.images[f"{name}.{o}"]
        assert np.isfinite(img).all(), f"{name}: {o} has {np.count_nonzero(~np.isfinite(img))} non-finite pixels"
    cov = ctx.images[f"{name}.coverage"][..., 0] > 0
    for o in ("stretch_dir", "compression_dir", "bump_normal"):
        n = np.linalg.norm(ctx.images[f"{name}.{o}"][cov], axis=1)
        assert np.abs(n - 1).max() < 1e-4, f"{name}: {o} not unit length where covered (|n| in [{n.min():.3g}, {n.max():.3g}])"


def _bake(ctx, name, path, *args):
    ctx.bake(name, path, OUTPUTS, res=[48, 48], args=list(args))
    _check_finite(ctx, name)


def check_collapsed_uvs(ctx):
    def edit(p, r, st):
        st = st.copy()
        st[st[:, 0] < 0.5] = (0.25, 0.5)  # the left half of the chart collapses to one UV point
        return p, r, st, False
    _bake(ctx, "collapsed_uv", _variant(ctx, "collapsed_uv", edit))


def check_zero_area_uv_strip(ctx):
    def edit(p, r, st):
        st = st.copy()
        st[:, 1] = np.where(st[:, 1] < 0.5, 0.3, st[:, 1])  # rows of UVs on one line: zero-area triangles
        return p, r, st, False
    _bake(ctx, "zero_area_uv", _variant(ctx, "zero_area_uv", edit))


def check_collapsed_rest_pose(ctx):
    def edit(p, r, st):
        r = r.copy()
        r[:, 1] = 0.0  # rest pose flattened to a line: G is singular everywhere
        return p, r, st, False
    path = _variant(ctx, "flat_rest", edit)
    _bake(ctx, "flat_rest", path)
    for o in ("stretch", "compression", "height"):
        assert np.abs(ctx.images[f"flat_rest.{o}"]).max() == 0, f"flat rest: {o} should fall back to 0"


def check_nan_and_inf_positions(ctx):
    def edit(p, r, st):
        p = p.copy()
        p[10] = np.nan
        p[40] = (np.inf, 0, 0)
        p[100, 2] = -np.inf
        r = r.copy()
        r[200] = np.nan
        return p, r, st, False
    _bake(ctx, "nan_inf", _variant(ctx, "nan_inf", edit))


def check_missing_pref_is_unstrained(ctx):
    def edit(p, r, st):
        return p, r, st, True
    path = _variant(ctx, "no_pref", edit)
    proc = ctx.bake("no_pref_refused", path, ["stretch"], res=[16, 16], expect_fail=True)
    assert proc.returncode != 0 and "no rest pose" in proc.stderr
    _bake(ctx, "no_pref", path, "--allow-static-rest")
    for o in ("stretch", "compression", "height"):
        assert np.abs(ctx.images[f"no_pref.{o}"]).max() < 1e-5, f"missing Pref: {o} should read as unstrained"


def check_extreme_ratios(ctx):
    for name, k in (("squash_1e-6", 1e-6), ("stretch_1e6", 1e6)):
        def edit(p, r, st, k=k):
            p = r.copy()
            p[:, 0] *= k
            return p, r, st, False
        _bake(ctx, name, _variant(ctx, name, edit))
        cov = ctx.images[f"{name}.coverage"][..., 0] > 0
        s = ctx.images[f"{name}.stretch"][..., 0][cov]
        c = ctx.images[f"{name}.compression"][..., 0][cov]
        # a 1e-6 squash leaves the deformed triangles 1e-7 m wide, a 1e6 stretch 1e5 m long: where the
        # renderer's own float differentials lose them the analysis falls back to 0 (finite, nothing between)
        v = s if k > 1 else c
        huge, zero = v > 1e3, v == 0
        assert np.all(huge | zero) and huge.mean() > 0.9, \
            f"{name}: strain should be huge or fall back to 0 ({huge.mean():.3f} huge, min {v.min():.3g})"


def check_unknown_enum_values_are_rejected(ctx):
    """A misspelt enum value is an error naming the shader, the parameter and the options (ruga/core/enum.h),
    and the first option is used: the outputs equal the default's. For both shaders, one enum each; past the
    CLI's own check (--no-param-check), as a host that does not enforce the options would pass it."""
    for shader, param, options, output in (
            ("ruga_wrinkles", "strain_model", '"intrinsic", "paper"', "compression"),
            ("ruga_wrinkles", "uv_source", '"auto", "st", "primvar", "uv"', "compression"),
            ("ruga_microstructure", "metric", '"euclidean", "squared", "manhattan", "chebyshev", "minkowski"', "cells")):
        good = f"{shader}_{param}_default"
        ctx.bake(good, "plane_uniaxial_compress", [output], res=[16, 16], shader=shader)
        bad = f"{shader}_{param}_bogus"
        proc = ctx.bake(bad, "plane_uniaxial_compress", [output], res=[16, 16], shader=shader,
                        params={param: "Bogus"}, args=["--verbose", "--no-param-check"])
        text = proc.stdout + proc.stderr
        want = f'{shader}: {param} "Bogus" is not one of {options} (using "{options.split(",")[0].strip(chr(34))}")'
        assert want in text, f"no error '{want}' in the renderer's log:\n{text[-1500:]}"
        assert np.array_equal(ctx.images[f"{good}.{output}"], ctx.images[f"{bad}.{output}"]), \
            f"{shader}.{param} = Bogus does not fall back to the first option"


def check_every_listed_option_is_accepted(ctx):
    """Every value an enum parameter's `options` metadata lists (what a host's popup offers) is one the shader
    accepts: no error in the renderer's log, for both shaders. Bake k sets every enum to its k-th option."""
    from rugakit.contract.info import query

    for shader in ("ruga_wrinkles", "ruga_microstructure"):
        enums = {p["name"]: p["metadata"]["options"].split("|") for p in query(shader)["parameters"]
                 if not p["output"] and p["metadata"].get("widget") == "popup"}
        assert len(enums) >= 3, f"{shader}: expected its enum parameters, found {sorted(enums)}"
        for k in range(max(len(v) for v in enums.values())):
            params = {n: opts[min(k, len(opts) - 1)] for n, opts in enums.items()}
            proc = ctx.bake(f"{shader}_options{k}", "plane_uniaxial_compress", ["height"], res=[8, 8], shader=shader,
                            params=params, args=["--verbose"])
            text = proc.stdout + proc.stderr
            assert "is not one of" not in text, f"{shader} rejects a listed option ({params}):\n{text[-800:]}"
