# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""Texture statistics of height maps, shared by ``ruga iqa``, ``ruga control``, ``ruga analyze`` and ``ruga fit``.

The parts, each used by several tools (nothing here is written twice):

- :func:`load_grey`: any image OpenImageIO reads (PNG, EXR, TIFF, ...) as one float64 channel, with one-line
  errors naming the file and the cause;
- :class:`Capture`: a forward model of how an exemplar was recorded (bit depth, JPEG), re-enacted on synthetic
  heights before they are compared with it;
- :class:`Prep`: the preprocessing the exemplars need (data/README.md, docs/evaluation.md):
  high-pass (the scans carry strong low-frequency curvature), compare at the 2 px scale and coarser (8-bit JPEG
  noise and blocking live at 1 px), normalise the band's energy (the absolute height scale is unknown);
- :data:`METRICS`: the metric battery. Each :class:`Metric` says whether it is a *loss* (0 is perfect, lower
  is better) or an *index* (1 is perfect, higher is better), and whether it is *registered* (compares pixel
  by pixel, so it assumes the two images show the same surface at the same place: SSIM, MS-SSIM, GMSD) or a
  texture statistic (compares distributions, registration-free). Texture statistics are split into
  ``features`` (computed once per image) and ``compare`` (cheap), so a control group of N crops costs N
  feature extractions, not N^2;
- :func:`write_json` and :func:`display`: the tools' atomic JSON output and figure tiles.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any, Callable

import numpy as np

from .errors import RugaError

#: Data range of the standardised (zero-mean, unit-variance) images for SSIM, MS-SSIM and GMSD: +-4 sigma.
DATA_RANGE = 8.0


# ------------------------------------------------------------------------------------------------ input
def load_grey(path: str) -> np.ndarray:
    """An image file as a 2-D float64 array (grey: the mean of R, G, B; alpha ignored), row 0 at the top.

    8-bit and 16-bit files come out in [0, 1] (OpenImageIO's conversion), float files as stored. Any problem
    (missing, empty, truncated, not an image, non-finite pixels) raises a one-line :class:`RugaError` that
    names the file.
    """
    import os

    from .fdio import captured_fds

    if not os.path.isfile(path):
        raise RugaError(f"{path}: no such file")
    if os.path.getsize(path) == 0:
        raise RugaError(f"{path}: empty file")
    from .harness import read_exr

    try:
        with captured_fds():  # libpng & co. print their own complaints on fd 2: keep the message to one line
            data = read_exr(path)
    except RugaError as exc:
        raise RugaError("; ".join(ln.strip() for ln in str(exc).splitlines() if ln.strip())) from None
    if data.ndim != 3 or data.shape[0] < 1 or data.shape[1] < 1:
        raise RugaError(f"{path}: not a 2-D image (shape {data.shape})")
    c = data.shape[2]
    grey = data[..., 0] if c < 3 else data[..., :3].mean(axis=2)
    grey = np.asarray(grey, dtype=np.float64)
    if not np.isfinite(grey).all():
        raise RugaError(f"{path}: has non-finite pixels (NaN or inf)")
    return grey


# ---------------------------------------------------------------------------------------- preprocessing
def highpass(x: np.ndarray, sigma: float) -> np.ndarray:
    """``x`` less its Gaussian blur of ``sigma`` px (reflected edges): the compared band (:class:`Prep`,
    :class:`Capture`)."""
    from scipy import ndimage as ndi

    return x - ndi.gaussian_filter(x, float(sigma), mode="reflect")


@dataclass(frozen=True)
class Prep:
    """The preprocessing every compared image goes through (reference and candidates alike).

    ``highpass``: sigma (input pixels) of the Gaussian blur subtracted from the image (0: none). 8 px at the skin
    exemplar's 0.12 mm texel removes curvature coarser than ~6 mm (periods > 2 pi sigma) and keeps pores,
    furrows and fine wrinkles. ``scale``: the finest compared scale in input pixels: a Gaussian anti-alias
    (sigma = scale / 2) and decimation by ``scale`` (1: none). The result is standardised (zero mean, unit
    variance): band energy normalised, since the absolute height scale of an exemplar is unknown.
    """

    highpass: float = 8.0
    scale: int = 2

    def apply(self, img: np.ndarray, name: str = "image") -> np.ndarray:
        from scipy import ndimage as ndi

        x = np.asarray(img, dtype=np.float64)
        if x.ndim != 2:
            raise RugaError(f"{name}: expected a 2-D height map, got shape {x.shape}")
        s = int(self.scale)
        if s < 1:
            raise RugaError(f"scale {self.scale}: expected an integer >= 1")
        if min(x.shape) < MIN_SIDE * s:
            raise RugaError(f"{name}: {x.shape[1]}x{x.shape[0]} px is too small: the metrics need at least "
                            f"{MIN_SIDE * s} px a side at scale {s}")
        if not np.ptp(x) > 0:
            raise RugaError(f"{name}: the image is constant: no texture to compare")
        x = x - x.mean()
        if self.highpass > 0:
            x = highpass(x, self.highpass)
        if s > 1:
            x = ndi.gaussian_filter(x, 0.5 * s, mode="reflect")[s // 2::s, s // 2::s]
        x = x - x.mean()
        sd = float(x.std())
        if not sd > 1e-9 * float(np.abs(img).max()):
            raise RugaError(f"{name}: no texture left in the compared band (high-pass {self.highpass} px, "
                            f"scale {s} px)")
        return x / sd

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


#: Smallest side (pixels after preprocessing) the battery accepts: the steerable pyramid's 3 levels need 32.
MIN_SIDE = 32


# -------------------------------------------------------------------------------- capture (forward model)
@dataclass(frozen=True)
class Capture:
    """How an exemplar was recorded, re-enacted on a synthetic height map before it is compared with the exemplar:
    a forward model of the measurement, so a fit is not rewarded for imitating the recording's artefacts.

    The skin scans (data/README.md) are 8-bit JPEG (quality about 90) whose compared band spans about one code
    value (high-passed sigma 8 px: 0.8-1.5 DN): at that depth the 8x8 block lattice and the grey-level steps are
    a large part of the band's statistics, and a pattern that imitates them (a near-regular grid of cells) scores
    better than one that looks like skin. Captured, every candidate carries the same lattice and steps, so the
    statistics compare what lies under them.

    :meth:`apply` maps the synthetic height affinely to code values so that its band (high-pass ``highpass``
    px, as :class:`Prep`'s) has the exemplar's standard deviation ``band`` in code values (one correction step
    after the round trip), rounds to ``bits``, and, with ``jpeg`` > 0, round-trips it through baseline JPEG at
    that quality (Pillow's libjpeg; greyscale). The block grid's phase is not modelled: the statistics are
    global, translation-invariant.
    """

    bits: int = 8
    jpeg: int = 0  # quality 1..100 of the recording's JPEG; 0: not JPEG
    highpass: float = 8.0

    @classmethod
    def parse(cls, text: str, highpass: float = 8.0) -> "Capture | None":
        """``jpeg:Q`` (8-bit JPEG at quality Q), ``8bit``/``16bit`` (quantised, lossless), ``none`` (None)."""
        t = text.strip().lower()
        if t == "none":
            return None
        if t.startswith("jpeg:"):
            try:
                q = int(t[5:])
            except ValueError:
                q = -1
            if not 1 <= q <= 100:
                raise RugaError(f"capture '{text}': the JPEG quality must be an integer 1..100")
            return cls(bits=8, jpeg=q, highpass=highpass)
        if t in ("8bit", "16bit"):
            return cls(bits=int(t[:-3]), jpeg=0, highpass=highpass)
        raise RugaError(f"capture '{text}': expected jpeg:Q, 8bit, 16bit or none")

    @property
    def levels(self) -> int:
        return (1 << self.bits) - 1

    def _band_sd(self, codes: np.ndarray) -> float:
        return float(highpass(codes, self.highpass).std())

    def band(self, grey: np.ndarray) -> float:
        """The exemplar's band standard deviation in code values (``grey`` in [0, 1], as :func:`load_grey`)."""
        return self._band_sd(np.asarray(grey, dtype=np.float64) * self.levels)

    def record(self, codes: np.ndarray) -> np.ndarray:
        """Code values (any float array) as the recording stores them: rounded to ``bits``, then JPEG."""
        q = np.clip(np.rint(codes), 0, self.levels)
        if not self.jpeg:
            return q
        import io

        from PIL import Image

        buf = io.BytesIO()
        Image.fromarray(q.astype(np.uint8)).save(buf, format="JPEG", quality=self.jpeg)
        buf.seek(0)
        with Image.open(buf) as im:
            return np.asarray(im.convert("L"), dtype=np.float64)

    def apply(self, img: np.ndarray, band: float, name: str = "image") -> np.ndarray:
        """``img`` (any height units) as the exemplar's recording would have stored it, in [0, 1]."""
        x = np.asarray(img, dtype=np.float64)
        x = x - x.mean()
        sd = self._band_sd(x)
        if not (sd > 0 and math.isfinite(sd)) or not band > 0:
            raise RugaError(f"{name}: no texture in the band to capture (band sd {sd:g}, exemplar's {band:g})")
        mid = 0.5 * self.levels
        gain = band / sd
        out = self.record(mid + gain * x)
        got = self._band_sd(out)
        if got > 0:  # one correction: quantisation and JPEG change the band's energy
            gain *= band / got
            out = self.record(mid + gain * x)
        return out / self.levels

    def describe(self) -> str:
        return f"{self.bits}-bit" + (f" JPEG q{self.jpeg}" if self.jpeg else "")

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


def blockiness(x: np.ndarray, block: int = 8) -> float:
    """How much a JPEG block lattice shows: the mean absolute step across the ``block``-pixel grid lines over the
    mean step elsewhere, at the grid's phase that maximises it, the larger of the two axes (about 1: none; the
    skin scans 2-3)."""
    x = np.asarray(x, dtype=np.float64)
    worst = 0.0
    for axis in (0, 1):
        g = np.abs(np.diff(x, axis=axis)).mean(axis=1 - axis)
        for phase in range(block):
            on = g[phase::block]
            off = np.delete(g, np.s_[phase::block])
            if off.size and off.mean() > 0:
                worst = max(worst, float(on.mean() / off.mean()))
    return worst


# -------------------------------------------------------------------------------------------- helpers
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


# ------------------------------------------------------------------------------------ SSIM family
SSIM_SIGMA = 1.5  # Wang et al. 2004: 11x11 Gaussian window, sigma 1.5
SSIM_K1, SSIM_K2 = 0.01, 0.03
MS_SSIM_WEIGHTS = (0.0448, 0.2856, 0.3001, 0.2363, 0.1333)  # Wang, Simoncelli & Bovik 2003, Table 1


def ssim(a: np.ndarray, b: np.ndarray) -> float:
    """scikit-image's SSIM with Wang et al.'s settings (Gaussian window sigma 1.5, population covariance)."""
    from skimage.metrics import structural_similarity

    a, b = common_crop(a, b)
    return float(structural_similarity(a, b, data_range=DATA_RANGE, gaussian_weights=True, sigma=SSIM_SIGMA,
                                       use_sample_covariance=False))


def ssim_terms(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    """(mean SSIM, mean contrast-structure term cs) over the same window and crop as scikit-image's SSIM.

    scikit-image returns only l * cs; MS-SSIM needs cs alone at the finer scales, so the maps are formed here
    with the same filter (skimage.filters.gaussian, sigma 1.5, truncate 3.5, reflect) and the same border crop;
    ``mean SSIM`` equals ``structural_similarity`` (tests/tools/test_iqa.py checks it).
    """
    from skimage.filters import gaussian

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
    from scipy import ndimage as ndi

    a, b = common_crop(a, b)
    c = 170.0 / 255.0 ** 2 * DATA_RANGE ** 2

    def mag(x: np.ndarray) -> np.ndarray:
        return np.hypot(ndi.prewitt(x, axis=1) / 3.0, ndi.prewitt(x, axis=0) / 3.0)

    ma, mb = mag(a), mag(b)
    gms = (2 * ma * mb + c) / (ma * ma + mb * mb + c)
    return float(gms[1:-1, 1:-1].std())


# ------------------------------------------------------------------------ steerable-pyramid STSIM-2
STSIM_LEVELS, STSIM_ORDER = 3, 3  # 3 scales x 4 orientations
STSIM_C = 1e-4


def stsim_features(x: np.ndarray) -> dict[str, Any]:
    """Global subband statistics of a complex steerable pyramid (pyrtools.SteerablePyramidFreq).

    Per subband: mean and variance of the magnitude, lag-1 horizontal and vertical autocorrelation of the
    complex coefficients; between subbands: correlation of magnitudes of adjacent orientations (same scale)
    and adjacent scales (same orientation, coarser upsampled). Computed over whole subbands (one global
    window), so the statistic needs no registration.
    """
    import warnings

    import pyrtools as pt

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


# -------------------------------------------------------------------------------- power spectrum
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


# ------------------------------------------------------------------------ gradient orientations
ORIENT_BINS = 36


def orientation_features(x: np.ndarray) -> np.ndarray:
    """Histogram of gradient orientations (mod 180 degrees, Gaussian derivatives sigma 1), weighted by the
    gradient magnitude, normalised to unit sum."""
    from scipy import ndimage as ndi

    gy = ndi.gaussian_filter(x, 1.0, order=(1, 0))
    gx = ndi.gaussian_filter(x, 1.0, order=(0, 1))
    theta = np.mod(np.arctan2(gy, gx), np.pi)
    h, _ = np.histogram(theta, bins=ORIENT_BINS, range=(0.0, np.pi), weights=np.hypot(gx, gy))
    return h / max(h.sum(), 1e-30)


def orientation_compare(ha: np.ndarray, hb: np.ndarray) -> float:
    """Earth mover's distance between two orientation histograms on the circle of orientations, in degrees."""
    d = np.cumsum(ha - hb)
    return float(np.mean(np.abs(d - np.median(d))) * 180.0)


# ----------------------------------------------------------------------------------- LBP and GLCM
LBP_CONFIGS = ((8, 1), (16, 2))  # (points, radius): rotation-invariant uniform patterns at two radii


def lbp_features(x: np.ndarray) -> list[np.ndarray]:
    """Histograms of rotation-invariant uniform local binary patterns (skimage.feature.local_binary_pattern)
    of the image quantised to 8 bits over +-4 sigma."""
    from skimage.feature import local_binary_pattern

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
    from skimage.feature import graycomatrix

    q = quantize(x, GLCM_LEVELS, 3.0)
    return graycomatrix(q, GLCM_DISTANCES, GLCM_ANGLES, levels=GLCM_LEVELS, symmetric=True, normed=True)


def glcm_compare(ga: np.ndarray, gb: np.ndarray) -> float:
    """Mean chi-square distance between corresponding co-occurrence matrices."""
    return float(np.mean([chi2(ga[:, :, i, j].ravel(), gb[:, :, i, j].ravel())
                          for i in range(ga.shape[2]) for j in range(ga.shape[3])]))


# ---------------------------------------------------------------------------- sliced Wasserstein
SWD_PATCH, SWD_LEVELS, SWD_PROJECTIONS, SWD_QUANTILES, SWD_MAX_PATCHES = 5, 3, 64, 128, 4096


def _swd_directions() -> np.ndarray:
    d = np.random.default_rng(20240607).normal(size=(SWD_PROJECTIONS, SWD_PATCH * SWD_PATCH))
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def swd_features(x: np.ndarray) -> list[np.ndarray]:
    """Quantiles of random 1-D projections of the 5x5 patches of three Laplacian-pyramid bands."""
    from numpy.lib.stride_tricks import sliding_window_view
    from scipy import ndimage as ndi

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


# ------------------------------------------------------------------------------------- the battery
@dataclass(frozen=True)
class Metric:
    """One metric of the battery: ``compare(features(a), features(b))``."""

    name: str
    kind: str  # "loss" (0 perfect, lower better) or "index" (1 perfect, higher better)
    registered: bool  # compares pixel by pixel: assumes the images are aligned views of one surface
    summary: str
    features: Callable[[np.ndarray], Any]
    compare: Callable[[Any, Any], float]

    @property
    def perfect(self) -> float:
        return 1.0 if self.kind == "index" else 0.0

    def dissimilarity(self, value: float) -> float:
        """Distance from the perfect score (>= 0 for every metric; 0 is identical)."""
        return self.perfect - value if self.kind == "index" else value - self.perfect

    def describe(self) -> dict[str, Any]:
        return {"name": self.name, "kind": self.kind, "registered": self.registered, "perfect": self.perfect,
                "summary": self.summary}


def _same(x: np.ndarray) -> np.ndarray:
    return x


METRICS: dict[str, Metric] = {m.name: m for m in (
    Metric("ssim", "index", True, "SSIM (scikit-image; Gaussian window sigma 1.5)", _same, ssim),
    Metric("ms_ssim", "index", True, "MS-SSIM (Wang 2003) over scikit-image's SSIM terms, dyadic scales",
           _same, ms_ssim),
    Metric("gmsd", "loss", True, "gradient magnitude similarity deviation (Xue 2014)", _same, gmsd),
    Metric("stsim2", "index", False, "STSIM-2 on a complex steerable pyramid (pyrtools), global statistics",
           stsim_features, stsim_compare),
    Metric("psd", "loss", False, "RMS log10 difference of the radially averaged power spectra (decades)",
           psd_features, psd_compare),
    Metric("orient", "loss", False, "gradient-orientation histogram EMD on the circle (degrees)",
           orientation_features, orientation_compare),
    Metric("lbp", "loss", False, "chi-square of uniform LBP histograms, radii 1 and 2 (skimage.feature)",
           lbp_features, lbp_compare),
    Metric("glcm", "loss", False, "mean chi-square of GLCMs, distances 1/2/4, 4 directions (skimage.feature)",
           glcm_features, glcm_compare),
    Metric("swd", "loss", False, "sliced Wasserstein distance of 5x5 patches of 3 Laplacian bands",
           swd_features, swd_compare),
)}


def select_metrics(names: str | list[str] | None) -> list[Metric]:
    """Metrics by name (a comma-separated string or a list; None or "all": every metric)."""
    if names is None or names == "all":
        return list(METRICS.values())
    if isinstance(names, str):
        names = [n.strip() for n in names.split(",") if n.strip()]
    unknown = [n for n in names if n not in METRICS]
    if unknown:
        raise RugaError(f"unknown metric(s) {', '.join(unknown)} (metrics: {', '.join(METRICS)})")
    return [METRICS[n] for n in names]


def features_of(x: np.ndarray, metrics: list[Metric]) -> dict[str, Any]:
    """Each metric's features of one preprocessed image."""
    return {m.name: m.features(x) for m in metrics}


def compare_features(fa: dict[str, Any], fb: dict[str, Any], metrics: list[Metric]) -> dict[str, float]:
    """Each metric's value between two images' features (``fa`` is the reference)."""
    return {m.name: float(m.compare(fa[m.name], fb[m.name])) for m in metrics}


def evaluate(ref: np.ndarray, cand: np.ndarray, metrics: list[Metric] | None = None) -> dict[str, float]:
    """The battery between two preprocessed images."""
    metrics = metrics or list(METRICS.values())
    return compare_features(features_of(ref, metrics), features_of(cand, metrics), metrics)


def write_json(path: str, obj: dict[str, Any]) -> None:
    """Write a result as indented JSON, atomically (keys starting with ``_`` are in-memory only)."""
    import json

    from .atomic import atomic_output

    with atomic_output(path) as tmp:
        with open(tmp, "w", encoding="utf-8") as fh:
            json.dump({k: v for k, v in obj.items() if not k.startswith("_")}, fh, indent=1)
            fh.write("\n")


def display(x: np.ndarray, clip: float = 3.0) -> np.ndarray:
    """A standardised image as uint8 (H, W, 3) for figures: +-clip sigma to black..white."""
    g = (np.clip(x, -clip, clip) + clip) / (2 * clip) * 255.0 + 0.5
    return np.repeat(g.astype(np.uint8)[..., None], 3, axis=2)
