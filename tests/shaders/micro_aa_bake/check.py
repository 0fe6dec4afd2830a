# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""Antialiasing of ruga_microstructure in bakes (energy above the footprint's Nyquist, mean preserved) and the
far-field mean it fades to (worley.h's Poisson model with the jitter correction) against NumPy."""

from __future__ import annotations

import numpy as np

from rugakit.reference import noise as N

FOOTPRINT_PX = 4.0  # filter_width 8 x the bake's half-pixel differentials
# bake tag -> (footprint in cells, bound on the filtered/hard energy ratio above the footprint's Nyquist,
# bound on the mean's shift as a share of the furrow depth). Measured: ratios 0.079, 0.028, 0; shifts 0.027,
# 0.043 (partly faded: the single-edge model of aastep.h misses the other furrows in the footprint), 0.016.
FOOTPRINTS = {"q": (0.25, 0.15, 0.05), "h": (0.5, 0.06, 0.07), "4": (4.0, 1e-3, 0.05)}
# (metric, exponent, jitter, sigma_t, noise_space) of the fully faded bakes
# (metric, exponent, jitter, sigma_t, noise space, furrow measure)
FAR = [("euclidean", 3.0, 1.0, 0.05, "rest", "difference"), ("manhattan", 3.0, 0.5, 0.1, "rest", "difference"),
       ("chebyshev", 3.0, 1.0, 0.05, "uv", "difference"), ("minkowski", 3.0, 0.75, 0.08, "rest", "difference"),
       ("squared", 3.0, 1.0, 0.1, "uv", "difference"), ("euclidean", 3.0, 0.86, 0.1, "rest", "distance"),
       ("euclidean", 3.0, 1.0, 0.05, "uv", "distance")]
FAR_TOL = {3: 0.03, 2: 0.05}  # worley.h's fit: within 0.015 (3D) and 0.042 (2D), plus NumPy's sampling error


def _h(ctx, name):
    return ctx.images[f"{name}.micro_height"][..., 0].astype(np.float64)


def _band_energy(img, f_lo):
    """Energy of img - mean at radial frequencies in [f_lo, 0.5] cycles per pixel."""
    a = img - img.mean()
    p = np.abs(np.fft.fft2(a)) ** 2 / a.size
    fy = np.fft.fftfreq(a.shape[0])[:, None]
    fx = np.fft.fftfreq(a.shape[1])[None, :]
    k = np.hypot(fx, fy)
    return float(p[(k >= f_lo) & (k <= 0.5)].sum())


def check_energy_above_footprint_nyquist(ctx):
    nyq = 1.0 / (2.0 * FOOTPRINT_PX)
    for tag, (cells, bound, _) in FOOTPRINTS.items():
        aa, hard = _h(ctx, f"aa{tag}"), _h(ctx, f"hard{tag}")
        ea, eh = _band_energy(aa, nyq), _band_energy(hard, nyq)
        ratio = ea / eh
        print(f"  footprint {cells:4} cells: energy above {nyq:.3f} cycles/px, filtered / hard = {ratio:.3g} "
              f"(bound {bound:g}; std {aa.std():.3g} vs {hard.std():.3g} m)")
        assert eh > 0 and ratio <= bound, f"footprint {cells}: filtered keeps {ratio:.3g} of the hard energy"


def check_mean_preserved(ctx):
    amp = 3e-5  # the skin preset's furrow depth (the shader default)
    for tag, (cells, _, bound) in FOOTPRINTS.items():
        aa, hard = _h(ctx, f"aa{tag}"), _h(ctx, f"hard{tag}")
        d = abs(aa.mean() - hard.mean()) / amp
        print(f"  footprint {cells:4} cells: mean height filtered {aa.mean():.4g}, hard {hard.mean():.4g} m "
              f"(shift {d:.3f} of the furrow depth, bound {bound:g})")
        assert d < bound, f"footprint {cells}: filtering moves the mean by {d:.3f} of the furrow depth"


def check_far_field_mean_matches_numpy(ctx):
    rng = np.random.default_rng(11)
    q = np.c_[rng.uniform(-60, 60, (6000, 2)), rng.uniform(-60, 60, 6000)]
    for i, (metric, ex, jitter, sigma, space, measure) in enumerate(FAR):
        dims = 2 if space == "uv" else 3
        name = f"far{i}"
        # 8 px over 0.1 m at 1e5 cells per metre: thousands of cells per footprint, so the shader reports the
        # mean it fades to. tau_s 0 and the window [0, 0.5] make S1 = 1; one octave: cells = the plateau share.
        ctx.bake(name, "plane_rest", ["cells"], res=[8, 8],
                 params={"cell_density": 1e5, "metric": metric, "exponent": ex, "jitter": jitter, "sigma_t": sigma,
                         "noise_space": space, "tau_s": 0, "eps_l": 0, "eps_u": 0.5, "cell_octaves": 1,
                         "furrow_measure": measure, "cell_anisotropy": 1})
        got = ctx.images[f"{name}.cells"][..., 0]
        assert np.ptp(got) < 1e-6, f"{name}: not fully faded"
        f, v = N.worley(q, jitter, metric, ex, 0, dims, vectors=True)
        if dims == 2:
            v[..., 2] = 0.0
        want = float(N.cells_eq6(f, v, metric, sigma, 0.0, measure == "distance").mean())
        err = abs(float(got.mean()) - want)
        print(f"  far field {dims}D {metric:9s} {measure:10s} jitter {jitter:4} sigma_t {sigma:4}: shader {got.mean():.3f}, "
              f"NumPy {want:.3f} (error {err:.3f})")
        assert err < FAR_TOL[dims], f"{name}: far-field mean {got.mean():.3f}, the pattern's mean is {want:.3f}"
