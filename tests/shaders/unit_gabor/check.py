# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""gabor.h: properties checked against their definitions (no stored outputs)."""

from __future__ import annotations

import numpy as np

FREQ = 200.0
ANGLE = 0.5


def check_sign_invariance(ctx):
    """d and -d give the same pattern (with the curvature negated too: d, kappa -> -d, -kappa)."""
    for n in ("g3", "g2", "g3c", "g2c", "g3b", "g2b"):
        v, f = ctx.images[f"{n}.value"], ctx.images[f"{n}.flipped"]
        # equal up to the rounding of cos(-x) vs cos(x) in the renderer's math library
        assert np.abs(v - f).max() < 1e-5, f"{n}: d and -d give different patterns (max {np.abs(v - f).max():.3g})"


def check_gradient(ctx):
    # g3b, g2b: the curved carrier on a turning field, the finite differences re-evaluating the field (the rings'
    # centre fixed): the gradient d holds there
    for n, dims in (("g3", 3), ("g2", 2), ("g3c", 3), ("g2c", 2), ("g3b", 3), ("g2b", 2)):
        g = ctx.images[f"{n}.grad"].reshape(-1, 3)[:, :dims].astype(np.float64)
        fd = ctx.images[f"{n}.fd"].reshape(-1, 3)[:, :dims].astype(np.float64)
        scale = np.abs(fd).max()
        err = np.abs(g - fd).max() / scale
        assert err < 2e-2, f"{n}: analytic gradient differs from central differences by {err:.3g} of its range"
        r = np.corrcoef(g.ravel(), fd.ravel())[0, 1]
        assert r > 0.999, f"{n}: gradient correlation {r:.5f}"


def _half(p, dl):
    """Lag at which the autocorrelation along axis 0 falls below 1/2 (rugakit.reference.folds)."""
    from rugakit.reference.folds import half_correlation_lag

    return half_correlation_lag(p, dl, 0)


def _on_rings(v, arc=0.04):
    """v resampled on rings about the test's RING_CENTRE (radii 0.05-0.08, each over the same arc length, rows along
    the rings), and the arc step."""
    from scipy.ndimage import map_coordinates

    n = v.shape[0]
    rho, u = np.linspace(0.05, 0.08, 60), np.linspace(-0.5 * arc, 0.5 * arc, 400)
    Rr, U = np.meshgrid(rho, u)
    F = U / Rr
    x, y = 0.05 + Rr * np.sin(F), -0.03 + Rr * np.cos(F)
    return map_coordinates(v, [(0.1 - y) / 0.1 * n - 0.5, x / 0.1 * n - 0.5], order=1), u[1] - u[0]


def _on_lines(v, ang, length):
    """v resampled on straight lines of `length` along angle `ang` about the image centre (rows along the lines), and
    the step."""
    from scipy.ndimage import map_coordinates

    n = v.shape[0]
    t, s = np.linspace(-0.5 * length, 0.5 * length, 400), np.linspace(-0.03, 0.03, 60)
    xs = 0.05 + t[:, None] * np.cos(ang) - s[None, :] * np.sin(ang)
    ys = 0.05 + t[:, None] * np.sin(ang) + s[None, :] * np.cos(ang)
    return map_coordinates(v, [(0.1 - ys) / 0.1 * n - 0.5, xs / 0.1 * n - 0.5], order=1), t[1] - t[0]


def check_curved_crests_are_the_rings(ctx):
    """On the field turning about (0.05, -0.03), radii 10-16 wavelengths, the fold presets' kernel (bandwidth 0.3,
    crest 1.25) stays correlated along the rings for at least 0.8 of its length along straight crests (g2f; both
    over 40 mm: a window's own mean removed shortens the measure; measured 0.85), and for 1.2 times (measured 1.35)
    that of the straight carrier on the same field (kappa dropped), whose crests drift off the rings by s^2 kappa / 2."""
    curved = _half(*_on_rings(ctx.images["g2r.value"][..., 0].astype(np.float64))) * FREQ
    straight_on_rings = _half(*_on_rings(ctx.images["g2rs.value"][..., 0].astype(np.float64))) * FREQ
    flat = _half(*_on_lines(ctx.images["g2f.value"][..., 0].astype(np.float64), ANGLE + np.pi / 2, 0.04)) * FREQ
    print(f"    along the crests the correlation halves at (wavelengths): curved carrier on the rings {curved:.2f}, "
          f"straight carrier on the rings {straight_on_rings:.2f}, straight field {flat:.2f}")
    assert curved >= 0.8 * flat, f"curved crests {curved:.2f} vs straight field {flat:.2f} wavelengths"
    assert curved >= 1.2 * straight_on_rings, f"curved {curved:.2f} vs the straight carrier {straight_on_rings:.2f}"


def check_unit_variance_zero_mean(ctx):
    for n in ("g3", "g2", "g3c", "g2c", "g3b", "g2b"):
        v = ctx.images[f"{n}.value"].astype(np.float64)
        assert abs(v.mean()) < 0.1 and abs(v.std() - 1) < 0.15, f"{n}: mean {v.mean():.3f}, std {v.std():.3f}"


def check_spectral_peak_and_direction(ctx):
    # the plane is 0.1 m across: FREQ cycles/m = 20 cycles over the image, along the direction ANGLE
    for n in ("g3", "g2", "g3c", "g2c"):
        v = ctx.images[f"{n}.value"][..., 0].astype(np.float64)
        N = v.shape[0]
        F = np.abs(np.fft.fft2(v - v.mean())) ** 2
        k = np.fft.fftfreq(N, d=0.1 / N)
        kx, ky = np.meshgrid(k, -k)  # image rows go down, y goes up
        m = np.hypot(kx, ky)
        mean_k = (F * m).sum() / F.sum()
        ang = 0.5 * np.arctan2((F * 2 * kx * ky).sum(), (F * (kx * kx - ky * ky)).sum())
        assert abs(mean_k / FREQ - 1) < 0.15, f"{n}: spectral centroid {mean_k:.1f} vs {FREQ}"
        proj = np.array([np.cos(ANGLE), np.sin(ANGLE)])
        if n in ("g3", "g3c"):  # the 3D direction (cos, sin, 0.3) normalised projects onto the plane with angle ANGLE
            pass
        d = np.degrees(abs((ang - ANGLE + np.pi / 2) % np.pi - np.pi / 2))
        assert d < 5, f"{n}: spectrum oriented at {np.degrees(ang):.1f} deg, expected {np.degrees(ANGLE):.1f}"
        del proj


def _along_crest_half(v, ang):
    """Lag (metres) at which the autocorrelation along the crest direction (perpendicular to ANGLE) falls to
    one half: the 2D autocorrelation (Wiener-Khinchin, zero-padded) divided by the overlap count (unbiased),
    sampled along that line."""
    N = v.shape[0]
    F = np.fft.fft2(v - v.mean(), s=(2 * N, 2 * N))
    ac = np.fft.ifft2(np.abs(F) ** 2).real
    ones = np.fft.ifft2(np.abs(np.fft.fft2(np.ones_like(v), s=(2 * N, 2 * N))) ** 2).real
    ac = ac / np.maximum(ones, 1.0)
    ac /= ac[0, 0]
    px = 0.1 / N
    t = np.array([-np.sin(ang), np.cos(ang)])  # crest direction, image x right, y up
    for step in range(1, N // 2):
        x, y = step * t
        c, r = int(round(x)) % (2 * N), int(round(-y)) % (2 * N)
        if ac[r, c] < 0.5:
            return step * px
    return N // 2 * px


def check_elongation_along_the_crests(ctx):
    """The header's claim: the along-crest autocorrelation is the kernel's, stretched by L. Reference: the
    windowed kernel's autocorrelation integrated in NumPy (rugakit.reference.folds.kernel_crest_half), 2D variant
    (its direction lies in the plane); one realisation over 20 wavelengths, hence 25%."""
    from rugakit.reference.folds import kernel_crest_half

    for name, L in (("g2", 1.0), ("g2c", 2.5)):
        expect = kernel_crest_half(1.0, L, FREQ)
        got = _along_crest_half(ctx.images[f"{name}.value"][..., 0].astype(np.float64), ANGLE)
        print(f"    crest {L}: along-crest half-correlation {got * FREQ:.2f} wavelengths (kernel: {expect * FREQ:.2f})")
        assert abs(got / expect - 1) < 0.25, f"crest {L}: {got:.4g} m vs {expect:.4g} m"
