# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""The microstructure's strain response on the affine planes (include/ruga/deform/furrows.h).

The bakes are in UV space and the pattern lives on the rest pose, so the static pattern's height is the same image
at every pose; only the response changes it. Slopes are np.gradient along the plane's x (the bake's columns,
s) and y (rows, t) over the covered texels. Under a uniaxial stretch along x the furrows whose normal lies along
x (those across the stretch) flatten and widen while those along it are untouched; furrows of every orientation
are present, so the variance of dh/dx falls, and falls further than the variance of dh/dy.
"""

from __future__ import annotations

import numpy as np

SERIES = ["x080", "x090", "rest", "x110", "x120"]  # stretch along x 0.8 ... 1.2


def _img(ctx, name, out):
    return ctx.images[f"{name}.{out}"].astype(np.float64)


def _slope_variance(ctx, name):
    h = _img(ctx, name, "height")[..., 0]
    cov = _img(ctx, name, "coverage")[..., 0] > 0
    gy, gx = np.gradient(h)
    inner = cov & np.roll(cov, 1, 0) & np.roll(cov, -1, 0) & np.roll(cov, 1, 1) & np.roll(cov, -1, 1)
    return gx[inner].var(), gy[inner].var()


def check_rest_is_the_static_pattern_bit_for_bit(ctx):
    for out in ("height", "cells", "roughness", "bump_normal"):
        assert np.array_equal(_img(ctx, "rest", out), _img(ctx, "rest_off", out)), f"rest {out} moved"
    for case in ("stretch_off", "compress_off"):  # response off: the static height at every pose
        assert np.array_equal(_img(ctx, case, "height"), _img(ctx, "rest_off", "height")), case


def check_stretch_flattens_the_furrows_across_it(ctx):
    vx0, vy0 = _slope_variance(ctx, "rest")
    vx, vy = _slope_variance(ctx, "stretch")
    assert vx < 0.7 * vx0, f"dh/dx variance {vx / vx0:.3f} of rest under a 50% stretch along x"
    assert vx / vx0 < 0.8 * (vy / vy0), f"dh/dx fell by {vx / vx0:.3f}, dh/dy by {vy / vy0:.3f}"


def check_compression_deepens_the_furrows_across_it(ctx):
    vx0, vy0 = _slope_variance(ctx, "rest")
    vx, vy = _slope_variance(ctx, "compress")
    assert vx > 1.3 * vx0, f"dh/dx variance {vx / vx0:.3f} of rest under a 30% compression along x"
    assert vx / vx0 > 1.2 * (vy / vy0), f"dh/dx rose by {vx / vx0:.3f}, dh/dy by {vy / vy0:.3f}"
    h, h0 = _img(ctx, "compress", "height"), _img(ctx, "rest", "height")
    assert h.min() < h0.min() * 1.1, f"the deepest furrow stays at {h.min():.3g} (rest {h0.min():.3g})"


def check_monotone_and_continuous_in_the_strain(ctx):
    vx = [_slope_variance(ctx, c)[0] for c in SERIES]
    assert all(a > b for a, b in zip(vx, vx[1:])), f"dh/dx variance over stretches 0.8-1.2: {vx}"
    h0 = _img(ctx, "rest", "height")
    amp = np.abs(h0).max()
    step = np.abs(_img(ctx, "x1001", "height") - h0).max()
    assert 0 < step < 0.01 * amp, f"a 0.1% stretch moves the height by {step / amp:.3g} of its depth"


def check_vertex_strain_agrees_with_the_derivatives(ctx):
    a, b = _img(ctx, "x150", "height"), _img(ctx, "stretch", "height")
    cov = _img(ctx, "stretch", "coverage")[..., 0] > 0
    assert np.abs(a - b)[cov].max() < 1e-4 * np.abs(b).max(), "per-vertex strain and derivatives disagree"


def check_linked_strain_is_the_analysis(ctx):
    """The closed-form strain handed over as a network links it (stretch, compression and their directions) answers
    as the shader's own analysis of the same plane does, height and roughness, to float rounding."""
    for linked, own in (("linked_compress", "compress"), ("linked_stretch", "stretch")):
        cov = _img(ctx, own, "coverage")[..., 0] > 0
        for out in ("height", "roughness"):
            a, b = _img(ctx, linked, out), _img(ctx, own, out)
            assert np.abs(a - b)[cov].max() < 1e-4 * np.abs(b).max(), f"{linked}: the linked strain's {out} differs"
        static = _img(ctx, own + "_off", "height")
        assert np.abs(_img(ctx, linked, "height") - static)[cov].max() > 0.05 * np.abs(static).max(), \
            f"{linked}: the linked strain changes nothing"


def check_roughness_follows(ctx):
    r = {c: _img(ctx, c, "roughness")[..., 0][_img(ctx, c, "coverage")[..., 0] > 0].mean()
         for c in ("lo_rest", "lo_stretch", "lo_compress")}
    assert r["lo_stretch"] < r["lo_rest"] - 0.005 < r["lo_compress"] - 0.01, f"mean roughness {r}"
