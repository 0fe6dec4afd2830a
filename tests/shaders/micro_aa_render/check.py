# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""1-sample renders, filtered and hard, against the 256-sample render of the hard pattern (each pixel's mean:
data renders use a one-pixel box filter), at three camera distances over plane_rest."""

from __future__ import annotations

import os

import numpy as np
from rugakit.site.paths import REPO_ROOT as REPO

RES = 48
# camera height over the plane -> what a pixel spans (the camera's field is 0.72 x its height): at the skin
# preset's 2500 cells per metre, 0.38, 1.5 and 6 cells per pixel (the second octave: 2.5x that)
HEIGHTS = (0.01, 0.04, 0.1597)
RATIO = 0.5  # as tests/shaders/wrinkles: the filtered error at most half the hard one


def _scene(ctx, z):
    """plane_rest with its camera moved to height z (and the clipping range with it)."""
    with open(os.path.join(REPO, "scenes", "plane_rest.usda")) as fh:
        text = fh.read()
    for old, new in (("double3 xformOp:translate = (0, 0, 0.1597)", f"double3 xformOp:translate = (0, 0, {z})"),
                     ("float2 clippingRange = (0.0399, 0.6389)", f"float2 clippingRange = ({z / 4}, {z * 4})")):
        assert old in text, f"plane_rest.usda changed: no '{old}'"
        text = text.replace(old, new)
    path = os.path.join(ctx.out_dir, f"plane_z{z}.usda")
    with open(path, "w") as fh:
        fh.write(text)
    return path


def _compare(ctx, tag, z, params):
    scene = _scene(ctx, z)
    ref = ctx.render(f"{tag}_ref", scene, "cells", [RES, RES], 256, dict(params, filter_width=0))[..., 0]
    filt = ctx.render(f"{tag}_filt", scene, "cells", [RES, RES], 1, params)[..., 0]
    hard = ctx.render(f"{tag}_hard", scene, "cells", [RES, RES], 1, dict(params, filter_width=0))[..., 0]
    m = ref > 0  # the plane covers every pixel at these heights; guard anyway
    assert m.mean() > 0.7  # the highest camera sees past the plane's edges
    rmse = lambda a: float(np.sqrt(np.mean((a[m].astype(np.float64) - ref[m]) ** 2)))  # noqa: E731
    ratio = rmse(filt) / rmse(hard)
    cells = 0.72 * z / RES * 2500
    print(f"  {tag}: {cells:.2f} cells per pixel: RMSE to the 256-spp reference filtered {rmse(filt):.4f}, hard "
          f"{rmse(hard):.4f} (ratio {ratio:.3f}); mean {filt[m].mean():.3f} vs reference {ref[m].mean():.3f}")
    return ratio, abs(float(filt[m].mean() - ref[m].mean()))


def check_hard_profile_at_three_distances(ctx):
    """The paper's hard steps (furrow_profile 0): the worst case for aliasing."""
    for z in HEIGHTS:
        ratio, dmean = _compare(ctx, f"step_z{z}", z, {"furrow_profile": 0})
        assert ratio < RATIO, f"height {z}: filtered 1-spp render not clearly closer to the reference ({ratio:.3f})"
        assert dmean < 0.04, f"height {z}: filtered mean off by {dmean:.3f}"


def check_default_profile(ctx):
    ratio, dmean = _compare(ctx, "default_z0.04", 0.04, {})
    assert ratio < RATIO and dmean < 0.04
