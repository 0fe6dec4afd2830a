# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""The texture metrics of the battery (texstats.METRICS), each as features of one height map and a comparison of
two maps' features: the SSIM family (SSIM, MS-SSIM, GMSD), STSIM-2 on a steerable pyramid, the radial power
spectrum, gradient orientations, LBP and GLCM, and the sliced Wasserstein distance of patch statistics.
"""

from __future__ import annotations

import math
import warnings
from typing import Any

import numpy as np


#: Data range of the standardised (zero-mean, unit-variance) images for SSIM, MS-SSIM and GMSD: +-4 sigma.
DATA_RANGE = 8.0


def common_crop(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Central crops of the same size (the smaller extent of each axis), for the registered metrics."""
    h, w = min(a.shape[0], b.shape[0]), min(a.shape[1], b.shape[1])

    def crop(x: np.ndarray) -> np.ndarray:
        r, c = (x.shape[0] - h) // 2, (x.shape[1] - w) // 2
        return x[r:r + h, c:c + w]

    return crop(a), crop(b)


def chi2(p: np.ndarray, q: np.ndarray) -> float:
    """Chi-square distance 1/2 sum (p - q)^2 / (p + q) of two normalised histograms (0 .. 1)."""
    s = p + q
    m = s > 0
    return float(0.5 * np.sum((p[m] - q[m]) ** 2 / s[m]))


def downsample2(x: np.ndarray) -> np.ndarray:
    """2x2 box average (odd trailing row/column dropped): the dyadic step of MS-SSIM."""
    h, w = x.shape[0] // 2 * 2, x.shape[1] // 2 * 2
    return x[:h, :w].reshape(h // 2, 2, w // 2, 2).mean(axis=(1, 3))


def quantize(x: np.ndarray, levels: int, clip: float) -> np.ndarray:
    """Uniform quantisation of a standardised image over [-clip, clip] sigma into ``levels`` grey levels."""
    q = np.floor((np.clip(x, -clip, clip) + clip) / (2 * clip) * levels)
    return np.clip(q, 0, levels - 1).astype(np.uint8)


SSIM_SIGMA = 1.5  # Wang et al. 2004: 11x11 Gaussian window, sigma 1.5


SSIM_K1, SSIM_K2 = 0.01, 0.03


MS_SSIM_WEIGHTS = (0.0448, 0.2856, 0.3001, 0.2363, 0.1333)  # Wang, Simoncelli & Bovik 2003, Table 1


def ssim(a: np.ndarray, b: np.ndarray) -> float:
    """scikit-image's SSIM with Wang et al.'s settings (Gaussian window sigma 1.5, population covariance)."""
    from skimage.metrics import structural_similarity  # an evaluation dependency (requirements/eval.txt)

    a, b = common_crop(a, b)
    return float(structural_similarity(a, b, data_range=DATA_RANGE, gaussian_weights=True, sigma=SSIM_SIGMA,
                                       use_sample_covariance=False))


def ssim_terms(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    """(mean SSIM, mean contrast-structure term cs) over the same window and crop as scikit-image's SSIM.

    scikit-image returns only l * cs; MS-SSIM needs cs alone at the finer scales, so the maps are formed here
    with the same filter (skimage.filters.gaussian, sigma 1.5, truncate 3.5, reflect) and the same border crop;
    ``mean SSIM`` equals ``structural_similarity`` (tests/tools/test_iqa.py checks it).
    """
    from skimage.filters import gaussian  # an evaluation dependency (requirements/eval.txt)

    def f(x: np.ndarray) -> np.ndarray:
        return gaussian(x, sigma=SSIM_SIGMA, truncate=3.5, mode="reflect", preserve_range=True)

    ux, uy = f(a), f(b)
    vx = f(a * a) - ux * ux
    vy = f(b * b) - uy * uy
    vxy = f(a * b) - ux * uy
    c1, c2 = (SSIM_K1 * DATA_RANGE) ** 2, (SSIM_K2 * DATA_RANGE) ** 2
    lum = (2 * ux * uy + c1) / (ux * ux + uy * uy + c1)
    cs = (2 * vxy + c2) / (vx + vy + c2)
    pad = int(3.5 * SSIM_SIGMA + 0.5)
    crop = (slice(pad, -pad or None), slice(pad, -pad or None))
    return float((lum * cs)[crop].mean(dtype=np.float64)), float(cs[crop].mean(dtype=np.float64))


def ms_ssim(a: np.ndarray, b: np.ndarray) -> float:
    """Multi-scale SSIM (Wang, Simoncelli & Bovik 2003): prod_j cs_j^w_j * SSIM_M^w_M over dyadic scales.

    Up to 5 scales, fewer when the image is too small for the 11 px window at the coarsest (weights then
    renormalised). Negative cs (anti-correlated structure, common between unregistered textures) is clamped to
    0 before the fractional powers, as in most implementations.
    """
    a, b = common_crop(a, b)
    window = 2 * int(3.5 * SSIM_SIGMA + 0.5) + 1
    scales = 1
    while scales < len(MS_SSIM_WEIGHTS) and min(a.shape) // 2 ** scales >= window + 2:
        scales += 1
    w = np.asarray(MS_SSIM_WEIGHTS[:scales])
    w = w / w.sum()
    value = 1.0
    for j in range(scales):
        s, cs = ssim_terms(a, b)
        term = s if j == scales - 1 else cs
        value *= max(term, 0.0) ** w[j]
        a, b = downsample2(a), downsample2(b)
    return float(value)


def gmsd(a: np.ndarray, b: np.ndarray) -> float:
    """Gradient magnitude similarity deviation (Xue, Zhang, Mou & Bovik 2014): std of the GMS map.

    Prewitt gradients, c = 170 / 255^2 of the squared data range (the paper's T = 170 for 8-bit images). The
    paper's own 2x downsampling is the preprocessing's ``scale`` here.
    """
    from scipy import ndimage as ndi  # an evaluation dependency (requirements/eval.txt)

    a, b = common_crop(a, b)
    c = 170.0 / 255.0 ** 2 * DATA_RANGE ** 2

    def mag(x: np.ndarray) -> np.ndarray:
        return np.hypot(ndi.prewitt(x, axis=1) / 3.0, ndi.prewitt(x, axis=0) / 3.0)

    ma, mb = mag(a), mag(b)
    gms = (2 * ma * mb + c) / (ma * ma + mb * mb + c)
    return float(gms[1:-1, 1:-1].std())


STSIM_LEVELS, STSIM_ORDER = 3, 3  # 3 scales x 4 orientations


STSIM_C = 1e-4


def stsim_features(x: np.ndarray) -> dict[str, Any]:
    """Global subband statistics of a complex steerable pyramid (pyrtools.SteerablePyramidFreq).

    Per subband: mean and variance of the magnitude, lag-1 horizontal and vertical autocorrelation of the
    complex coefficients; between subbands: correlation of magnitudes of adjacent orientations (same scale)
    and adjacent scales (same orientation, coarser upsampled). Computed over whole subbands (one global
    window), so the statistic needs no registration.
    """
    import pyrtools as pt  # an evaluation dependency (requirements/eval.txt)

    h, w = x.shape[0] // 2 * 2, x.shape[1] // 2 * 2
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        pyr = pt.pyramids.SteerablePyramidFreq(x[:h, :w], height=STSIM_LEVELS, order=STSIM_ORDER,
                                               is_complex=True)
    norient = STSIM_ORDER + 1
    bands, mags = [], {}
    for lev in range(STSIM_LEVELS):
        for ori in range(norient):
            c = np.asarray(pyr.pyr_coeffs[(lev, ori)])
            m = np.abs(c)
            cz = c - c.mean()
            power = float(np.mean(np.abs(cz) ** 2)) or 1e-30
            r01 = complex(np.mean(cz[:, :-1] * np.conj(cz[:, 1:]))) / power
            r10 = complex(np.mean(cz[:-1, :] * np.conj(cz[1:, :]))) / power
            bands.append((float(m.mean()), float(m.var()), r01, r10))
            mags[(lev, ori)] = m
    cross = []
    for lev in range(STSIM_LEVELS):
        for ori in range(norient):
            m = mags[(lev, ori)]
            cross.append(_corr(m, mags[(lev, (ori + 1) % norient)]))
            if lev + 1 < STSIM_LEVELS:
                coarse = np.kron(mags[(lev + 1, ori)], np.ones((2, 2)))
                hh, ww = min(m.shape[0], coarse.shape[0]), min(m.shape[1], coarse.shape[1])
                cross.append(_corr(m[:hh, :ww], coarse[:hh, :ww]))
    return {"bands": bands, "cross": cross}


def _corr(a: np.ndarray, b: np.ndarray) -> float:
    a = a - a.mean()
    b = b - b.mean()
    d = math.sqrt(float(np.sum(a * a)) * float(np.sum(b * b)))
    return float(np.sum(a * b) / d) if d > 0 else 0.0


def stsim_compare(fa: dict[str, Any], fb: dict[str, Any]) -> float:
    """STSIM-2 (Zujovic, Pappas & Neuhoff 2013): the mean of per-subband terms (l c s01 s10)^(1/4) and
    cross-band terms 1 - |rho_a - rho_b| / 2."""
    terms = []
    for (ma, va, a01, a10), (mb, vb, b01, b10) in zip(fa["bands"], fb["bands"]):
        lum = (2 * ma * mb + STSIM_C) / (ma * ma + mb * mb + STSIM_C)
        con = (2 * math.sqrt(va * vb) + STSIM_C) / (va + vb + STSIM_C)
        s01 = 1 - 0.5 * abs(a01 - b01)
        s10 = 1 - 0.5 * abs(a10 - b10)
        terms.append(max(lum * con * s01 * s10, 0.0) ** 0.25)
    terms.extend(1 - 0.5 * abs(ra - rb) for ra, rb in zip(fa["cross"], fb["cross"]))
    return float(np.mean(terms))


PSD_BINS = 12


PSD_F_LO, PSD_F_HI = 1.0 / 32.0, 0.5  # cycles per (preprocessed) pixel


def radial_psd(x: np.ndarray, edges: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Radially averaged power spectrum (Hann-windowed periodogram) in log-spaced frequency bins.

    Returns (bin centres in cycles per pixel, mean power per bin; NaN for an empty bin).
    """
    if edges is None:
        edges = np.geomspace(PSD_F_LO, PSD_F_HI, PSD_BINS + 1)
    h, w = x.shape
    win = np.outer(np.hanning(h), np.hanning(w))
    p = np.abs(np.fft.fft2((x - x.mean()) * win)) ** 2
    r = np.hypot(np.fft.fftfreq(h)[:, None], np.fft.fftfreq(w)[None, :])
    idx = np.digitize(r.ravel(), edges) - 1
    ok = (idx >= 0) & (idx < len(edges) - 1)
    n = np.bincount(idx[ok], minlength=len(edges) - 1).astype(np.float64)
    s = np.bincount(idx[ok], weights=p.ravel()[ok], minlength=len(edges) - 1)
    with np.errstate(invalid="ignore", divide="ignore"):
        power = np.where(n > 0, s / np.maximum(n, 1), np.nan)
    return np.sqrt(edges[:-1] * edges[1:]), power


def psd_features(x: np.ndarray) -> np.ndarray:
    """log10 of the radial power spectrum normalised to unit sum over the bins (band energy normalised)."""
    _, p = radial_psd(x)
    p = p / np.nansum(p)
    return np.log10(np.maximum(p, 1e-30))


def psd_compare(la: np.ndarray, lb: np.ndarray) -> float:
    """RMS difference of the log spectra, in decades (0: the same spectral shape)."""
    m = np.isfinite(la) & np.isfinite(lb)
    return float(np.sqrt(np.mean((la[m] - lb[m]) ** 2)))


ORIENT_BINS = 36


def orientation_features(x: np.ndarray) -> np.ndarray:
    """Histogram of gradient orientations (mod 180 degrees, Gaussian derivatives sigma 1), weighted by the
    gradient magnitude, normalised to unit sum."""
    from scipy import ndimage as ndi  # an evaluation dependency (requirements/eval.txt)

    gy = ndi.gaussian_filter(x, 1.0, order=(1, 0))
    gx = ndi.gaussian_filter(x, 1.0, order=(0, 1))
    theta = np.mod(np.arctan2(gy, gx), np.pi)
    h, _ = np.histogram(theta, bins=ORIENT_BINS, range=(0.0, np.pi), weights=np.hypot(gx, gy))
    return h / max(h.sum(), 1e-30)


def orientation_compare(ha: np.ndarray, hb: np.ndarray) -> float:
    """Earth mover's distance between two orientation histograms on the circle of orientations, in degrees."""
    d = np.cumsum(ha - hb)
    return float(np.mean(np.abs(d - np.median(d))) * 180.0)


LBP_CONFIGS = ((8, 1), (16, 2))  # (points, radius): rotation-invariant uniform patterns at two radii


def lbp_features(x: np.ndarray) -> list[np.ndarray]:
    """Histograms of rotation-invariant uniform local binary patterns (skimage.feature.local_binary_pattern)
    of the image quantised to 8 bits over +-4 sigma."""
    from skimage.feature import local_binary_pattern  # an evaluation dependency (requirements/eval.txt)

    q = quantize(x, 256, 4.0)
    hists = []
    for p, r in LBP_CONFIGS:
        codes = local_binary_pattern(q, p, r, method="uniform")[r:-r, r:-r]
        h = np.bincount(codes.astype(np.int64).ravel(), minlength=p + 2).astype(np.float64)
        hists.append(h / h.sum())
    return hists


def lbp_compare(fa: list[np.ndarray], fb: list[np.ndarray]) -> float:
    return float(np.mean([chi2(a, b) for a, b in zip(fa, fb)]))


GLCM_LEVELS = 16
GLCM_DISTANCES = (1, 2, 4)
GLCM_ANGLES = (0.0, np.pi / 4, np.pi / 2, 3 * np.pi / 4)


def glcm_features(x: np.ndarray) -> np.ndarray:
    """Grey-level co-occurrence matrices (skimage.feature.graycomatrix; symmetric, normalised) of the image
    quantised to 16 levels over +-3 sigma, at distances 1, 2, 4 and four directions."""
    from skimage.feature import graycomatrix  # an evaluation dependency (requirements/eval.txt)

    q = quantize(x, GLCM_LEVELS, 3.0)
    return graycomatrix(q, GLCM_DISTANCES, GLCM_ANGLES, levels=GLCM_LEVELS, symmetric=True, normed=True)


def glcm_compare(ga: np.ndarray, gb: np.ndarray) -> float:
    """Mean chi-square distance between corresponding co-occurrence matrices."""
    return float(np.mean([chi2(ga[:, :, i, j].ravel(), gb[:, :, i, j].ravel())
                          for i in range(ga.shape[2]) for j in range(ga.shape[3])]))


SWD_PATCH, SWD_LEVELS, SWD_PROJECTIONS, SWD_QUANTILES, SWD_MAX_PATCHES = 5, 3, 64, 128, 4096


def _swd_directions() -> np.ndarray:
    d = np.random.default_rng(20240607).normal(size=(SWD_PROJECTIONS, SWD_PATCH * SWD_PATCH))
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def swd_features(x: np.ndarray) -> list[np.ndarray]:
    """Quantiles of random 1-D projections of the 5x5 patches of three Laplacian-pyramid bands."""
    from numpy.lib.stride_tricks import sliding_window_view  # NumPy's submodule, loaded where it is used
    from scipy import ndimage as ndi  # an evaluation dependency (requirements/eval.txt)

    dirs = _swd_directions()
    qs = (np.arange(SWD_QUANTILES) + 0.5) / SWD_QUANTILES
    rng = np.random.default_rng(0)
    out = []
    level = x
    for _ in range(SWD_LEVELS):
        low = ndi.gaussian_filter(level, 1.0, mode="reflect")
        band = level - low
        patches = sliding_window_view(band, (SWD_PATCH, SWD_PATCH)).reshape(-1, SWD_PATCH * SWD_PATCH)
        if len(patches) > SWD_MAX_PATCHES:
            patches = patches[np.sort(rng.choice(len(patches), SWD_MAX_PATCHES, replace=False))]
        out.append(np.quantile(patches @ dirs.T, qs, axis=0))
        level = low[::2, ::2]
    return out


def swd_compare(fa: list[np.ndarray], fb: list[np.ndarray]) -> float:
    """Mean over bands and projections of the 1-D Wasserstein-2 distance (quantile functions)."""
    return float(np.mean([np.sqrt(np.mean((a - b) ** 2, axis=0)).mean() for a, b in zip(fa, fb)]))
