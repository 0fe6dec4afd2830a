# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""Issue #16's proofs for the physical response and the fold morphology, as numbers.

The plane (scenes/compress_sweep.usda) is 0.2 m in rest length over st in [0, 1]; frame k is shortened
along x by COMPRESS_SWEEP[k - 1]. References: the film-on-foundation formulas in rugakit.folds_ref (written
from Chen & Hutchinson 2004, not from the shader), and measurements made here with NumPy.
"""

from __future__ import annotations

import numpy as np

from rugakit import folds_ref as R
from rugakit.presets import load_presets
from rugakit.scenes import COMPRESS_SWEEP, SWEEP_SIDE

P = load_presets()["skin_elbow"]["ruga_wrinkles"]
H, RATIO = P["film_thickness"], P["stiffness_ratio"]
LAM, ECR = R.wavelength(H, RATIO), R.critical_strain(RATIO)


def _h(ctx, name):
    return ctx.images[f"{name}.height"][..., 0].astype(np.float64)


def _frames(lo=0.0):
    return [(k + 1, e) for k, e in enumerate(COMPRESS_SWEEP) if e > lo]


def _peak_wavelength(h):
    """Wavelength (m) of the peak of the power spectrum across the folds (along x, rows averaged, Hann window,
    4x zero padding: 1.25 cycles/m bins)."""
    n = h.shape[1]
    hc = h - h.mean()
    F = np.abs(np.fft.rfft(hc * np.hanning(n)[None, :], n=4 * n, axis=1)) ** 2
    k = np.fft.rfftfreq(4 * n, d=SWEEP_SIDE / n)
    p = F.mean(axis=0)
    return 1.0 / k[np.argmax(p[1:]) + 1]


def _crest_autocorrelation(h):
    """Autocorrelation along the crests (y, image columns) by lag in pixels, unbiased (overlap-normalised)."""
    n = h.shape[0]
    hc = h - h.mean()
    A = np.fft.fft(hc, 2 * n, axis=0)
    c = np.fft.ifft(np.abs(A) ** 2, axis=0).real[:n].mean(axis=1)
    c /= np.arange(n, 0, -1)
    return c / c[0]


def _coherence(h):
    px = SWEEP_SIDE / h.shape[0]
    gy, gx = np.gradient(h, px)
    w = np.linalg.eigvalsh(np.array([[np.mean(gx * gx), np.mean(gx * gy)], [np.mean(gx * gy), np.mean(gy * gy)]]))
    return (w[1] - w[0]) / (w[1] + w[0])


def _skew(h):
    hc = h - h.mean()
    return float((hc ** 3).mean() / hc.std() ** 3)


def check_no_folds_below_the_critical_strain(ctx):
    assert 0.02 < ECR < 0.03, f"skin_elbow's critical shortening {ECR:.4f} is not between the sweep's 2 and 3 %"
    for k, e in enumerate(COMPRESS_SWEEP):
        h = _h(ctx, f"f{k + 1}")
        if e < ECR:
            assert np.abs(h).max() == 0.0, f"{e:.0%} < eps_cr = {ECR:.3f}: |height| up to {np.abs(h).max():.3g}"
            assert ctx.images[f"f{k + 1}.wrinkle_amount"].max() == 0.0
        else:
            assert h.std() > 0, f"no folds at {e:.0%} > eps_cr"


def check_wavelength_is_the_materials(ctx):
    lams = {e: _peak_wavelength(_h(ctx, f"f{k}")) for k, e in _frames(ECR)}
    print("    peak wavelength (mm) by shortening: " + ", ".join(f"{e:.0%}: {v * 1e3:.3f}" for e, v in lams.items())
          + f"; formula 2 pi h (r/3)^(1/3) = {LAM * 1e3:.3f}")
    v = np.array(list(lams.values()))
    assert v.max() / v.min() - 1 < 0.05, f"wavelength varies by {v.max() / v.min() - 1:.1%} with the compression"
    assert np.abs(v / LAM - 1).max() < 0.05, f"wavelengths {v * 1e3} mm vs the formula's {LAM * 1e3:.3f} mm"


def check_amplitude_square_root_law(ctx):
    rows = []
    for k, e in _frames(ECR):
        law = R.sqrt_law_amplitude(e, H, RATIO) / np.sqrt(2)  # rms of a sinusoid of that amplitude
        got = _h(ctx, f"f{k}").std()
        rows.append((e, got, float(law)))
    print("    rms height (um) vs h sqrt(eps/eps_cr - 1)/sqrt(2): "
          + ", ".join(f"{e:.0%}: {g * 1e6:.1f}/{w * 1e6:.1f}" for e, g, w in rows))
    for e, g, w in rows:
        assert abs(g / w - 1) < 0.10, f"{e:.0%}: rms {g:.4g} vs the square-root law's {w:.4g} ({g / w - 1:+.1%})"


def check_folds_take_up_the_length(ctx):
    """Inextensible regime (eps >= 20 %, >= 8 eps_cr): the mean arc length of the deformed profile along x
    (deformed abscissa (1 - eps) x, the baked height as ordinate) over the rest length."""
    for k, e in _frames(0.15):
        h = _h(ctx, f"f{k}")
        px = SWEEP_SIDE / h.shape[1]
        arc = np.sqrt(((1 - e) * px) ** 2 + np.diff(h, axis=1) ** 2).sum(axis=1).mean()
        ratio = arc / (px * (h.shape[1] - 1))
        print(f"    {e:.0%}: arc length / rest length {ratio:.3f} (the span alone: {1 - e:.2f})")
        assert abs(ratio - 1) < 0.10, f"{e:.0%}: arc length {ratio:.3f} of the rest length"


def check_crests_coherent_along_their_length(ctx):
    base = _h(ctx, "artist8")
    px = SWEEP_SIDE / base.shape[0]
    c_art = _crest_autocorrelation(base)
    half_art = np.argmax(c_art < 0.5) * px / (1 / 250.0)  # today's skin: omega = 250
    coh_art = _coherence(base)
    for k, e in _frames(0.15):
        h = _h(ctx, f"f{k}")
        c = _crest_autocorrelation(h)
        lag2 = int(round(2 * LAM / px))
        half = np.argmax(c < 0.5) * px / LAM
        coh = _coherence(h)
        print(f"    {e:.0%}: along-crest autocorrelation at 2 wavelengths {c[lag2]:.2f}, halves at {half:.2f} "
              f"wavelengths (today's skin: {half_art:.2f}); coherence {coh:.3f} (today's: {coh_art:.3f})")
        assert np.all(c[:lag2 + 1] > 0.5), f"{e:.0%}: crest autocorrelation below 1/2 within 2 wavelengths"
        assert coh >= coh_art, f"{e:.0%}: coherence {coh:.3f} below today's {coh_art:.3f}"


def check_profile_sharpens_into_creases(ctx):
    s30 = _skew(_h(ctx, "f8"))
    s3 = _skew(_h(ctx, "f4"))
    print(f"    height skewness: {s3:+.2f} at 3 % (just above eps_cr = {ECR:.1%}), {s30:+.2f} at 30 %")
    assert s30 <= -0.3, f"30 %: skewness {s30:+.2f}, narrow valleys need <= -0.3"
    assert abs(s3) < 0.1, f"3 %: skewness {s3:+.2f}, near-sinusoidal folds expected"


def check_gradient_is_the_heights(ctx):
    """height_gradient (d/ds, d/dt) against central differences of the baked height (st pixel 1/1024)."""
    R.assert_st_gradient(_h(ctx, "f8"), ctx.images["f8.height_gradient"].astype(np.float64))


def check_footprint_filter(ctx):
    """An 8 x 8 bake spans 25 mm pixels, six wavelengths: the filter fades the folds it cannot resolve."""
    R.assert_filter_fades(_h(ctx, "alias_filtered"), _h(ctx, "alias_unfiltered"), 0.3, H, RATIO)


def check_region_mask(ctx):
    """region = 1: the region material's wavelength (2 pi h (r/3)^(1/3) for h = 0.15 mm, r = 60); region = 0.5:
    the mean of the two fold fields, height and gradient (a constant mask has no slope of its own)."""
    lam1 = R.wavelength(0.00015, 60)
    got = _peak_wavelength(_h(ctx, "region1"))
    print(f"    region 1: peak wavelength {got * 1e3:.3f} mm, formula {lam1 * 1e3:.3f} mm")
    assert abs(got / lam1 - 1) < 0.05
    h0, h1, hm = _h(ctx, "f8"), _h(ctx, "region1"), _h(ctx, "region_half")
    err = np.abs(hm - 0.5 * (h0 + h1)).max() / np.abs(hm).max()
    assert err < 1e-4, f"region 0.5 is not the mean of the two fields (max error {err:.3g} of the range)"
    g0, gm = ctx.images["f8.height_gradient"], ctx.images["region_half.height_gradient"]
    assert np.abs(gm).max() > 0 and not np.allclose(gm, g0), "region 0.5 gradient missing"
    a = ctx.images["region_half.wrinkle_amount"][..., 0]
    assert np.allclose(a, 0.5 * (ctx.images["f8.wrinkle_amount"][..., 0] + ctx.images["region1.wrinkle_amount"][..., 0]),
                       atol=1e-5)
