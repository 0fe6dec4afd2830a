# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""``ruga iqa``: compare height maps with a battery of image-quality and texture-statistics metrics.

The first image is the reference, every further image a candidate. All go through the same preprocessing
(grey, high-pass, the 2 px scale and coarser, band energy normalised; docs/evaluation.md) and are scored by
each metric of :data:`rugakit.evaluate.texstats.METRICS`: full-reference ones (SSIM, MS-SSIM, GMSD; they assume the
images are registered, and central crops of a common size are compared) and texture statistics (STSIM-2,
radial power spectrum, gradient orientations, LBP, GLCM, sliced Wasserstein; registration-free). Each metric
is a *loss* (0 perfect, lower better) or an *index* (1 perfect, higher better). Output: a text table, JSON
(``--json``) and a candidates x metrics heatmap (``--heatmap``). ``--trusted REPORT`` marks the metrics the
control group did not trust; ``--control`` runs the control group itself (see ``ruga control``); ``--capture
jpeg:90`` records every candidate as the reference was recorded before comparing (``texstats.Capture``). Example::

    tools/ruga iqa data/skin_forehead_disp_512.png fitted.exr preset.exr --heatmap iqa.png --json iqa.json
"""

from __future__ import annotations

import argparse
import os
import sys
from typing import Any

import numpy as np

from ..io.sheet import save_image
from ..site.errors import RugaError
from . import control
from .texstats import Capture, METRICS, display, features_of, load_grey, select_metrics, write_json


def score(ref_path: str, cand_paths: list[str], prep: Any, metrics: list[Any],
          capture: Any = None) -> dict[str, Any]:
    """The table as a dict: reference, preprocessing, metrics and one row of values per candidate. ``capture``
    (a :class:`texstats.Capture`): each candidate is first recorded as the reference was, at its band depth."""
    ref_img = load_grey(ref_path)  # every file is read (and checked) before any metric runs
    cand_imgs = [load_grey(p) for p in cand_paths]
    ref = prep.apply(ref_img, ref_path)
    if capture is not None:
        band = capture.band(ref_img)
        cand_imgs = [capture.apply(img, band, p) for img, p in zip(cand_imgs, cand_paths)]
    cands = [prep.apply(img, p) for img, p in zip(cand_imgs, cand_paths)]
    ref_f = features_of(ref, metrics)
    rows = []
    for path, x in zip(cand_paths, cands):
        f = features_of(x, metrics)
        rows.append({"file": path, "size": [int(x.shape[1]), int(x.shape[0])],
                     "values": {m.name: float(m.compare(ref_f[m.name], f[m.name])) for m in metrics}})
    return {
        "reference": ref_path,
        "reference_size": [int(ref_img.shape[1]), int(ref_img.shape[0])],
        "preprocess": prep.as_dict(),
        **({"capture": capture.as_dict()} if capture is not None else {}),
        "metrics": [m.describe() for m in metrics],
        "candidates": rows,
        "_images": {"reference": ref, "candidates": cands},
    }


def mark_trust(result: dict[str, Any], report: dict[str, Any]) -> None:
    """Add each metric's control-group accuracy and trusted flag (from a ``ruga control`` report)."""
    for m in result["metrics"]:
        rm = report["metrics"].get(m["name"])
        if rm is not None:
            m["accuracy"] = rm["accuracy"]
            m["trusted"] = bool(rm["trusted"])
            m["different_median"] = rm["different_median"]
    result["control"] = {"threshold": report["threshold"], "trusted": report["trusted"]}


def format_table(result: dict[str, Any]) -> str:
    pre = result["preprocess"]
    metrics = result["metrics"]
    w = max([9] + [len(os.path.basename(r["file"])) for r in result["candidates"]])
    lines = [f"reference: {result['reference']} ({result['reference_size'][0]}x{result['reference_size'][1]}); "
             f"high-pass {pre['highpass']:g} px, scale {pre['scale']} px, band energy normalised"
             + (f"; candidates recorded as {Capture(**result['capture']).describe()}" if "capture" in result else "")]
    lines.append(f"{'candidate':{w}s} " + " ".join(f"{m['name']:>9s}" for m in metrics))
    lines.append(f"{'':{w}s} " + " ".join(f"{'loss v' if m['kind'] == 'loss' else 'index ^':>9s}" for m in metrics))
    if any("trusted" in m for m in metrics):
        lines.append(f"{'':{w}s} " + " ".join(f"{('trusted' if m.get('trusted') else 'UNTRUSTED'):>9s}"
                                              for m in metrics))
    lines.append("-" * (w + 10 * len(metrics)))
    for r in result["candidates"]:
        lines.append(f"{os.path.basename(r['file']):{w}s} " + " ".join(f"{r['values'][m['name']]:9.4g}" for m in metrics))
    lines.append("")
    lines.append("loss: 0 is perfect, lower is better; index: 1 is perfect, higher is better; "
                 "registered metrics (" + ", ".join(m["name"] for m in metrics if m["registered"]) +
                 ") compare pixel by pixel")
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------- heatmap
_VIRIDIS = np.array([(68, 1, 84), (59, 82, 139), (33, 145, 140), (94, 201, 98), (253, 231, 37)], np.float64)


def _colour(g: float) -> tuple[int, int, int]:
    """Viridis-like colour of goodness g in [0, 1] (dark: far from the reference, yellow: close)."""
    t = float(np.clip(g, 0.0, 1.0)) * (len(_VIRIDIS) - 1)
    i = min(int(t), len(_VIRIDIS) - 2)
    c = _VIRIDIS[i] + (t - i) * (_VIRIDIS[i + 1] - _VIRIDIS[i])
    return tuple(int(round(v)) for v in c)


def goodness(result: dict[str, Any]) -> np.ndarray:
    """(candidates, metrics) in [0, 1]: 1 identical to the reference, 0 as far as a different texture (the
    control group's median distance between textures) or, without a control report, the farthest candidate."""
    ms = result["metrics"]
    d = np.array([[METRICS[m["name"]].dissimilarity(r["values"][m["name"]]) for m in ms]
                  for r in result["candidates"]])
    scale = np.array([m.get("different_median") or 0.0 for m in ms])
    fallback = d.max(axis=0) if len(d) else np.ones(len(ms))
    scale = np.where(scale > 0, scale, np.where(fallback > 0, fallback, 1.0))
    return np.clip(1.0 - d / scale, 0.0, 1.0)


def heatmap(result: dict[str, Any], path: str, thumb: int = 96) -> None:
    """Candidates x metrics heatmap (the style of the paper's Fig. 5): a thumbnail per row, a value per cell,
    colour = goodness (see :func:`goodness`); untrusted metrics' headers are greyed and starred."""
    from PIL import Image, ImageDraw, ImageFont  # Pillow: only where an image is written

    ms = result["metrics"]
    rows = result["candidates"]
    g = goodness(result)
    font = ImageFont.load_default(size=13)
    small = ImageFont.load_default(size=11)
    pad, label_w, head_h = 6, 150, 54
    cell_w = 84
    width = pad + thumb + label_w + len(ms) * cell_w + pad
    height = pad + head_h + (len(rows) + 1) * (thumb + pad) + 40
    img = Image.new("RGB", (width, height), (24, 24, 24))
    draw = ImageDraw.Draw(img)

    def tile(x: np.ndarray) -> Any:
        t = Image.fromarray(display(x))
        return t.resize((thumb, thumb), Image.BILINEAR) if t.size != (thumb, thumb) else t

    x0 = pad + thumb + label_w
    for j, m in enumerate(ms):
        cx = x0 + j * cell_w
        untrusted = m.get("trusted") is False
        colour = (130, 130, 130) if untrusted else (235, 235, 235)
        draw.text((cx + 4, pad), m["name"] + ("*" if untrusted else ""), font=font, fill=colour)
        draw.text((cx + 4, pad + 17), "loss (low)" if m["kind"] == "loss" else "index (high)", font=small, fill=colour)
        if "accuracy" in m:
            draw.text((cx + 4, pad + 32), f"ctrl {m['accuracy']:.2f}", font=small, fill=colour)
    y = pad + head_h
    img.paste(tile(result["_images"]["reference"]), (pad, y))
    draw.multiline_text((pad + thumb + 6, y + 4), "reference\n" + _short(result["reference"]), font=font,
                        fill=(235, 235, 235), spacing=3)
    for i, (r, x) in enumerate(zip(rows, result["_images"]["candidates"])):
        y = pad + head_h + (i + 1) * (thumb + pad)
        img.paste(tile(x), (pad, y))
        draw.multiline_text((pad + thumb + 6, y + 4), _short(r["file"]), font=font, fill=(235, 235, 235), spacing=3)
        for j, m in enumerate(ms):
            cx = x0 + j * cell_w
            fill = _colour(g[i, j])
            draw.rectangle((cx, y, cx + cell_w - 3, y + thumb - 1), fill=fill)
            lum = 0.299 * fill[0] + 0.587 * fill[1] + 0.114 * fill[2]
            draw.text((cx + 6, y + thumb // 2 - 8), f"{r['values'][m['name']]:.4g}", font=font,
                      fill=(0, 0, 0) if lum > 140 else (255, 255, 255))
    note = ("colour: closeness to the reference (yellow: identical; dark: as far as another texture"
            + (" per the control group" if any("different_median" in m for m in ms) else ", here the farthest candidate")
            + "); * untrusted by the control group")
    draw.text((pad, height - 30), note, font=small, fill=(200, 200, 200))
    save_image(img, path)


def _short(path: str, width: int = 20) -> str:
    name = os.path.basename(path)
    return "\n".join(name[i:i + width] for i in range(0, len(name), width))


# --------------------------------------------------------------------------------------------------- CLI
def build_parser(p: argparse.ArgumentParser) -> argparse.ArgumentParser:
    p.description = __doc__.splitlines()[0].split(": ", 1)[1]
    p.formatter_class = argparse.RawDescriptionHelpFormatter
    p.epilog = "\n".join(__doc__.splitlines()[2:])
    p.add_argument("images", nargs="*", metavar="IMAGE", help="reference, then candidates (PNG, EXR, TIFF, ...)")
    p.add_argument("--json", dest="json_out", metavar="FILE", help="write the table (or control report) as JSON")
    p.add_argument("--heatmap", metavar="FILE.png", help="write the candidates x metrics heatmap")
    p.add_argument("--trusted", metavar="REPORT.json", help="a `ruga control --json` report: mark untrusted metrics")
    p.add_argument("--control", action="store_true",
                   help="run the control group (on IMAGEs as [NAME=]FILE, or the default set) instead")
    p.add_argument("--capture", metavar="SPEC", default="none",
                   help="record each candidate as the reference was before comparing: jpeg:Q, 8bit, 16bit or none "
                        "(default; the skin scans: jpeg:90, docs/evaluation.md)")
    control.add_arguments(p, files=False)
    control.add_prep_arguments(p)
    return p


def run(args: argparse.Namespace) -> int:
    if args.control:
        if args.heatmap or args.trusted:
            raise RugaError("--control writes the control report (text, --json); --heatmap and --trusted need images")
        report = control.report_from(args, args.images)
        print(control.format_report(report))
        if args.json_out:
            write_json(args.json_out, report)
        return 0
    if len(args.images) < 2:
        raise RugaError("expected a reference image and at least one candidate (or --control)")
    if args.heatmap and not args.heatmap.lower().endswith(".png"):
        raise RugaError(f"--heatmap {args.heatmap}: the heatmap is a .png")
    metrics = select_metrics(args.metrics)
    capture = Capture.parse(args.capture, args.highpass)
    trust = control.read_report(args.trusted) if args.trusted else None
    result = score(args.images[0], args.images[1:], control.prep_from(args), metrics, capture)
    if trust is not None:
        mark_trust(result, trust)
    print(format_table(result))
    if args.json_out:
        write_json(args.json_out, result)
        print(args.json_out, file=sys.stderr)
    if args.heatmap:
        heatmap(result, args.heatmap)
        print(args.heatmap, file=sys.stderr)
    return 0
