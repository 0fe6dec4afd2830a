# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""phasor.h and response.h (7) against rugakit.reference.folds (NumPy series, SciPy quadrature), pixel by pixel; the
field's sign invariance, gradient and envelope."""

from __future__ import annotations

import numpy as np

from rugakit.reference import folds as R

ECR = R.critical_strain(100.0)


def _img(ctx, name, out):
    return ctx.images[f"{name}.{out}"][..., 0].astype(np.float64)


def _coords(ctx, name):
    """(s, t) as the shader saw them (a bake's shading points sit within a thousandth of a pixel of the centres)."""
    st = ctx.images[f"{name}.coord"].astype(np.float64)
    return st[..., 0], st[..., 1]


def check_profile_and_its_filtering(ctx):
    for name, gain in (("profile_1", 1.0), ("profile_half", 0.5)):
        v, dv, fd = (_img(ctx, name, o) for o in ("value", "deriv", "fd"))
        S, T = _coords(ctx, name)
        phi, r = np.pi * (2 * S - 1), 0.5 * T
        ref = np.array([R.phasor_profile(phi[i], r[i, 0], gain) for i in range(v.shape[0])])
        err = np.abs(v - ref).max()
        assert err < 2e-5, f"{name}: profile differs from the series by {err:.3g}"
        assert np.abs(dv - fd).max() < 2e-3 * max(np.abs(fd).max(), 1.0), f"{name}: derivative is not the slope"
        # the variance the filter removes: 1 - Var(filtered profile) (the unfiltered has unit variance), and the
        # removed harmonics' mean n^2, written from the series
        for i in (0, v.shape[0] // 2, v.shape[0] - 1):
            rr = r[i, 0]  # the profile's r at column 0, where removed is read
            want = 1.0 - R.phasor_profile(np.linspace(0, 2 * np.pi, 4096, endpoint=False), rr, gain).var()
            got = _img(ctx, name, "removed")[i, 0]
            assert abs(got - want) < 1e-5, f"{name}, r {rr:.3f}: removed {got:.6f}, the series says {want:.6f}"
            n = np.arange(1, 5)
            w = rr ** (2 * (n - 1.0)) * (1 - gain ** (2.0 * n * n))
            want_n2 = (n * n * w).sum() / w.sum() if w.sum() > 0 else 1.0
            assert abs(_img(ctx, name, "n2")[i, 0] - want_n2) < 1e-4 * want_n2, f"{name}: removed harmonics' n^2"


def check_length_condition(ctx):
    """response.h (7): the rms height against SciPy's quadrature and brentq, within the 1.1 % the header states
    for its 8-node midpoint rule; 0 up to the critical strain."""
    rms = _img(ctx, "profile_1", "rms")
    S, T = _coords(ctx, "profile_1")
    worst = 0.0
    for i in range(0, rms.shape[0], 7):
        eps = 0.45 * S[i]
        ref = R.profile_fold_rms(eps, 0.0002, 100.0, T[i, 0] * 0.5)
        live = eps > ECR + 1e-3
        assert np.all(rms[i][eps < ECR - 1e-3] == 0), "folds below the critical strain"
        worst = max(worst, float(np.abs(rms[i][live] / ref[live] - 1).max()))
    print(f"    length condition: worst relative error {worst:.4f} over r in [0, 0.5], shortening up to 45 %")
    assert worst < 0.012, f"the length condition's rms is {worst:.1%} off SciPy's"


def check_crease_schedule(ctx):
    got = _img(ctx, "profile_1", "ratio")[0]
    S, _ = _coords(ctx, "profile_1")
    want = R.crease_ratio(0.45 * S[0], ECR, 0.35, 0.25)
    assert np.abs(got - want).max() < 1e-5, f"crease ratio differs by {np.abs(got - want).max():.3g}"


def check_field_sign_invariance_and_gradient(ctx):
    for name in ("f3", "f2", "f3b", "f2b"):
        v, fl = _img(ctx, name, "value"), _img(ctx, name, "flipped")
        assert v.std() > 0.5, f"{name}: no field (std {v.std():.3f})"
        d = np.abs(v - fl).max()
        assert d < 1e-4 * np.abs(v).max(), f"{name}: the direction's sign changes the height by {d:.3g}"
        g = ctx.images[f"{name}.grad"][..., :2].astype(np.float64)
        fd = ctx.images[f"{name}.fdgrad"][..., :2].astype(np.float64)
        err = np.linalg.norm(g - fd, axis=-1) / np.sqrt((fd ** 2).sum(-1).mean())
        print(f"    {name}: gradient error / rms slope: median {np.median(err):.2e}, 99.9 % {np.quantile(err, 0.999):.2e}")
        assert np.median(err) < 1e-3 and np.quantile(err, 0.999) < 0.05, f"{name}: analytic gradient off"


def check_envelope(ctx):
    """Without the subharmonic the fold band's envelope is nearly constant (a Gabor sum's is Rayleigh: 0.52)."""
    for name in ("f3", "f2"):
        cv = R.envelope_cv(_img(ctx, name, "value"))
        print(f"    {name}: envelope coefficient of variation {cv:.3f}")
        assert cv < 0.3, f"{name}: envelope coefficient of variation {cv:.3f}"
