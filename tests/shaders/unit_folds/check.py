# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""response.h (physical) and folds.h against rugakit.reference.folds (SciPy, Gauss-Hermite), pixel by pixel."""

from __future__ import annotations

import numpy as np

from rugakit.reference import folds as R

FILM = 0.0002


def _grid(ctx, out):
    return ctx.images[f"grid.{out}"][..., 0].astype(np.float64)


def _coords(shape):
    h, w = shape
    s = (np.arange(w) + 0.5) / w
    t = 1 - (np.arange(h) + 0.5) / h  # bake contract: row 0 at the top is t near 1
    return np.meshgrid(s, t)


def check_profile(ctx):
    y, dy, fd = _grid(ctx, "y"), _grid(ctx, "dy"), _grid(ctx, "fd")
    inp = ctx.images["grid.inputs"].astype(np.float64)
    n, s = inp[..., 0], inp[..., 1]
    S, T = _coords(y.shape)
    assert np.abs(n - (-4 + 8 * S)).max() < 1e-3 and np.abs(s - 0.9 * T).max() < 1e-3, "grid not as laid out"
    ref_y, ref_dy = R.profile(n, s)
    assert np.abs(y - ref_y).max() < 1e-5, f"profile differs by {np.abs(y - ref_y).max():.3g}"
    assert np.abs(dy - ref_dy).max() < 1e-5, f"derivative differs by {np.abs(dy - ref_dy).max():.3g}"
    assert np.abs(dy - fd).max() < 1e-3, "derivative is not the profile's slope (central differences)"
    assert dy.min() > 0, "profile not monotone"


def check_profile_moments(ctx):
    # zero mean, unit variance for Gaussian n at every sharpness; negative skewness growing with s
    prev = 0.0
    for s in (0.0, 0.1, 0.2, 0.3, 0.5, 0.9):
        m, v, sk = R.profile_moments(s)
        assert abs(m) < 1e-9 and abs(v - 1) < 1e-9, f"s {s}: mean {m}, variance {v}"
        assert sk <= prev + 1e-12, f"s {s}: skewness {sk} not decreasing"
        prev = sk
    assert abs(R.profile_moments(0.3)[2] + 0.50) < 0.02  # the value the header and the help quote


def check_mechanics(ctx):
    S, T = _coords(_grid(ctx, "amplitude").shape)
    eps, r = ctx.images["grid.inputs"][..., 2].astype(np.float64), 3.0 * 1000.0 ** T
    lam = np.vectorize(R.wavelength)(FILM, r)
    ecr = np.vectorize(R.critical_strain)(r)
    # the ratio comes from st[1], which carries float rounding (~2e-5): 5e-4 relative
    e_lam = np.abs(_grid(ctx, "wavelength") / lam - 1).max()
    e_cr = np.abs(_grid(ctx, "critical") / ecr - 1).max()
    assert e_lam < 5e-4 and e_cr < 5e-4, f"wavelength off by {e_lam:.2g}, critical strain by {e_cr:.2g} (relative)"
    A = _grid(ctx, "amplitude")
    ref = np.array([[R.inextensible_amplitude(e, FILM, rr)[0] for e, rr in zip(er, rrow)] for er, rrow in zip(eps, r)])
    assert np.all(A[eps <= ecr] == 0), "folds below the critical strain"
    # away from the onset, where A ~ sqrt(eps - eps_cr) magnifies the ratio's rounding
    big = eps > 1.05 * ecr
    rel = np.abs(A / np.where(ref > 0, ref, 1) - 1)
    i = np.unravel_index(np.argmax(np.where(big, rel, 0)), rel.shape)
    err = rel[i]
    print(f"    worst at eps {eps[i]:.4f}, ratio {r[i]:.1f}: {A[i]:.6g} vs {ref[i]:.6g}")
    print(f"    inextensible amplitude vs the exact elliptic integral: max relative error {err:.2e}")
    assert err < 2e-3
    # near onset the classical square-root law h sqrt(eps/eps_cr - 1) (first order in eps - eps_cr, and in
    # eps_cr: the exact length condition carries sqrt(1 - eps_cr), so for film ratios r >= 20, eps_cr <= 0.07)
    near = (eps > ecr) & (eps < 1.1 * ecr) & big & (r >= 20)
    law = FILM * np.sqrt(np.maximum(eps / ecr - 1, 0))
    e_law = np.abs(A[near] / law[near] - 1).max()
    assert near.sum() > 3 and e_law < 0.05, f"{near.sum()} points near onset, off the square-root law by {e_law:.3g}"
    # the Gaussian field's rms (12-point Gauss-Hermite + Newton in the shader) against SciPy's quad, on a
    # subsample of the grid (each reference point is a root of a numerical integral)
    rms = _grid(ctx, "rms")
    sub = np.zeros_like(big)
    sub[::4, ::4] = True
    sub &= big
    ref_rms = np.array([R.gaussian_fold_rms(e, FILM, rr)[0] for e, rr in zip(eps[sub], r[sub])])
    e_rms = np.abs(rms[sub] / ref_rms - 1).max()
    print(f"    Gaussian-field rms vs SciPy: max relative error {e_rms:.2e} over {sub.sum()} points")
    assert e_rms < 0.01, f"rms off the Gaussian arc-length condition by {e_rms:.3g}"
    # ... and the same quadrature's root, converged in NumPy: the shader's fitted start and single Newton step
    # (response.h) reach it to float rounding (the fit alone is 7e-4 off). The ratio r is recovered from the
    # shader's own critical strain (checked above to 5e-4), as st's rounding of r, magnified ~10x near onset,
    # would otherwise dominate: r = 3 (4 eps_cr)^(-3/2); and the rms is compared in units of the shader's own
    # wavelength (rms is linear in it; its ~7e-5 rounding is checked above)
    r_sh = 3.0 * (4.0 * _grid(ctx, "critical")) ** -1.5
    ref_gh = np.array([R.gauss_hermite_fold_rms(e, FILM, rr)[0] / R.wavelength(FILM, rr)
                       for e, rr in zip(eps[sub], r_sh[sub])])
    rel_gh = np.abs(rms[sub] / _grid(ctx, "wavelength")[sub] / ref_gh - 1)
    # float conditioning: 1 - c (c = (1 - eps)/(1 - eps_cr)) carries ~6e-8 / (1 - c) relative rounding, halved in k
    one_minus_c = 1.0 - (1.0 - eps[sub]) / (1.0 - _grid(ctx, "critical")[sub])
    e_gh, e_all = rel_gh[one_minus_c > 1e-2].max(), (rel_gh * one_minus_c).max()
    print(f"    rms vs the converged 12-point root: max relative error {e_gh:.2e} where 1 - c > 0.01, "
          f"max error x (1 - c) {e_all:.2e}")
    assert e_gh < 1e-5 and e_all < 3e-7, f"rms off the converged Gauss-Hermite root by {e_gh:.3g} ({e_all:.3g})"
    e_newton = R.fold_rms_newton_error(np.linspace(0.03, 0.99, 200), R.critical_strain(100.0), steps=1)
    assert e_newton.max() < 1e-6, f"one Newton step from the fitted start leaves {e_newton.max():.2g}"
    # ... which near onset is the sinusoid's A / sqrt(2) (the same first-order law)
    n2 = near & sub | near
    assert np.abs(rms[n2] / (A[n2] / np.sqrt(2)) - 1).max() < 0.05


def check_finite_strain(ctx):
    """finite_strain: the rest-pose wavelength is Jiang et al. 2007's released wavelength times 1 + eps_pre
    (eps_pre = eps_c), and the amplitude scales with it (the length condition at the shorter wavelength)."""
    S, T = _coords(_grid(ctx, "rms").shape)
    r_sh = 3.0 * (4.0 * _grid(ctx, "critical")) ** -1.5  # r as the shader saw it (see check_mechanics)
    eps = ctx.images["grid.inputs"][..., 2].astype(np.float64)
    eps_c = eps / (1.0 - eps)
    lam = _grid(ctx, "finite_wavelength")
    ref = np.vectorize(R.jiang_rest_wavelength)(FILM, r_sh, eps_c)
    e_lam = np.abs(lam / ref - 1).max()
    shift = (1 - lam / _grid(ctx, "wavelength"))[eps > 0.28].min()
    print(f"    finite-strain rest wavelength vs Jiang et al.: max relative error {e_lam:.2e}; "
          f"shorter by >= {shift:.1%} past 28 % shortening")
    assert e_lam < 2e-4, f"finite-strain wavelength off Jiang et al. 2007 by {e_lam:.3g}"
    rms, frms = _grid(ctx, "rms"), _grid(ctx, "finite_rms")
    on = rms > 0
    assert np.array_equal(frms > 0, on), "finite strain moved the critical strain"
    ratio = frms[on] / rms[on] / (lam[on] / _grid(ctx, "wavelength")[on])
    assert np.abs(ratio - 1).max() < 1e-4, f"amplitude not scaled with the wavelength ({np.abs(ratio - 1).max():.3g})"


def check_sharpness(ctx):
    eps = ctx.images["grid.inputs"][..., 2].astype(np.float64)
    t = np.clip((eps - 0.05) / 0.2, 0, 1)
    ref = 0.3 * t * t * (3 - 2 * t)
    assert np.abs(_grid(ctx, "sharp") - ref).max() < 1e-6
