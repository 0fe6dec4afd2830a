# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""UV sources on testshade, on the grid of plane_uniaxial_compress (the rest sheet shortened to 0.7 along x).
There st = 10 (u, v) (testshade's u, v span the deformed 0.07 x 0.1 sheet): the st parameter, the s/t user
data (u, v) and u, v differ by a scale and a shift of the UV layout, which the intrinsic strain does not see.
So every source must give the closed form (reference.motions.plane_analytic: principal stretches 1 and 0.7) and agree with
the others within float rounding.
"""

from __future__ import annotations

import numpy as np

SOURCES = {"param": 1, "primvar": 2, "uv": 3}


def check_sources_agree_with_the_closed_form(ctx):
    from rugakit.reference.motions import plane_analytic

    a = plane_analytic("plane_uniaxial_compress")
    for name, code in SOURCES.items():
        got = np.unique(ctx.images[f"{name}.uv_binding"][..., 0]).tolist()
        assert got == [code], f"uv_source {name}: uv_binding {got}, expected {code}"
        assert np.unique(ctx.images[f"{name}.rest_binding"][..., 0]).tolist() == [1], f"{name}: Pref not the parameter"
        es = ctx.images[f"{name}.stretch"][..., 0]
        ec = ctx.images[f"{name}.compression"][..., 0]
        ar = ctx.images[f"{name}.area_ratio"][..., 0]
        want_s, want_c = a["sigma1"] - 1, 1 / a["sigma2"] - 1
        assert np.abs(es - want_s).max() < 1e-4, f"{name}: eps_s {es.min():.5g}..{es.max():.5g}, expected {want_s:.5g}"
        assert np.abs(ec - want_c).max() < 1e-4, f"{name}: eps_c {ec.min():.5g}..{ec.max():.5g}, expected {want_c:.5g}"
        want_a = a["sigma1"] * a["sigma2"]
        assert np.abs(ar - want_a).max() < 1e-4, f"{name}: area ratio {ar.min():.5g}..{ar.max():.5g}, expected {want_a:.5g}"
    for name in ("primvar", "uv"):
        for out in ("stretch", "compression", "area_ratio"):
            d = np.abs(ctx.images[f"{name}.{out}"] - ctx.images[f"param.{out}"]).max()
            assert d < 1e-4 * max(1.0, float(np.abs(ctx.images[f"param.{out}"]).max())), f"{name}: {out} differs by {d:.3g}"
