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

import io
import json
import math
import os
from dataclasses import asdict, dataclass
from typing import Any, Callable

import numpy as np

from ..io.atomic import atomic_output
from ..io.exr import read_exr
from ..site.errors import RugaError
from ..site.fdio import captured_fds
from .metrics import (glcm_compare, glcm_features, gmsd, lbp_compare, lbp_features, ms_ssim, orientation_compare,
                      orientation_features, psd_compare, psd_features, ssim, stsim_compare, stsim_features,
                      swd_compare, swd_features)


# ------------------------------------------------------------------------------------------------ input
def load_grey(path: str) -> np.ndarray:
    """An image file as a 2-D float64 array (grey: the mean of R, G, B; alpha ignored), row 0 at the top.

    8-bit and 16-bit files come out in [0, 1] (OpenImageIO's conversion), float files as stored. Any problem
    (missing, empty, truncated, not an image, non-finite pixels) raises a one-line :class:`RugaError` that
    names the file.
    """
    if not os.path.isfile(path):
        raise RugaError(f"{path}: no such file")
    if os.path.getsize(path) == 0:
        raise RugaError(f"{path}: empty file")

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
    from scipy import ndimage as ndi  # an evaluation dependency (requirements/eval.txt)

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
        from scipy import ndimage as ndi  # an evaluation dependency (requirements/eval.txt)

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

        from PIL import Image  # Pillow: only where an image is written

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
    with atomic_output(path) as tmp:
        with open(tmp, "w", encoding="utf-8") as fh:
            json.dump({k: v for k, v in obj.items() if not k.startswith("_")}, fh, indent=1)
            fh.write("\n")


def display(x: np.ndarray, clip: float = 3.0) -> np.ndarray:
    """A standardised image as uint8 (H, W, 3) for figures: +-clip sigma to black..white."""
    g = (np.clip(x, -clip, clip) + clip) / (2 * clip) * 255.0 + 0.5
    return np.repeat(g.astype(np.uint8)[..., None], 3, axis=2)
