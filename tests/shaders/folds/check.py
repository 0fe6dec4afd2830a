# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""Folds that read as folds: the default skin preset's physical response and phasor fold field, as numbers.

The plane (scenes/compress_sweep.usda) is 0.2 m in rest length over st in [0, 1]; frame k is shortened
along x by COMPRESS_SWEEP[k - 1]. References: the film-on-foundation formulas and the phasor profile's length
condition in rugakit.reference.folds (written from Chen & Hutchinson 2004 and the profile's series with SciPy, not from
the shader), and measurements made here with NumPy (the envelope of the fold band: reference.folds.envelope_cv).
"""

from __future__ import annotations

import numpy as np

from rugakit.reference import folds as R
from rugakit.contract.presets import load_presets
from rugakit.reference.motions import COMPRESS_SWEEP, SWEEP_SIDE

P = load_presets()["skin"]["ruga_wrinkles"]
H, RATIO = P["film_thickness"], P["stiffness_ratio"]
LAM, ECR = R.wavelength(H, RATIO), R.critical_strain(RATIO)
CREASE, CREASE_ONSET = P["crease"], 0.35  # the shader's default Crease Onset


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
    assert 0.02 < ECR < 0.03, f"skin's critical shortening {ECR:.4f} is not between the sweep's 2 and 3 %"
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
    """The rms height against sqrt(eps/eps_cr - 1) (one-parameter least squares, R^2 >= 0.95), and against the
    phasor profile's length condition at each frame's crease ratio (reference.folds.profile_fold_rms, SciPy) within 10 %
    (the field's vortex blend and the local wavelength's spread are the difference)."""
    rows = []
    for k, e in _frames(ECR):
        r = float(R.crease_ratio(e, ECR, CREASE_ONSET, CREASE))
        ref = float(R.profile_fold_rms([e], H, RATIO, r)[0])
        rows.append((e, _h(ctx, f"f{k}").std(), np.sqrt(e / ECR - 1.0), ref))
    e, got, x, ref = (np.array(v) for v in zip(*rows))
    a = (got * x).sum() / (x * x).sum()
    r2 = 1.0 - ((got - a * x) ** 2).sum() / ((got - got.mean()) ** 2).sum()
    print("    rms height (um) vs the length condition's: "
          + ", ".join(f"{ee:.0%}: {g * 1e6:.1f}/{w * 1e6:.1f}" for ee, g, w in zip(e, got, ref))
          + f"; square-root law fit {a * 1e6:.1f} um sqrt(eps/eps_cr - 1), R^2 {r2:.4f}")
    assert r2 >= 0.95, f"rms height off the square-root law: R^2 {r2:.3f}"
    for ee, g, w in zip(e, got, ref):
        assert abs(g / w - 1) < 0.10, f"{ee:.0%}: rms {g:.4g} vs the length condition's {w:.4g} ({g / w - 1:+.1%})"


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


def check_envelope_is_nearly_constant(ctx):
    """The fold band's envelope (its analytic signal) at 30 %: coefficient of variation <= 0.25 with the phasor
    field; the Gabor option of the same preset and the artist Gabor skin measured beside it (a narrow-band
    Gaussian field's Rayleigh envelope has 0.52, so the measure must see them well above the phasor's)."""
    cv = R.envelope_cv(_h(ctx, "f8"))
    cv_gabor, cv_artist = R.envelope_cv(_h(ctx, "gabor8")), R.envelope_cv(_h(ctx, "artist8"))
    print(f"    envelope coefficient of variation at 30 %: phasor {cv:.3f}, Gabor option {cv_gabor:.3f}, "
          f"artist Gabor skin {cv_artist:.3f} (Rayleigh 0.523, sinusoid 0)")
    assert cv <= 0.25, f"the phasor folds' envelope varies: coefficient of variation {cv:.3f}"
    assert min(cv_gabor, cv_artist) > 0.4, f"the measure misses the Gabor sums' envelope ({cv_gabor:.3f}, {cv_artist:.3f})"


def check_crests_coherent_along_their_length(ctx):
    base = _h(ctx, "artist8")
    px = SWEEP_SIDE / base.shape[0]
    c_art = _crest_autocorrelation(base)
    half_art = np.argmax(c_art < 0.5) * px / (1 / 250.0)  # the artist skin: omega = 250
    coh_art = _coherence(base)
    for k, e in _frames(0.15):
        h = _h(ctx, f"f{k}")
        c = _crest_autocorrelation(h)
        lag2 = int(round(2 * LAM / px))
        half = np.argmax(c < 0.5) * px / LAM
        coh = _coherence(h)
        print(f"    {e:.0%}: along-crest autocorrelation at 2 wavelengths {c[lag2]:.2f}, halves at {half:.2f} "
              f"wavelengths (the artist Gabor skin: {half_art:.2f}); coherence {coh:.3f} (artist: {coh_art:.3f})")
        assert np.all(c[:lag2 + 1] >= 0.5), f"{e:.0%}: crest autocorrelation below 1/2 within 2 wavelengths"
        assert coh >= coh_art, f"{e:.0%}: coherence {coh:.3f} below the artist skin's {coh_art:.3f}"


def check_profile_sharpens_into_creases(ctx):
    s30 = _skew(_h(ctx, "f8"))
    s3 = _skew(_h(ctx, "f4"))
    print(f"    height skewness: {s3:+.2f} at 3 % (just above eps_cr = {ECR:.1%}), {s30:+.2f} at 30 %")
    assert s30 <= -0.3, f"30 %: skewness {s30:+.2f}, narrow valleys need <= -0.3"
    assert abs(s3) < 0.1, f"3 %: skewness {s3:+.2f}, near-sinusoidal folds expected"


def check_gradient_is_the_heights(ctx):
    """height_gradient (d/ds, d/dt) against central differences of the baked height (st pixel 1/1024), the
    phasor's vortices (under 1 % of the pixels) set aside from the correlation."""
    R.assert_st_gradient(_h(ctx, "f8"), ctx.images["f8.height_gradient"].astype(np.float64), vortex_share=0.01)


def check_footprint_filter(ctx):
    """An 8 x 8 bake spans 25 mm pixels, six wavelengths: the filter fades the folds it cannot resolve. And no
    aliasing: a 16 px bake (12.5 mm pixels) keeps no more than 1.1 x the height variance of the 512 px bake
    box-filtered to 16 px, while the unfiltered 16 px bake (the control) keeps far more."""
    R.assert_filter_fades(_h(ctx, "alias_filtered"), _h(ctx, "alias_unfiltered"), 0.3, H, RATIO)
    ref = R.box_downsample(_h(ctx, "alias512"), 16).var()
    got, raw = _h(ctx, "alias16").var(), _h(ctx, "alias16_unfiltered").var()
    print(f"    16 px height variance {got:.3g} m^2, unfiltered {raw:.3g}; the 512 px bake box-filtered to 16 px "
          f"{ref:.3g}")
    assert got <= 1.1 * ref, f"16 px bake keeps {got / ref:.2f} x the box-filtered variance (aliasing)"
    assert raw > 10 * ref, "the unfiltered control does not alias: the check cannot tell"
    # what the filter removed is handed to the bump-to-roughness: rougher where the folds are filtered out, the
    # base roughness exactly where nothing is
    base = 0.45  # the shader's default Base Roughness
    rough = ctx.images["alias16.roughness"][..., 0]
    raw_rough = ctx.images["alias16_unfiltered.roughness"][..., 0]
    print(f"    16 px roughness: filtered {rough.mean():.3f}, unfiltered {raw_rough.mean():.3f} (base {base})")
    assert np.allclose(raw_rough, base, atol=1e-6), "unfiltered folds changed the roughness"
    assert rough.min() > base + 0.05, f"the filtered-out folds' slopes did not reach the roughness ({rough.min():.3f})"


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
