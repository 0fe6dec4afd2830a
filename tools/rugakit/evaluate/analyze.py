# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""``ruga analyze``: measure an exemplar's microstructure and suggest ``ruga_microstructure`` parameters.

The paper's ontogenetic analysis, stage by stage (each drawn in ``--figure``):

1. the exemplar, preprocessed as every compared image is (grey, high-pass, the 2 px scale, unit variance);
2. adaptive (local Gaussian-weighted) thresholding at several tone levels (``--levels``, in standard
   deviations above the local mean): the bright plateaus between the furrows;
3. the centroids of the prominent features (connected plateaus of at least ``--min-area`` px) and their
   Delaunay triangulation (scipy.spatial): feature density, and the spacing distribution from the
   triangulation's edges (edges on the hull and edges longer than 3x the median left out);
4. a Gabor filter bank (``skimage.filters.gabor_kernel``, 12 orientations x 8 frequencies, applied by FFT):
   dominant frequency and orientation, and the anisotropy of the energy over orientations.

Measurements are converted with ``--texel-size`` (metres per input pixel; 0.12 mm for the skin scan) into the
shader's parameters and units: ``cell_density`` (cells per metre, through CELL_SPACING_FACTOR; flagged when
the plateaus are too small to be resolved at the analysed scale), ``gabor_frequency`` (cycles per metre) and
``direction`` (the frequency direction in the rest plane, x to the right and y up the image, as on the bake
plane). The regularity of the spacing (``nn_cv``) is reported but not turned into ``jitter``: on bakes it did
not separate jitter 0 from jitter 1 once the plane slices the 3-D lattice.
"""

from __future__ import annotations

import argparse
import math
import sys
from typing import Any

import numpy as np

from ..io.sheet import save_image
from ..site.errors import RugaError
from . import control
from .texstats import display, load_grey, write_json

DEFAULT_LEVELS = (0.25, 0.5, 0.75)
GABOR_ORIENTATIONS = 12
GABOR_FREQUENCIES = tuple(float(f) for f in np.geomspace(0.03, 0.3, 8))  # cycles per preprocessed pixel

#: Calibration of the plateau spacing against ``cell_density``: bakes of ruga_microstructure (skin preset with
#: one cell octave, no contrast or pores; 0.12 mm texel, 512 px, default analysis) gave a median Delaunay edge
#: of 0.46..0.52 / cell_density for jitter 0.75..1 and cells of 4..7 mm (17..28 analysed px). The furrow
#: lines of Eq. 6 (f1 - f0 and f2 - f1) split every Worley cell into several plateaus, hence a factor below 1.
#: Below MIN_RESOLVED_SPACING analysed pixels the plateaus are not resolved (the factor drifts up: 0.67 at
#: 7 px, 1.0 at 5 px) and the suggestion is flagged.
CELL_SPACING_FACTOR = 0.5
MIN_RESOLVED_SPACING = 8.0


def adaptive_masks(x: np.ndarray, levels: tuple[float, ...], block: int) -> list[np.ndarray]:
    """Binary masks x > local mean (Gaussian window of ``block`` px, skimage.filters.threshold_local) + level."""
    from skimage.filters import threshold_local  # an evaluation dependency (requirements/eval.txt)

    t = threshold_local(x, block_size=block, method="gaussian", offset=0.0, mode="reflect")
    return [x > t + lv for lv in levels]


def features(mask: np.ndarray, min_area: int, max_area: int) -> np.ndarray:
    """(N, 2) centroids (row, col) of the connected components with min_area <= area <= max_area."""
    from skimage.measure import label, regionprops  # an evaluation dependency (requirements/eval.txt)

    lab = label(mask, connectivity=1)
    cents = [r.centroid for r in regionprops(lab) if min_area <= r.area <= max_area]
    return np.asarray(cents, dtype=np.float64).reshape(-1, 2)


def triangulation(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Delaunay edges (E, 2) of the points without hull edges and edges longer than 3x the median; lengths."""
    from scipy.spatial import Delaunay  # an evaluation dependency (requirements/eval.txt)

    if len(points) < 4:
        return np.zeros((0, 2), np.int64), np.zeros(0)
    tri = Delaunay(points)
    edges = np.concatenate([tri.simplices[:, [0, 1]], tri.simplices[:, [1, 2]], tri.simplices[:, [2, 0]]])
    edges = np.sort(edges, axis=1)
    uniq, counts = np.unique(edges, axis=0, return_counts=True)
    inner = uniq[counts == 2]  # an edge shared by two triangles is not on the hull
    length = np.linalg.norm(points[inner[:, 0]] - points[inner[:, 1]], axis=1)
    keep = length <= 3.0 * np.median(length) if len(length) else np.zeros(0, bool)
    return inner[keep], length[keep]


def gabor_bank(x: np.ndarray) -> np.ndarray:
    """(frequencies, orientations) mean energy |x * g|^2 of skimage's Gabor kernels (bandwidth 1 octave).

    Each kernel has unit gain at its own frequency, so for a broadband texture the energy is the variance in
    a one-octave band: its maximum is the band that carries most of the texture."""
    from scipy.signal import fftconvolve  # an evaluation dependency (requirements/eval.txt)
    from skimage.filters import gabor_kernel  # an evaluation dependency (requirements/eval.txt)

    e = np.zeros((len(GABOR_FREQUENCIES), GABOR_ORIENTATIONS))
    for i, f in enumerate(GABOR_FREQUENCIES):
        for j in range(GABOR_ORIENTATIONS):
            k = gabor_kernel(f, theta=math.pi * j / GABOR_ORIENTATIONS)
            r = fftconvolve(x, k, mode="same")
            m = k.shape[0] // 2
            inner = r[m:-m, m:-m] if min(r.shape) > 2 * m + 8 else r
            e[i, j] = float(np.mean(np.abs(inner) ** 2))
    return e


def analyse(img: np.ndarray, texel: float, prep: Any, levels: tuple[float, ...] = DEFAULT_LEVELS,
            block: int = 15, min_area: int = 3, name: str = "exemplar") -> dict[str, Any]:
    """Every stage's result (JSON-able, plus ``_stages`` arrays for the figure)."""
    from scipy.spatial import cKDTree  # an evaluation dependency (requirements/eval.txt)

    if block < 3 or block % 2 == 0:
        raise RugaError(f"--block {block}: expected an odd size >= 3")
    x = prep.apply(img, name)
    px = texel * prep.scale  # metres per preprocessed pixel
    area_mm2 = x.size * (px * 1e3) ** 2
    max_area = max(min_area, x.size // 100)
    masks = adaptive_masks(x, tuple(levels), block)
    per_level = []
    stages = {"band": x, "masks": masks}
    for lv, mask in zip(levels, masks):
        pts = features(mask, min_area, max_area)
        edges, length = triangulation(pts)
        nn = cKDTree(pts).query(pts, k=2)[0][:, 1] if len(pts) >= 2 else np.zeros(0)
        entry = {
            "level": lv,
            "cover": float(mask.mean()),
            "features": int(len(pts)),
            "density_per_mm2": len(pts) / area_mm2,
            "spacing_median_mm": float(np.median(length) * px * 1e3) if len(length) else None,
            "spacing_quartiles_mm": [float(q * px * 1e3) for q in np.percentile(length, [25, 75])] if len(length) else None,
            "nn_median_mm": float(np.median(nn) * px * 1e3) if len(nn) else None,
            "nn_cv": float(nn.std() / nn.mean()) if len(nn) and nn.mean() > 0 else None,
        }
        per_level.append(entry)
        stages.setdefault("points", []).append(pts)
        stages.setdefault("edges", []).append(edges)
        stages.setdefault("lengths", []).append(length * px * 1e3)
    main = per_level[len(levels) // 2]
    if not main["spacing_median_mm"]:
        raise RugaError(f"{name}: found too few features ({main['features']}) to triangulate; "
                        "try another --block or --levels")
    energy = gabor_bank(x)
    stages["gabor"] = energy
    fi, oj = np.unravel_index(int(np.argmax(energy)), energy.shape)
    f_dom = GABOR_FREQUENCIES[fi]
    theta = math.pi * oj / GABOR_ORIENTATIONS
    row = energy[fi]
    anisotropy = float((row.max() - row.min()) / (row.max() + row.min()))
    spacing_m = main["spacing_median_mm"] * 1e-3
    resolved = spacing_m / px >= MIN_RESOLVED_SPACING
    # image axes: column to the right, row down; the bake plane's rest x is to the right and y up
    direction = [round(math.cos(theta), 4) + 0.0, round(-math.sin(theta), 4) + 0.0, 0.0]
    return {
        "exemplar": name,
        "texel_size": texel,
        "preprocess": prep.as_dict(),
        "analysis_texel_mm": px * 1e3,
        "levels": per_level,
        "gabor": {
            "frequencies_per_px": list(GABOR_FREQUENCIES),
            "orientations_deg": [180.0 * j / GABOR_ORIENTATIONS for j in range(GABOR_ORIENTATIONS)],
            "energy": energy.tolist(),
            "dominant_frequency_per_mm": f_dom / (px * 1e3),
            "dominant_wavelength_mm": px * 1e3 / f_dom,
            "dominant_orientation_deg": math.degrees(theta),
            "anisotropy": anisotropy,
        },
        "cells_resolved": bool(resolved),
        "suggested": {
            "ruga_microstructure": {
                "cell_density": float(f"{CELL_SPACING_FACTOR / spacing_m:.4g}"),
                "gabor_frequency": float(f"{f_dom / px:.4g}"),
                "direction": direction,
            }
        },
        "_stages": stages,
    }


def figure(result: dict[str, Any], path: str, tile: int = 256) -> None:
    """One panel per stage: band, tone-level masks, centroids + Delaunay, spacing histogram, Gabor energy."""
    from PIL import Image, ImageDraw, ImageFont  # Pillow: only where an image is written

    st = result["_stages"]
    font = ImageFont.load_default(size=13)
    x = st["band"]
    sy, sx = tile / x.shape[0], tile / x.shape[1]

    def panel(arr: np.ndarray) -> Any:
        return Image.fromarray(arr).resize((tile, tile), Image.NEAREST)

    panels = [(panel(display(x)), "1 band (high-pass, 2 px scale)")]
    for lv, m in zip([lv["level"] for lv in result["levels"]], st["masks"]):
        panels.append((panel(np.repeat((m * 255).astype(np.uint8)[..., None], 3, axis=2)),
                       f"2 adaptive threshold {lv:+g} sd"))
    k = len(result["levels"]) // 2
    tri = panel(display(x, 4.0))
    d = ImageDraw.Draw(tri)
    pts, edges = st["points"][k], st["edges"][k]
    for a, b in edges:
        d.line([(pts[a, 1] * sx, pts[a, 0] * sy), (pts[b, 1] * sx, pts[b, 0] * sy)], fill=(60, 200, 255), width=1)
    for r, c in pts:
        d.ellipse([c * sx - 1.5, r * sy - 1.5, c * sx + 1.5, r * sy + 1.5], fill=(255, 80, 60))
    panels.append((tri, f"3 centroids + Delaunay ({len(pts)})"))
    hist = Image.new("RGB", (tile, tile), (16, 16, 16))
    d = ImageDraw.Draw(hist)
    lengths = st["lengths"][k]
    if len(lengths):
        counts, bins = np.histogram(lengths, bins=24)
        bw = (tile - 20) / len(counts)
        for i, cnt in enumerate(counts):
            h = (tile - 50) * cnt / max(counts.max(), 1)
            d.rectangle([10 + i * bw, tile - 30 - h, 10 + (i + 1) * bw - 2, tile - 30], fill=(94, 201, 98))
        med = result["levels"][k]["spacing_median_mm"]
        mx = 10 + (med - bins[0]) / (bins[-1] - bins[0]) * (tile - 20)
        d.line([(mx, 10), (mx, tile - 30)], fill=(255, 80, 60), width=2)
        d.text((10, tile - 24), f"{bins[0]:.2f} .. {bins[-1]:.2f} mm, median {med:.3f}", font=font, fill=(230, 230, 230))
    panels.append((hist, "3 spacing (Delaunay edges)"))
    e = st["gabor"]
    g = (e - e.min()) / max(e.max() - e.min(), 1e-30)
    img = (np.stack([g * 253 + 2, g * 200 + 20, (1 - g) * 120 + 20], axis=-1)).astype(np.uint8)
    gab = Image.fromarray(img).resize((tile, tile), Image.NEAREST)
    d = ImageDraw.Draw(gab)
    gi = result["gabor"]
    d.text((6, 6), "rows: frequency (low at top)\ncolumns: orientation 0..165 deg", font=font, fill=(0, 0, 0))
    panels.append((gab, f"4 Gabor: {gi['dominant_wavelength_mm']:.2f} mm, {gi['dominant_orientation_deg']:.0f} deg"))
    cols = 4
    rows = math.ceil(len(panels) / cols)
    sheet = Image.new("RGB", (cols * (tile + 8) + 8, rows * (tile + 28) + 8 + 60), (24, 24, 24))
    draw = ImageDraw.Draw(sheet)
    for i, (p, label) in enumerate(panels):
        r, c = divmod(i, cols)
        sheet.paste(p, (8 + c * (tile + 8), 8 + r * (tile + 28)))
        draw.text((8 + c * (tile + 8), 8 + r * (tile + 28) + tile + 4), label, font=font, fill=(230, 230, 230))
    sug = result["suggested"]["ruga_microstructure"]
    draw.text((8, sheet.height - 52), f"{result['exemplar']}  texel {result['texel_size'] * 1e3:g} mm", font=font,
              fill=(230, 230, 230))
    draw.text((8, sheet.height - 32), "suggested: " + ", ".join(f"{k}={v}" for k, v in sug.items()), font=font,
              fill=(230, 230, 230))
    save_image(sheet, path)


def format_result(result: dict[str, Any]) -> str:
    lines = [f"{result['exemplar']}: texel {result['texel_size'] * 1e3:g} mm, analysed at "
             f"{result['analysis_texel_mm']:g} mm per pixel"]
    lines.append(f"{'level':>6s} {'cover':>6s} {'features':>8s} {'per mm2':>8s} {'spacing mm':>10s} "
                 f"{'(quartiles)':>14s} {'nn cv':>6s}")
    for lv in result["levels"]:
        q = lv["spacing_quartiles_mm"] or [float("nan")] * 2
        lines.append(f"{lv['level']:+6.2f} {lv['cover']:6.3f} {lv['features']:8d} {lv['density_per_mm2']:8.2f} "
                     f"{(lv['spacing_median_mm'] or float('nan')):10.3f} {q[0]:6.3f}..{q[1]:6.3f} "
                     f"{(lv['nn_cv'] or float('nan')):6.3f}")
    g = result["gabor"]
    lines.append(f"Gabor bank: dominant wavelength {g['dominant_wavelength_mm']:.3f} mm "
                 f"({g['dominant_frequency_per_mm']:.3f} cycles/mm), orientation {g['dominant_orientation_deg']:.0f} "
                 f"deg (frequency direction, image axes), anisotropy {g['anisotropy']:.2f}")
    if not result["cells_resolved"]:
        lines.append(f"note: the plateaus are {result['levels'][len(result['levels']) // 2]['spacing_median_mm']:.2f} mm "
                     f"apart, under {MIN_RESOLVED_SPACING:g} analysed pixels: not resolved, cell_density is a lower bound")
    lines.append("suggested ruga_microstructure parameters:")
    for k, v in result["suggested"]["ruga_microstructure"].items():
        lines.append(f"  {k} = {v}")
    return "\n".join(lines)


def build_parser(p: argparse.ArgumentParser) -> argparse.ArgumentParser:
    p.description = __doc__.splitlines()[0].split(": ", 1)[1]
    p.formatter_class = argparse.RawDescriptionHelpFormatter
    p.epilog = "\n".join(__doc__.splitlines()[2:])
    p.add_argument("exemplar", help="height map (PNG, EXR, ...)")
    p.add_argument("--texel-size", type=float, default=0.12e-3, help="metres per pixel (default 0.12e-3, the skin scan)")
    p.add_argument("--levels", default=",".join(f"{v:g}" for v in DEFAULT_LEVELS),
                   help="tone levels above the local mean, in standard deviations (default 0.25,0.5,0.75; the middle one is reported)")
    p.add_argument("--block", type=int, default=15, help="adaptive-threshold window in analysed pixels (odd, default 15)")
    p.add_argument("--min-area", type=int, default=3, help="smallest feature in analysed pixels (default 3)")
    control.add_prep_arguments(p, metrics=False)
    p.add_argument("--json", dest="json_out", metavar="FILE", help="write the measurements and suggestions as JSON")
    p.add_argument("-o", dest="preset_out", metavar="FILE", help="write the suggested parameters as a preset entry JSON")
    p.add_argument("--figure", metavar="FILE.png", help="write a figure of every stage")
    return p


def run(args: argparse.Namespace) -> int:
    if args.texel_size <= 0:
        raise RugaError(f"--texel-size {args.texel_size}: expected metres per pixel > 0")
    try:
        levels = tuple(float(v) for v in args.levels.split(",") if v.strip())
    except ValueError:
        raise RugaError(f"--levels {args.levels}: expected comma-separated numbers") from None
    if not levels:
        raise RugaError("--levels: expected at least one level")
    if args.figure and not args.figure.lower().endswith(".png"):
        raise RugaError(f"--figure {args.figure}: the figure is a .png")
    img = load_grey(args.exemplar)
    result = analyse(img, args.texel_size, control.prep_from(args), levels, args.block, args.min_area,
                     args.exemplar)
    print(format_result(result))
    outputs = []
    if args.json_out:
        outputs.append((args.json_out, result))
    if args.preset_out:
        outputs.append((args.preset_out, {"description": f"Suggested by ruga analyze from {args.exemplar} "
                                          f"({args.texel_size * 1e3:g} mm texel).", **result["suggested"]}))
    for path, obj in outputs:
        write_json(path, obj)
        print(path, file=sys.stderr)
    if args.figure:
        figure(result, args.figure)
        print(args.figure, file=sys.stderr)
    return 0
