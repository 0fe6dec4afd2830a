# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""worley.h against rugakit.reference.noise.worley (same hash, same feature points, brute force over a cube of cells
that worley.h's bound proves sufficient), and the cases where a 3x3x3 / 3x3 search is wrong."""

from __future__ import annotations

import numpy as np

from rugakit.reference import noise as N

TOL = 1e-5
# Cycles' OSL pow is a fast approximation: 1.2e-5 relative error, measured (pow(x, 0.75) and pow(x, 4/3) over
# [0.001, 3] against NumPy). Minkowski distances compound two of them, so they get a relative term on top.
POW_RTOL = 3e-5
METRIC_IDS = {m: i for i, m in enumerate(N.METRICS)}
BAKES = {  # name -> (metric, exponent, jitter, seed)
    "euclidean": ("euclidean", 3.0, 1.0, 0), "squared": ("squared", 3.0, 1.0, 0),
    "manhattan": ("manhattan", 3.0, 1.0, 0), "chebyshev": ("chebyshev", 3.0, 1.0, 0),
    "minkowski3": ("minkowski", 3.0, 1.0, 0), "minkowski075": ("minkowski", 0.75, 1.0, 0),
    "jitter05": ("euclidean", 3.0, 0.5, 0), "seed7": ("euclidean", 3.0, 1.0, 7),
}
# probe column -> (dims where the 3x3x3 / 3x3 search fails, metric, exponent)
PROBES = [(3, "euclidean", 2.0), (2, "euclidean", 2.0), (3, "manhattan", 1.0), (2, "chebyshev", 1.0),
          (3, "minkowski", 0.75)]


def _get(ctx, name, dims):
    q = ctx.images[f"{name}.q"].reshape(-1, 3).astype(np.float64)
    a = ctx.images[f"{name}.fa{dims}"].reshape(-1, 3).astype(np.float64)
    b = ctx.images[f"{name}.fb{dims}"].reshape(-1, 3).astype(np.float64)
    return q, np.c_[a, b[:, 0]], b[:, 1], b[:, 2]


def check_every_metric_matches_numpy(ctx):
    misses = {}
    for name, (metric, ex, jitter, seed) in BAKES.items():
        for dims in (3, 2):
            q, f, mid, _ = _get(ctx, name, dims)
            assert np.all(mid == METRIC_IDS[metric]), f"{name}: the shader used metric id {mid[0]}"
            ref = N.worley(q, jitter, metric, ex, seed, dims)
            assert np.all(np.diff(f, axis=1) >= 0), f"{name} {dims}D: f0..f3 not sorted"
            tol = TOL + (POW_RTOL * np.abs(ref) if metric == "minkowski" else 0.0)
            err = np.abs(f - ref).max()
            assert np.all(np.abs(f - ref) <= tol), f"{name} {dims}D: max |f - NumPy| = {err:.3g} (tolerance {TOL})"
            win = N.worley(q, jitter, metric, ex, seed, dims, radius=1)
            misses[(name, dims)] = float((np.abs(win[:, 3] - ref[:, 3]) > TOL).mean())
            print(f"  {name:13s} {dims}D: max error {err:.2g} over {len(q)} points; a 3^{dims} search would get "
                  f"f3 wrong at {100 * misses[(name, dims)]:.2f}% of them")
    # the random points alone already show a plain 3x3 search is not enough
    assert misses[("manhattan", 3)] > 0 and misses[("euclidean", 2)] > 0


def check_gradients_match_finite_differences(ctx):
    """ruga_metric_gradient of the nearest and fourth-nearest feature points (the analytic derivatives the
    microstructure uses instead of dual arithmetic) against central differences of the NumPy brute force,
    at the test points where the differences are smooth: both one-sided differences agree,
    i.e. no Voronoi boundary or metric kink within the step."""
    for name, (metric, ex, jitter, seed) in BAKES.items():
        q, _, _, _ = _get(ctx, name, 3)
        q = q[:600]
        got = {k: ctx.images[f"{name}.{g}"].reshape(-1, 3)[:600].astype(np.float64) for k, g in ((0, "g0"), (3, "g3"))}
        f = N.worley(q, jitter, metric, ex, seed, 3)
        fd = np.zeros((len(q), 4, 3))
        smooth = np.ones((len(q), 4), bool)
        for i in range(3):
            # perturbed points exact in float32, as the shader sees them; steps measured after rounding
            qp, qm = q.copy(), q.copy()
            qp[:, i] = (q[:, i] + 1e-3).astype(np.float32)
            qm[:, i] = (q[:, i] - 1e-3).astype(np.float32)
            fp, fm = N.worley(qp, jitter, metric, ex, seed, 3), N.worley(qm, jitter, metric, ex, seed, 3)
            hp, hm = (qp[:, i] - q[:, i])[:, None], (q[:, i] - qm[:, i])[:, None]
            fwd, bwd = (fp - f) / hp, (f - fm) / hm
            fd[:, :, i] = (fp - fm) / (hp + hm)
            smooth &= np.abs(fwd - bwd) < 2e-2 * (1 + np.abs(fd[:, :, i]))
        for k, g in got.items():
            ok = smooth[:, k]
            err = np.abs(g[ok] - fd[ok, k]).max(1) / (1 + np.abs(fd[ok, k]).max(1))
            print(f"  {name:13s} grad f{k}: max error {err.max():.2g} at {ok.sum()} smooth points")
            assert ok.sum() > 0.5 * len(q), f"{name}: too few smooth points ({ok.sum()})"
            assert err.max() < 2e-2, f"{name}: gradient of f{k} differs from central differences by {err.max():.3g}"


def check_inputs_cover_boundaries_and_signs(ctx):
    q, _, _, _ = _get(ctx, "euclidean", 3)
    on_lattice = (q * 4 == np.round(q * 4)).all(1)
    assert on_lattice.sum() > 100 and (q == np.round(q)).all(1).any(), "no points on cell faces/corners"
    assert q.min() < -15 and q.max() > 15


def check_probes_where_3x3x3_fails(ctx):
    q, _, _, _ = _get(ctx, "probes", 3)
    for c, (dims, metric, ex) in enumerate(PROBES):
        _, f, mid, got_ex = _get(ctx, "probes", dims)
        assert mid[c] == METRIC_IDS[metric], f"probe {c}: metric id {mid[c]}"
        assert metric != "minkowski" or got_ex[c] == np.float32(ex), f"probe {c}: exponent {got_ex[c]}"
        ref = N.worley(q[c:c + 1], 1.0, metric, ex, 0, dims)[0]
        win = N.worley(q[c:c + 1], 1.0, metric, ex, 0, dims, radius=1)[0]
        wrong = np.abs(win - ref) > 1e-3
        assert wrong[3], f"probe {c}: a 3^{dims} search is right there; the probe shows nothing"
        err = np.abs(f[c] - ref).max()
        tol = TOL + (POW_RTOL * np.abs(ref).max() if metric == "minkowski" else 0.0)
        print(f"  probe {c} ({dims}D {metric}): 3^{dims} search f = {np.round(win, 4)}, exact {np.round(ref, 4)}, "
              f"shader {np.round(f[c], 4)} (error {err:.2g})")
        assert err < tol, f"probe {c}: shader f differs from brute force by {err:.3g}"


def check_seed_and_jitter_change_the_points(ctx):
    _, a, _, _ = _get(ctx, "euclidean", 3)
    _, b, _, _ = _get(ctx, "seed7", 3)
    _, j, _, _ = _get(ctx, "jitter05", 3)
    assert np.abs(a - b).max() > 0.1 and np.abs(a - j).max() > 0.1
    # jitter 0.5 keeps points within [c + 1/4, c + 3/4]: f0 <= sqrt(3) * 3/4
    assert j[:, 0].max() <= np.sqrt(3) * 0.75 + 1e-6
