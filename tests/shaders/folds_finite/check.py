# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""The proofs for the finite-strain wavelength (include/ruga/response/film.h, (5)-(6)), as numbers.

The plane (scenes/compress_sweep.usda) is 0.2 m in rest length over st in [0, 1]; frame k is shortened along x by
COMPRESS_SWEEP[k - 1]. The reference is Jiang et al. 2007's released wavelength carried back to the rest pose
(rugakit.reference.folds.jiang_rest_wavelength), not the shader's code; the wavelength is measured from the power
spectrum across the folds, as tests/shaders/folds does, and compared as the ratio of the finite-strain bake to the
small-strain bake of the same frame and seed (the spectral estimator's own bias, +1.5 % in tests/shaders/folds,
cancels in the ratio).
"""

from __future__ import annotations

import numpy as np

from rugakit.reference import folds as R
from rugakit.contract.presets import load_presets
from rugakit.reference.motions import COMPRESS_SWEEP, SWEEP_SIDE

P = load_presets()["skin_elbow"]["ruga_wrinkles"]
H, RATIO = P["film_thickness"], P["stiffness_ratio"]
LAM0 = R.wavelength(H, RATIO)
FRAMES = (6, 8, 9)


def _h(ctx, name):
    return ctx.images[f"{name}.height"][..., 0].astype(np.float64)


def _centroid_frequency(h, length):
    """Power-weighted mean frequency (cycles per rest unit) across the folds (along x, rows averaged, Hann window,
    4x zero padding) within 0.6-1.6 of the small-strain frequency: the centre of the fold spectrum."""
    n = h.shape[1]
    F = np.abs(np.fft.rfft((h - h.mean()) * np.hanning(n)[None, :], n=4 * n, axis=1)) ** 2
    k = np.fft.rfftfreq(4 * n, d=length / n)
    p = F.mean(axis=0)
    band = (k > 0.6 / LAM0) & (k < 1.6 / LAM0)
    return float((k[band] * p[band]).sum() / p[band].sum())


def check_wavelength_follows_jiang(ctx):
    rows = []
    for k in FRAMES:
        e = COMPRESS_SWEEP[k - 1]
        eps_c = e / (1.0 - e)
        assert abs(ctx.images[f"on{k}.compression"][..., 0].mean() - eps_c) < 1e-3 * eps_c
        f_off = _centroid_frequency(_h(ctx, f"off{k}"), SWEEP_SIDE)
        f_on = _centroid_frequency(_h(ctx, f"on{k}"), SWEEP_SIDE)
        got = f_off / f_on  # lambda_on / lambda_off
        want = float(R.jiang_rest_wavelength(H, RATIO, eps_c) / LAM0)
        rows.append((e, got, want, 1.0 / f_on))
    print("    rest wavelength, finite over small strain (measured / Jiang et al.): "
          + ", ".join(f"{e:.0%}: {g:.4f} / {w:.4f} ({lam * 1e3:.3f} mm)" for e, g, w, lam in rows))
    for e, g, w, _ in rows:
        assert abs(g / w - 1) < 0.005, f"{e:.0%}: wavelength ratio {g:.4f}, Jiang et al. 2007 gives {w:.4f}"
    # the effect is resolved: at 40 % the shift (5.2 %) is ten times the tolerance
    assert rows[-1][2] < 0.95


def check_anchored(ctx):
    """The impulses do not move with the strain: the finite-strain pattern is the small-strain one with its
    carrier contracted, so the two stay correlated over a kernel (their phases part by 2 pi (f_on - f_off) |x|
    within a kernel's radius only), strongly at 10 %, less as the contraction grows."""
    for k in FRAMES:
        a, b = _h(ctx, f"off{k}"), _h(ctx, f"on{k}")
        r = np.corrcoef(a.ravel(), b.ravel())[0, 1]
        e = COMPRESS_SWEEP[k - 1]
        print(f"    {e:.0%}: correlation of the finite-strain and small-strain folds {r:.3f}")
        if e <= 0.1:
            assert r > 0.9, f"{e:.0%}: the folds moved ({r:.3f})"
        assert r > 0.3, f"{e:.0%}: not the same pattern ({r:.3f})"


def _inside(a):
    """The compressed inside of the bend: st columns near s = 0 and s = 1 (two strips, not joined)."""
    w = a.shape[1]
    return [a[:, 1:w // 8], a[:, w - w // 8:-1]]


def check_seamless_on_the_curved_field(ctx):
    """The elbow's compression varies along and across the bend: the finite-strain folds have no more jumps
    between neighbouring pixels than the small-strain ones (a sheared phase would add seams), and their analytic
    gradient is still the height's (the omitted |grad f| term is small; the phasor's vortices, under 1 % of the
    pixels, set aside from the correlation)."""
    comp = ctx.images["on_elbow25.compression"][..., 0]
    inside = np.concatenate([c.ravel() for c in _inside(comp)])
    print(f"    elbow 25: compression inside {inside.min():.3f}-{inside.max():.3f}")
    assert inside.max() - inside.min() > 0.05, "the compression field should vary"
    jumps = {}
    for m in ("off", "on"):
        h = _h(ctx, f"{m}_elbow25")
        d = np.concatenate([np.abs(np.diff(s, axis=ax)).ravel() for s in _inside(h) for ax in (0, 1)])
        jumps[m] = np.percentile(d, 99.9) / h.std()
    print(f"    99.9th-percentile neighbour jump / std: small strain {jumps['off']:.3f}, finite {jumps['on']:.3f}")
    assert jumps["on"] < 1.1 * jumps["off"], "the finite-strain folds have seams the small-strain ones do not"
    # the analytic gradient against central differences: across the crests (d/dt, the axial direction) and as
    # the gradient vector's relative error, for both; the finite-strain one leaves out the carrier's own slope
    # |grad f| (response.h): it may not be worse than the small-strain one's (which leaves out the direction
    # field's) by more than a little. (d/ds runs along the crests: a small, noisy signal on its own.)
    errs = {}
    for m in ("off", "on"):
        h = _h(ctx, f"{m}_elbow25")
        g = ctx.images[f"{m}_elbow25.height_gradient"].astype(np.float64)
        n, w = h.shape
        e_num, e_den, corr = [], [], []
        for sl in (slice(2, w // 8 - 1), slice(w - w // 8 + 1, w - 2)):
            dhds = (h[2:-2, sl.start + 1:sl.stop + 1] - h[2:-2, sl.start - 1:sl.stop - 1]) * (w / 2.0)
            dhdt = -(h[3:-1, sl] - h[1:-3, sl]) * (n / 2.0)
            gs, gt = g[2:-2, sl, 0], g[2:-2, sl, 1]
            e_num.append(np.hypot(gs - dhds, gt - dhdt).ravel())
            e_den.append(np.hypot(dhds, dhdt).ravel())
            keep = R.vortex_keep(gt, dhdt, 0.01, m)  # the phasor's vortex cores, far below a pixel
            corr.append(np.corrcoef(gt[keep], dhdt[keep])[0, 1])
        errs[m] = (np.median(np.concatenate(e_num)) / np.median(np.concatenate(e_den)), min(corr))
        print(f"    elbow 25, {m}: d/dt correlation {errs[m][1]:.4f}, gradient median relative error {errs[m][0]:.4f}")
    assert errs["on"][1] > 0.99, f"d/dt: analytic gradient off the height's on the curved field ({errs['on'][1]:.4f})"
    assert errs["on"][0] < 1.2 * errs["off"][0] + 0.01, f"gradient error {errs['on'][0]:.4f} vs {errs['off'][0]:.4f}"


def check_smooth_in_time(ctx):
    """As tests/shaders/wrinkles' physical mode: no frame changes by more than a quarter of the folds' height,
    the 2nd difference bounded where the folds already stood (at the critical strain the sqrt growth starts from
    0), the crests in place (frames correlated)."""
    h12, h13, h14 = (_h(ctx, f"on_elbow{f}") for f in (12, 13, 14))
    scale = float(R.gaussian_fold_rms(0.2, H, RATIO)[0])  # rms at full_compression
    d1, d2 = h13 - h12, h14 - h13
    step = max(np.abs(d1).max(), np.abs(d2).max())
    folded = np.abs(h12) > 0.05 * scale
    step_f = max(np.abs(d1[folded]).max(), np.abs(d2[folded]).max())
    curvature = np.abs(d2 - d1)[folded].max()
    mask = np.abs(h14) > 0.2 * scale
    r = np.corrcoef(h13[mask], h14[mask])[0, 1]
    print(f"    frames 12-14: step {step / np.abs(h14).max():.3f} of the height, 2nd difference {curvature / step_f:.3f} "
          f"of the step where folded at frame 12, correlation {r:.3f}")
    assert 0 < step < 0.25 * np.abs(h14).max() and folded.sum() > 100
    assert curvature < 0.5 * step_f and mask.sum() > 100 and r > 0.95
