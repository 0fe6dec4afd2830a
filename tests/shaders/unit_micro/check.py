# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""micro.h against NumPy: Eq. 6's cells (brute-force Worley), S1's quadrature, the pores' share."""

from __future__ import annotations

import numpy as np
from numpy.polynomial.hermite_e import hermegauss
from numpy.polynomial.legendre import leggauss

from rugakit.reference import noise as N

CASES = {"euclidean3": ("euclidean", 3, 0.06, 0.06), "manhattan3": ("manhattan", 3, 0.06, 0.06),
         "chebyshev2": ("chebyshev", 2, 0.06, 0.06), "hard2": ("euclidean", 2, 0.0, 0.04),
         "distance3": ("euclidean", 3, 0.06, 0.06), "distance_manhattan2": ("manhattan", 2, 0.06, 0.06),
         "u_distance3": ("euclidean", 3, 0.06, 0.06), "u_chebyshev2": ("chebyshev", 2, 0.06, 0.06),
         "edges3": ("euclidean", 3, 0.06, 0.06), "edges_manhattan2": ("manhattan", 2, 0.06, 0.06)}
DISTANCE = ("distance3", "distance_manhattan2", "u_distance3", "edges3")  # furrow_measure distance
U_SHAPE = ("u_distance3", "u_chebyshev2")  # Furrow Shape U (the others V)
EDGES = ("edges3", "edges_manhattan2")  # the step on f1 - f0 alone
FD_STEP, FD_STEP_U = 1e-3, 2e-4  # the central differences' step (test.toml's fd_step), smaller where a U curves
JITTER, SEED, TAU, EPS_L, EPS_U = 0.85, 7, 0.45, -0.2, 0.7


def _flat(ctx, case, out, channels=1):
    a = ctx.images[f"{case}.{out}"].astype(np.float64)
    return a[..., :channels].reshape(-1, channels) if channels > 1 else a[..., 0].reshape(-1)


def check_cells(ctx):
    for case, (metric, dims, soft, sigma) in CASES.items():
        q = _flat(ctx, case, "q", 3)
        f, v = N.worley(q, JITTER, metric, 3.0, SEED, dims, vectors=True)
        if dims == 2:
            v[..., 2] = 0.0
        ref = N.cells_eq6(f, v, metric, sigma, soft, case in DISTANCE, "U" if case in U_SHAPE else "V", case in EDGES)
        cells, f0 = _flat(ctx, case, "cells"), _flat(ctx, case, "f0")
        assert 0.3 < ref.mean() < 0.95 and ref.min() == 0.0, f"{case}: the grid misses furrows or plateaus"
        err = np.abs(cells - ref)
        # float32 distances: the soft ramp (slope 1/soft) amplifies their ~1e-7 rounding; a hard step flips
        # only where a difference sits within rounding of sigma_t
        bad = err > (1e-4 if soft > 0 else 0.5)
        assert bad.sum() <= (0 if soft > 0 else 2), f"{case}: Eq. 6 differs from NumPy at {bad.sum()} pixels (max {err.max():.3g})"
        assert np.abs(f0 - f[:, 0]).max() < 1e-5, f"{case}: f0 off by {np.abs(f0 - f[:, 0]).max():.3g}"


def check_cells_derivative(ctx):
    for case, (_metric, _dims, soft, _sigma) in CASES.items():
        fd = _flat(ctx, case, "fd", 3)
        d = _flat(ctx, case, "dcx")
        h = FD_STEP_U if case in U_SHAPE else FD_STEP
        central = (fd[:, 2] - fd[:, 0]) / (2 * h)
        # no kink or ramp end inside +-h: there the second difference is h |slope jump| (>= 1e-4 for jumps
        # >= 0.1 at h = 1e-3, >= 0.3 at 2e-4); inside the ramps the products of linear steps curve by far less, and
        # the U's parabolas by h^2 2 / b^2 (b = soft / sqrt(2)): 4.4e-5 at the U cases' h
        smooth = np.abs(fd[:, 2] - 2 * fd[:, 1] + fd[:, 0]) < (6e-5 if case in U_SHAPE else 1e-4)
        # a ramp's foot or top inside +-h (one side clamped at 0 or 1) bends by less than that when the ramp is
        # shallow or the end near +-h
        for end in (0.0, 1.0):
            smooth &= ~(np.any(fd == end, 1) & ~np.all(fd == end, 1))
        assert smooth.sum() > 1000, f"{case}: too few smooth pixels ({smooth.sum()})"
        if soft > 0:
            assert (np.abs(d[smooth]) > 1.0).sum() > 100, f"{case}: the ramps are never crossed"
            scale = np.abs(d).max()
            err = np.abs(d - central)[smooth].max()
            assert err < 2e-3 * scale, f"{case}: d cells/dx differs from central differences by {err:.3g}"
        else:
            assert np.all(d == 0.0), f"{case}: hard steps have no slope"


def _contrast_ref(xi, g, z, w):
    """E_z smoothstep(eps_l, eps_u, 1/2 + tau (g xi + sqrt(1 - g^2) z)) and its xi-slope, by the rule (z, w)."""
    w = w / w.sum()
    c = 0.5 + TAU * g[:, None] * xi[:, None] + TAU * np.sqrt(np.maximum(0.0, 1.0 - g * g))[:, None] * z[None]
    t = np.clip((c - EPS_L) / (EPS_U - EPS_L), 0.0, 1.0)
    value = (t * t * (3 - 2 * t) * w).sum(1)
    slope = ((6 * t * (1 - t) / (EPS_U - EPS_L)) * w).sum(1) * TAU * g
    return value, slope


def check_contrast(ctx):
    case = "euclidean3"
    inp = _flat(ctx, case, "inputs", 3)
    xi, g = inp[:, 0], inp[:, 1]
    value, slope, cfd = _flat(ctx, case, "contrast"), _flat(ctx, case, "cslope"), _flat(ctx, case, "cfd")
    # the header's 5-point Gauss-Hermite rule, in NumPy (probabilists' nodes: z ~ N(0, 1))
    z5, w5 = hermegauss(5)
    v5, s5 = _contrast_ref(xi, g, z5, w5)
    assert np.abs(value - v5).max() < 2e-5 and np.abs(slope - s5).max() < 2e-4, \
        f"S1 differs from its 5-point rule: {np.abs(value - v5).max():.3g}, slope {np.abs(slope - s5).max():.3g}"
    assert np.abs(slope - cfd).max() < 1e-3, "dS1/dxi is not the slope of S1 (central differences)"
    # against the expectation itself (100 nodes): the 5-point rule's error on the clamped smoothstep, measured
    # 0.0137 in value (0.012 at g -> 0, the global mean) and 0.048 in slope for tau_s 0.45, window [-0.2, 0.7]
    vx, sx = _contrast_ref(xi, g, *hermegauss(100))
    assert np.abs(value - vx).max() < 0.015, f"S1 is {np.abs(value - vx).max():.3g} from its expectation"
    assert np.abs(slope - sx).max() < 0.05, f"dS1/dxi is {np.abs(slope - sx).max():.3g} from the expectation's"


def check_pore_share(ctx):
    for case, (metric, dims, _soft, _sigma) in CASES.items():
        inp = _flat(ctx, case, "inputs", 3)
        rc, a = inp[:, 2], 0.3 * inp[:, 1]
        # the metric's unit-ball volume (one feature point per cell): P(f0 < r) = 1 - exp(-V r^dims)
        V = {"euclidean": 4 / 3 * np.pi if dims == 3 else np.pi, "manhattan": 4 / 3 if dims == 3 else 2.0,
             "chebyshev": 2.0 ** dims}[metric]
        x, w = leggauss(200)
        if case in U_SHAPE:  # the parabola's transition: density 2s over s in [0, 1], t = rc - a/2 + s a/sqrt(2)
            s = 0.5 * (x + 1.0)
            t = np.maximum(rc[:, None] - 0.5 * a[:, None] + s[None] * a[:, None] / np.sqrt(2.0), 0.0)
            ramp = ((1 - np.exp(-V * t ** dims)) * (w * s)[None]).sum(1)
        else:  # the mean over [rc - a/2, rc + a/2]
            t = np.maximum(rc[:, None] + 0.5 * a[:, None] * x[None], 0.0)
            ramp = ((1 - np.exp(-V * t ** dims)) * w[None]).sum(1) / 2
        ref = np.where(a > 0, ramp, 1 - np.exp(-V * np.maximum(rc, 0) ** dims))
        pore = _flat(ctx, case, "pore")
        assert pore.max() > 0.1, f"{case}: pore share never large"
        assert np.abs(pore - ref).max() < 1e-3, f"{case}: pore share off by {np.abs(pore - ref).max():.3g}"



def _furrow_step(sigma, x, soft, n, k=1.5, s1=1.3, s2=0.8):
    """The widened soft step of a furrow with normal n (N, 3) and its depth factor D, under principal stretches
    (s1, s2) along x and y (furrows.h)."""
    c, s = n[:, 0], n[:, 1]
    lam = np.sqrt((s1 * s1 * c * c + s2 * s2 * s * s) / (c * c + s * s))
    e = lam - 1.0
    D = np.exp(-k * np.clip(e - np.clip(e, -1e-6, 1e-6), -0.5, 1.0))
    return N.soft_step(sigma / D, x, soft / D), D


def check_strain_response(ctx):
    """Each furrow's normal is the difference of its two distances' gradients (Euclidean: (q - p)/|q - p|)."""
    for case in ("euclidean3", "hard2"):
        metric, dims, soft, sigma = CASES[case]
        q = _flat(ctx, case, "q", 3)
        f, v = N.worley(q, JITTER, metric, 3.0, SEED, dims, vectors=True)
        g = -v / f[..., None]
        steps = [_furrow_step(sigma, f[:, i] - f[:, j], soft, g[:, i] - g[:, j]) for i, j in ((2, 1), (1, 0), (3, 1))]
        ref = np.prod([s for s, _ in steps], 0)
        w = np.sum([1 - s for s, _ in steps], 0)
        deff = np.where(w > 0, np.sum([(1 - s) * D for s, D in steps], 0) / np.where(w > 0, w, 1), 1.0)
        got, depth = _flat(ctx, case, "strained"), _flat(ctx, case, "depth_eff")
        bad = (np.abs(got - ref) > (2e-4 if soft > 0 else 0.5)) | (np.abs(depth - deff) > 1e-3)
        assert bad.sum() <= (0 if soft > 0 else 2), f"{case}: the response differs from NumPy at {bad.sum()} pixels"
        assert depth.max() > 1.2 and depth.min() < 0.8, f"{case}: D_eff spans only [{depth.min():.3g}, {depth.max():.3g}]"
        assert np.abs(got - _flat(ctx, case, "cells")).max() > 0.1, f"{case}: widening the furrows changes nothing"


def check_junction_share(ctx):
    """P(f2 - f0 < t) over the ramp, against brute-force Worley at 20000 random points (Euclidean, jitter 0.85)."""
    rng = np.random.default_rng(3)
    for case in ("euclidean3", "hard2"):
        _metric, dims, _soft, _sigma = CASES[case]
        inp = _flat(ctx, case, "inputs", 3)
        rc, a = inp[:, 2], 0.3 * inp[:, 1]
        pick = np.nonzero((rc < 0.3) & (rc > 0.02))[0][::97][:12]
        f = N.worley(rng.uniform(0, 40, (20000, 3)), JITTER, "euclidean", 2.0, SEED, dims)
        x = np.sort(f[:, 2] - f[:, 0])
        share = lambda t: np.searchsorted(x, np.maximum(t, 0.0)) / len(x)  # noqa: E731
        u, w = leggauss(16)
        ref = np.array([(share(rc[i] + 0.5 * a[i] * u) * w).sum() / 2 for i in pick])
        got = _flat(ctx, case, "junction")[pick]
        assert len(pick) >= 8 and ref.max() > 0.15, f"{case}: too few or too small radii"
        assert np.all(np.abs(got - ref) < 0.05 * ref + 0.004), f"{case}: junction share {got} against {ref}"
