# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""The proofs for fold localisation (period doubling: include/ruga/noise/folds.h, gabor.h), as numbers.

The plane (scenes/compress_sweep.usda) is 0.2 m in rest length over st in [0, 1]; frame k is shortened along x by
COMPRESS_SWEEP[k - 1] (6: 10 %, 7: 20 %, 8: 30 %, 9: 40 %). References: the square-root growth of the
subharmonic past its onset (Brau et al. 2011) written here, the film formulas of rugakit.reference.folds, and
measurements made here with NumPy on the baked heights.
"""

from __future__ import annotations

import numpy as np

from rugakit.reference import folds as R
from rugakit.contract.presets import load_presets
from rugakit.reference.motions import COMPRESS_SWEEP, SWEEP_SIDE

P = load_presets()["skin_elbow"]["ruga_wrinkles"]
H, RATIO = P["film_thickness"], P["stiffness_ratio"]
LAM = R.wavelength(H, RATIO)
ONSET = 0.2


def _h(ctx, name):
    return ctx.images[f"{name}.height"][..., 0].astype(np.float64)


def _beta(eps, localisation=1.0):
    """The subharmonic's amplitude share: a supercritical (square-root) growth past the onset."""
    return localisation * np.sqrt(max(eps / ONSET - 1.0, 0.0))


def _spectrum(h):
    """Power across the folds (rows' FFTs along x averaged), frequency in units of 1/lambda. No taper: a band's
    share is then the share of the image's variance (Parseval); a Hann taper would weight the centre columns,
    whose variance differs from the edges' on a patch of 50 wavelengths (the subharmonic has half the kernels:
    its local variance fluctuates more), and the bands here are wide enough for the leakage not to matter."""
    n = h.shape[1]
    F = np.abs(np.fft.rfft(h - h.mean(), axis=1)) ** 2
    return np.fft.rfftfreq(n, d=SWEEP_SIDE / n) * LAM, F.mean(axis=0)


def check_unchanged_up_to_the_onset(ctx):
    for out in ("height", "height_gradient"):
        a, b = ctx.images[f"loc0_6.{out}"], ctx.images[f"loc1_6.{out}"]
        assert np.array_equal(a, b), f"10 %: {out} changed below the onset"
    # at the onset itself (20 %, to float rounding of the strain) the subharmonic starts from 0: continuous
    a, b = _h(ctx, "loc0_7"), _h(ctx, "loc1_7")
    d = np.abs(a - b).max() / np.abs(a).max()
    print(f"    at the onset: largest change {d:.2g} of the height")
    assert d < 0.01, f"20 %: the folds changed by {d:.3g} of their height at the onset"
    for k in (8, 9):
        assert not np.array_equal(_h(ctx, f"loc0_{k}"), _h(ctx, f"loc1_{k}")), "no localisation past the onset"


def check_subharmonic_grows_as_the_square_root(ctx):
    """Share of the power across the folds in the subharmonic band (0.2-0.75 of the fold frequency) against
    beta^2 / (1 + beta^2). The plain field has no component there, only the skirt of its phase's wander (a
    phasor field's spectrum is a sinusoid's line broadened by the phase's drift along and across the crests):
    measured 3 % of the power, bounded at 5 %."""
    rows = []
    for k in (8, 9):
        e = COMPRESS_SWEEP[k - 1]
        shares = []
        for l in (0, 1):
            f, p = _spectrum(_h(ctx, f"lin{l}_{k}"))
            sub, tot = p[(f > 0.2) & (f < 0.75)].sum(), p[(f > 0.2) & (f < 1.6)].sum()
            shares.append(sub / tot)
        b = _beta(e)
        rows.append((e, shares[0], shares[1], b * b / (1 + b * b)))
    print("    subharmonic power share (without / with localisation / beta^2 / (1 + beta^2)): "
          + ", ".join(f"{e:.0%}: {s0:.3f} / {s1:.3f} / {w:.3f}" for e, s0, s1, w in rows))
    for e, s0, s1, w in rows:
        assert s0 < 0.05, f"{e:.0%}: the plain folds have {s0:.3f} of their power at half the frequency"
        assert abs(s1 - w) < 0.02, f"{e:.0%}: subharmonic share {s1:.3f}, the square-root growth gives {w:.3f}"


def _segments(row):
    """Split one profile at its crests (local maxima); per segment: the valley depth (crest mean minus the
    minimum) and the index range."""
    d = np.diff(row)
    crest = np.nonzero((d[:-1] > 0) & (d[1:] <= 0))[0] + 1
    return [(0.5 * (row[a] + row[b]) - row[a:b + 1].min(), a, b) for a, b in zip(crest[:-1], crest[1:])]


def _deep_share(h, e, px):
    """Share of the excess length (arc minus span, per crest-to-crest segment) taken by the deepest quarter of
    the valleys, rows pooled; and the mean ratio of adjacent valley depths (deeper over shallower)."""
    excess, depth, alt = [], [], []
    for row in h:
        segs = _segments(row)
        for dep, a, b in segs:
            seg = row[a:b + 1]
            arc = np.sqrt(((1 - e) * px) ** 2 + np.diff(seg) ** 2).sum()
            excess.append(arc - (1 - e) * px * (b - a))
            depth.append(dep)
        ds = [s[0] for s in segs]
        alt += [max(x, y) / max(min(x, y), 1e-12) for x, y in zip(ds[:-1], ds[1:])]
    excess, depth = np.array(excess), np.array(depth)
    deep = depth >= np.percentile(depth, 75)
    return excess[deep].sum() / excess.sum(), float(np.median(alt))


def check_deepest_folds_take_the_length(ctx):
    px = SWEEP_SIDE / 512
    gains = []
    for k in (8, 9):
        e = COMPRESS_SWEEP[k - 1]
        s0, a0 = _deep_share(_h(ctx, f"loc0_{k}"), e, px)
        s1, a1 = _deep_share(_h(ctx, f"loc1_{k}"), e, px)
        arc0, arc = (np.sqrt(((1 - e) * px) ** 2 + np.diff(hh, axis=1) ** 2).sum(axis=1).mean() / (px * (hh.shape[1] - 1))
                     for hh in (_h(ctx, f"loc0_{k}"), _h(ctx, f"loc1_{k}")))
        print(f"    {e:.0%}: deepest quarter of the valleys takes {s0:.1%} of the excess length without, {s1:.1%} with "
              f"localisation; adjacent valleys' depth ratio (median) {a0:.2f} -> {a1:.2f}; arc / rest {arc0:.3f} -> "
              f"{arc:.3f}")
        # the amplitude gain keeps the length taken up: without it the subharmonic's gentler slopes would lose
        # (1 + beta^2 / 4) / (1 + beta^2) of the slope variance (5 % of the arc at 40 %)
        assert arc > arc0 - 0.02, f"{e:.0%}: the localised folds take up {arc:.3f} against {arc0:.3f}"
        assert s1 > s0 + 0.01, f"{e:.0%}: the deepest folds' share {s1:.3f} did not grow (was {s0:.3f})"
        assert a1 > a0, f"{e:.0%}: adjacent valleys are not more unequal ({a1:.2f} vs {a0:.2f})"
        assert abs(arc - 1) < 0.10, f"{e:.0%}: the localised folds take up {arc:.3f} of the rest length"
        gains.append(s1 - s0)
    assert gains[1] > gains[0], f"the deepest folds' gain does not grow with the compression ({gains})"


def check_gradient_is_the_heights(ctx):
    """With the subharmonic and the crease profile at 40 %, on 0.2 mm pixels; both phasors' vortices (under 1 %
    of the pixels, far below a pixel across) set aside from the correlation."""
    R.assert_st_gradient(_h(ctx, "grad1_9"), ctx.images["grad1_9.height_gradient"].astype(np.float64),
                         vortex_share=0.01)


def check_footprint_filter(ctx):
    R.assert_filter_fades(_h(ctx, "alias_filtered"), _h(ctx, "alias_unfiltered"), 0.4, H, RATIO)
