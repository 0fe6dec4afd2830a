# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""The furrow cross-section against the cells' geometry.

The feature points come from NumPy (rugakit.reference.noise, the header's hash and jitter; octave 0's seed is
ruga_hash(seed, 0)). A Voronoi edge between neighbouring points a and b is the bisector where f0 and f1 are
their distances; across it, twice the distance to the bisector is what the distance measure's step thresholds,
so its furrow is sigma_t cells wide at half depth for every Furrow Profile (the ramp is centred on sigma_t) and
Furrow Depth deep (the plateau is at 0 without contrast or pores), wherever along the edge. The difference
measure f1 - f0 equals it on the line between a and b only. Profiles are read from the bake by bilinear
interpolation along the edge's normal, at edges whose neighbourhood no other furrow reaches.
"""

from __future__ import annotations

import os
import tomllib

import numpy as np
from scipy.ndimage import map_coordinates

from rugakit.reference import noise as N

HERE = os.path.dirname(os.path.abspath(__file__))
with open(os.path.join(HERE, "test.toml"), "rb") as fh:
    _P = tomllib.load(fh)["bake"][0]["params"]
CELLS = _P["uv_scale"] * _P["cell_density"]  # cells across st [0, 1]
SIGMA, DEPTH = _P["sigma_t"], _P["micro_amplitude"]
SEED = N.hash_n(0, 0)  # octave 0 of seed 0
ALONG = (-0.15, 0.0, 0.15)  # where along each edge (cells from the line between its points) profiles are read


def _points() -> np.ndarray:
    r = np.arange(-1, int(CELLS) + 1)
    cells = np.stack(np.meshgrid(r, r, indexing="ij"), -1).reshape(-1, 2)
    return N.feature_points(np.concatenate([cells, np.zeros((len(cells), 1), np.int64)], 1), _P["jitter"], SEED, 2)


def _sites():
    """(centre, normal) of each clean furrow crossing: on a Voronoi edge (a, b nearest, in that order of points),
    away from the plane's border, with every other furrow's ramp (2 sigma_t) clear of the profile."""
    pts = _points()
    out = []
    for i, a in enumerate(pts):
        for b in pts[i + 1:]:
            L = np.linalg.norm(b - a)
            if L > 2.0:
                continue
            n = (b - a) / L
            t = np.array([-n[1], n[0], 0.0])
            for s in ALONG:
                c = 0.5 * (a + b) + s * t
                if not (1.0 < c[0] < CELLS - 1 and 1.0 < c[1] < CELLS - 1):
                    continue
                probe = c[None] + np.linspace(-2.5 * SIGMA, 2.5 * SIGMA, 11)[:, None] * n[None]
                f, v = N.worley(probe, _P["jitter"], "euclidean", 2.0, SEED, 2, vectors=True)
                pair = {tuple(np.round(a, 6)), tuple(np.round(b, 6))}
                x21 = (f[:, 2] ** 2 - f[:, 1] ** 2) / np.linalg.norm(v[:, 2] - v[:, 1], axis=1)
                x31 = (f[:, 3] ** 2 - f[:, 1] ** 2) / np.linalg.norm(v[:, 3] - v[:, 1], axis=1)
                first_two = {tuple(np.round(p, 6)) for p in (probe[:, None, :] + v[:, :2]).reshape(-1, 3)}
                if first_two == pair and x21.min() > 2.2 * SIGMA and x31.min() > 2.2 * SIGMA:
                    out.append((c, n, s))
    return out


def _profile(h, c, n, half=2.5, samples=201):
    """The height along c + u n, u in [-half sigma_t, half sigma_t] cells, bilinear in the bake (st rows flipped)."""
    u = np.linspace(-half * SIGMA, half * SIGMA, samples)
    q = c[None, :2] + u[:, None] * n[None, :2]
    H, W = h.shape
    cols = q[:, 0] / CELLS * W - 0.5
    rows = (1.0 - q[:, 1] / CELLS) * H - 0.5
    return u, map_coordinates(h, [rows, cols], order=1)


def _width_depth(u, p):
    """Width at half depth (between the plateau, 0, and the floor) and depth of one profile."""
    d = -p.min()
    inside = np.nonzero(p < -0.5 * d)[0]
    a, b = inside[0], inside[-1]
    la = u[a - 1] + (u[a] - u[a - 1]) * (p[a - 1] + 0.5 * d) / (p[a - 1] - p[a])
    lb = u[b] + (u[b + 1] - u[b]) * (p[b] + 0.5 * d) / (p[b] - p[b + 1])
    return lb - la, d


def _measure(ctx, case):
    h = ctx.images[f"{case}.micro_height"][..., 0].astype(np.float64)
    return [(s, *_width_depth(*_profile(h, c, n))) for c, n, s in SITES]


SITES = _sites()


def check_enough_sites(ctx):
    on = sum(s == 0.0 for _, _, s in SITES)
    assert on >= 4 and len(SITES) - on >= 4, f"{on} clean crossings on the lines, {len(SITES) - on} along the edges"


def check_distance_measure_width_and_depth(ctx):
    for case in ("v", "v_filtered", "step", "u", "u_filtered"):
        m = np.array(_measure(ctx, case))
        w, d = m[:, 1] / SIGMA, m[:, 2] / DEPTH
        assert np.all(np.abs(w - 1) < 0.10), f"{case}: half-depth widths {w.min():.3f}-{w.max():.3f} of sigma_t"
        assert np.all(np.abs(d - 1) < 0.10), f"{case}: depths {d.min():.3f}-{d.max():.3f} of Furrow Depth"


def check_difference_measure_widens_along_the_edge(ctx):
    m = np.array(_measure(ctx, "v_difference"))
    on, off = m[m[:, 0] == 0.0, 1] / SIGMA, m[m[:, 0] != 0.0, 1] / SIGMA
    assert np.all(np.abs(on - 1) < 0.10), f"on the line: widths {on.min():.3f}-{on.max():.3f} of sigma_t"
    assert off.mean() > 1.02 and np.all(off > 0.98), f"along the edge: widths {off.min():.3f}-{off.max():.3f}"


def check_profiles_differ(ctx):
    """The V is pointed (its floor, within 2 % of the depth, 0.04 sigma_t wide, a texel of the bake's bilinear
    reading), the U round (0.2 sigma_t: s^2 < 0.02 for s = x / (sqrt(2) sigma_t), x twice the distance), the
    groove flat (its floor sigma_t wide)."""
    for case, lo, hi in (("v", 0.0, 0.12), ("u", 0.14, 0.3), ("step", 0.8, 1.2)):
        h = ctx.images[f"{case}.micro_height"][..., 0].astype(np.float64)
        floors = []
        for c, n, s in SITES[:20]:
            u, p = _profile(h, c, n)
            floors.append((p < p.min() + 0.02 * DEPTH).sum() * (u[1] - u[0]) / SIGMA)
        assert lo <= np.median(floors) <= hi, f"{case}: floor {np.median(floors):.2f} of sigma_t"


def check_cross_section_is_the_closed_form(ctx):
    """Each clean crossing's profile is the soft step's closed form (rugakit.reference.noise.soft_step) of twice the
    distance to the edge, -depth (1 - r(2 |u|)), r centred on sigma_t with a 2 sigma_t ramp: a line (V) or a parabola
    (U), within 4 % of the depth away from its kinks (the V's point, and where each shape's wall meets the plateau,
    at |u| = sigma_t (V) and sigma_t / sqrt(2) (U)): the bake's bilinear reading rounds them off."""
    for case, shape, rim in (("v", "V", 1.0), ("u", "U", np.sqrt(0.5))):
        h = ctx.images[f"{case}.micro_height"][..., 0].astype(np.float64)
        for c, n, _s in SITES[:20]:
            u, p = _profile(h, c, n)
            want = -DEPTH * (1.0 - N.soft_step(SIGMA, 2.0 * np.abs(u), 2.0 * SIGMA, shape))
            away = (np.abs(u) > 0.1 * SIGMA) & (np.abs(np.abs(u) - rim * SIGMA) > 0.15 * SIGMA)
            err = np.abs(p - want)[away].max() / DEPTH
            assert err < 0.04, f"{case}: the cross-section is {err:.3f} of the depth from its closed form"


def check_shapes_differ_between_their_half_depth_and_the_plateau(ctx):
    """At a quarter of the depth the U's walls are nearer the plateau's edge than the V's: a U reaches the plateau
    at sqrt(2) sigma_t (twice the distance), the V at 2 sigma_t."""
    width = {}
    for case in ("v", "u"):
        h = ctx.images[f"{case}.micro_height"][..., 0].astype(np.float64)
        w = []
        for c, n, _s in SITES[:20]:
            u, p = _profile(h, c, n)
            w.append((p < -0.02 * DEPTH).sum() * (u[1] - u[0]) / SIGMA)
        width[case] = float(np.median(w))
    assert abs(width["v"] - 2.0 * 0.98) < 0.1 and abs(width["u"] - np.sqrt(2.0) * np.sqrt(0.98)) < 0.1, width


def check_unresolved_is_the_mean(ctx):
    for case, coarse in (("v", "coarse"), ("v_difference", "coarse_difference"), ("u", "coarse_u")):
        h = ctx.images[f"{case}.micro_height"][..., 0].astype(np.float64)
        c = ctx.images[f"{coarse}.micro_height"][..., 0].astype(np.float64)
        assert np.ptp(c) < 0.02 * DEPTH, f"{coarse}: the coarse bake still shows the cells"
        assert abs(c.mean() - h.mean()) < 0.10 * DEPTH, f"{coarse}: mean {c.mean():.3g}, resolved {h.mean():.3g}"
