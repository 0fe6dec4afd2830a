# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""``ruga control``: the control group that decides which texture metrics to trust.

A metric is trusted only if it ranks two crops of the same texture as more similar than a crop of that texture
and a crop of another: every texture of the control set is cut into non-overlapping crops; for each texture T,
each ordered pair (a, b) of its crops and each crop c of another texture makes a triplet, and the metric gets
it right when d(a, b) < d(a, c) (a tie counts one half). Accuracy = the fraction of triplets right, per texture,
averaged over the textures (a texture given as several images counts once); a metric is
trusted when its accuracy reaches the threshold (0.9 by default). Every crop goes through the same
preprocessing as the images ``ruga iqa`` and ``ruga fit`` compare, on its own.

The default control set is the repository's copies of the real exemplars (data: the skin scan, leather,
and scikit-image's brick, grass and gravel; provenance in data/README.md). ``ruga iqa --control`` runs
the same report.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from typing import Any, Iterable

import numpy as np

from ..site.errors import RugaError
from ..site.paths import DATA_DIR, REPO_ROOT
from .texstats import METRICS, Prep, features_of, load_grey, select_metrics, write_json

DEFAULT_DIR = DATA_DIR
#: (texture, file in DEFAULT_DIR)
DEFAULT_SET = (
    ("skin", "skin_forehead_disp_512.png"),
    ("leather", "leather037_roughness_512.png"),
    ("brick", "control_brick.png"),
    ("grass", "control_grass.png"),
    ("gravel", "control_gravel.png"),
)
#: Exemplars in data whose creases are bright (roughness maps, data/README.md): read as height =
#: 1 - grey (:func:`load_exemplar`) wherever they are fitted or scored as exemplars (``ruga fit --negate``, the
#: fitted-preset tests, the exemplar sheet). As a plain control texture (DEFAULT_SET) the file is read as is.
CREASES_BRIGHT = ("leather037_roughness_512.png", "leather037_roughness_br_512.png")
#: How the skin scans in data were recorded (data/README.md: 8-bit JPEG, quality about 90), as a
#: ``texstats.Capture`` spec: ``ruga fit --capture`` for them, the fitted-preset tests, the fit sheet.
SCAN_CAPTURE = "jpeg:90"
DEFAULT_CROP = 256
DEFAULT_THRESHOLD = 0.9


def default_files() -> list[tuple[str, str]]:
    return [(name, os.path.join(DEFAULT_DIR, f)) for name, f in DEFAULT_SET]


def named_paths(items: list[str], what: str, hint: str = "") -> list[tuple[str, str]]:
    """``[NAME=]FILE`` items -> (name, path); the name defaults to the file's stem and must be unique
    (`what` names the items in the error, `hint` is appended to it)."""
    out = []
    for item in items:
        name, sep, path = item.partition("=")
        if not sep:
            name, path = os.path.splitext(os.path.basename(item))[0], item
        out.append((name, path))
    names = [n for n, _ in out]
    if len(set(names)) != len(names):
        raise RugaError(f"{what} must have distinct names (got {', '.join(names)}){hint}")
    return out


def parse_files(items: list[str]) -> list[tuple[str, str]]:
    """``[NAME=]FILE`` items -> (texture, path); the name defaults to the file's stem."""
    out = named_paths(items, "control textures")
    if len(out) < 2:
        raise RugaError("the control group needs at least two textures")
    return out


def grid_crops(img: np.ndarray, size: int) -> list[np.ndarray]:
    """Non-overlapping ``size`` x ``size`` crops on a grid, centred in the image."""
    h, w = img.shape
    ny, nx = h // size, w // size
    y0, x0 = (h - ny * size) // 2, (w - nx * size) // 2
    return [img[y0 + j * size:y0 + (j + 1) * size, x0 + i * size:x0 + (i + 1) * size]
            for j in range(ny) for i in range(nx)]


def load_exemplar(path: str, negate: bool = False) -> np.ndarray:
    """An exemplar as a height map: the image's grey (``texstats.load_grey``), or ``1 - grey`` when ``negate``.

    Negation is for maps whose creases are *bright* (a roughness or cavity map, e.g. ambientCG's Leather 037
    roughness): read as height ~ 1 - roughness, their creases are low, as the shaders' furrows are. Several
    compared statistics (LBP's sign comparisons, SWD's value distributions) are not polarity-blind, so a map of
    the other polarity would be judged partly on its sign. The one place a tool turns an image into an exemplar
    height (the control group, ``ruga fit``'s references and baselines)."""
    grey = load_grey(path)
    return 1.0 - grey if negate else grey


def run_control(files: list[tuple[str, str]], crop: int = DEFAULT_CROP, prep: Any = None,
                metrics: list[Any] | None = None, threshold: float = DEFAULT_THRESHOLD,
                progress: bool = False, negate: Iterable[str] = ()) -> dict[str, Any]:
    """The control-group report (a JSON-able dict): per metric accuracy, trusted flag and distance scales.
    ``negate``: the files read as ``1 - grey`` (:func:`load_exemplar`)."""
    prep = prep or Prep()
    metrics = metrics or list(METRICS.values())
    negated = {os.path.abspath(p) for p in negate}
    labels, feats, textures = [], [], []
    # every file is read (and checked) before any work
    images = [load_exemplar(path, os.path.abspath(path) in negated) for _, path in files]
    for (name, path), img in zip(files, images):
        pieces = grid_crops(img, crop)
        if len(pieces) < 2:
            raise RugaError(f"{path}: {img.shape[1]}x{img.shape[0]} px gives fewer than two {crop} px crops; "
                            "use a smaller --crop")
        for k, piece in enumerate(pieces):
            feats.append(features_of(prep.apply(piece, f"{path} crop {k}"), metrics))
            labels.append(name)
        textures.append({"name": name, "file": os.path.relpath(path, REPO_ROOT) if path.startswith(REPO_ROOT)
                         else path, "size": [int(img.shape[1]), int(img.shape[0])], "crops": len(pieces),
                         **({"negated": True} if os.path.abspath(path) in negated else {})})
        if progress:
            print(f"ruga control: {name}: {len(pieces)} crops", file=sys.stderr, flush=True)
    labels_a = np.asarray(labels)
    n = len(feats)
    report_metrics: dict[str, Any] = {}
    for m in metrics:
        t0 = time.perf_counter()
        d = np.zeros((n, n))
        for i in range(n):
            for j in range(i + 1, n):
                d[i, j] = d[j, i] = m.dissimilarity(m.compare(feats[i][m.name], feats[j][m.name]))
        right = total = 0.0
        per_texture = {}
        same_all, diff_all = [], []
        for tex in dict.fromkeys(labels):
            t_right = t_total = 0.0
            members = np.flatnonzero(labels_a == tex)
            others = np.flatnonzero(labels_a != tex)
            for a in members:
                pos = d[a, members[members != a]]
                neg = d[a, others]
                t_right += float(np.sum(pos[:, None] < neg[None, :]) + 0.5 * np.sum(pos[:, None] == neg[None, :]))
                t_total += pos.size * neg.size
                same_all.extend(pos.tolist())
                diff_all.extend(neg.tolist())
            per_texture[tex] = t_right / t_total
            right += t_right
            total += t_total
        # balanced: the mean over textures, so a texture given as several images (many crops) counts once; with
        # equal crop counts this is the fraction of all triplets that are right
        accuracy = float(np.mean(list(per_texture.values())))
        report_metrics[m.name] = {
            **m.describe(),
            "accuracy": accuracy,
            "per_texture": per_texture,
            "same_median": float(np.median(same_all)),
            "different_median": float(np.median(diff_all)),
            "trusted": bool(accuracy >= threshold),
            "seconds": time.perf_counter() - t0,
        }
    return {
        "threshold": threshold,
        "crop": crop,
        "preprocess": prep.as_dict(),
        "textures": textures,
        "triplets": int(total),
        "metrics": report_metrics,
        "trusted": [k for k, v in report_metrics.items() if v["trusted"]],
    }


def format_report(report: dict[str, Any]) -> str:
    """The report as a text table."""
    tex = list(dict.fromkeys(t["name"] for t in report["textures"]))  # a texture may come from several images
    pre = report["preprocess"]
    crops = ", ".join(f"{name} x{sum(t['crops'] for t in report['textures'] if t['name'] == name)}" for name in tex)
    lines = [
        f"control group: {len(tex)} textures ({crops}), "
        f"{report['crop']} px crops, {report['triplets']} triplets; high-pass {pre['highpass']:g} px, "
        f"scale {pre['scale']} px",
        f"a metric is trusted when it ranks same-texture crops closer than other textures in >= "
        f"{report['threshold']:.0%} of the triplets (mean over textures)",
        "",
    ]
    head = f"{'metric':8s} {'kind':5s} {'reg':3s} {'accuracy':>8s}  " + " ".join(f"{t[:7]:>7s}" for t in tex) + \
        f"  {'d_same':>8s} {'d_other':>8s}  verdict"
    lines.append(head)
    lines.append("-" * len(head))
    for name, m in report["metrics"].items():
        per = " ".join(f"{m['per_texture'][t]:7.3f}" for t in tex)
        verdict = "trusted" if m["trusted"] else "UNTRUSTED"
        lines.append(f"{name:8s} {m['kind']:5s} {'yes' if m['registered'] else 'no':3s} {m['accuracy']:8.3f}  {per}"
                     f"  {m['same_median']:8.4g} {m['different_median']:8.4g}  {verdict}")
    lines.append("")
    lines.append(f"trusted: {', '.join(report['trusted']) or 'none'}")
    return "\n".join(lines)


def read_report(path: str) -> dict[str, Any]:
    """A report written by ``ruga control --json`` (checked enough to be used)."""
    if not os.path.isfile(path):
        raise RugaError(f"{path}: no such file")
    try:
        with open(path, encoding="utf-8") as fh:
            report = json.load(fh)
        report["metrics"], report["trusted"]  # noqa: B018
    except (OSError, json.JSONDecodeError, KeyError, TypeError) as exc:
        raise RugaError(f"{path}: not a control-group report ({exc.__class__.__name__}: {exc})") from None
    return report


def add_arguments(p: argparse.ArgumentParser, files: bool = True, crop: bool = True) -> None:
    """The control group's options (shared with ``ruga iqa --control`` and ``ruga fit``)."""
    if files:
        p.add_argument("files", nargs="*", metavar="[NAME=]IMAGE",
                       help="control textures (default: the exemplar copies in data/)")
    if crop:
        p.add_argument("--crop", type=int, default=DEFAULT_CROP,
                       help=f"control-group crop size in input pixels (default {DEFAULT_CROP})")
    p.add_argument("--threshold", type=float, default=DEFAULT_THRESHOLD,
                   help=f"control-group accuracy a metric needs to be trusted (default {DEFAULT_THRESHOLD})")


def add_prep_arguments(p: argparse.ArgumentParser, metrics: bool = True) -> None:
    """Preprocessing options (every tool that compares or analyses images; docs/evaluation.md)."""
    p.add_argument("--highpass", type=float, default=8.0, help="high-pass sigma in input pixels (default 8; 0: off)")
    p.add_argument("--scale", type=int, default=2, help="finest compared scale in input pixels (default 2)")
    if metrics:
        p.add_argument("--metrics", default="all", help="comma-separated metric names (default: all)")


def prep_from(args: argparse.Namespace) -> Any:
    if args.highpass < 0:
        raise RugaError(f"--highpass {args.highpass}: expected >= 0")
    if args.scale < 1:
        raise RugaError(f"--scale {args.scale}: expected >= 1")
    return Prep(highpass=args.highpass, scale=args.scale)


def report_from(args: argparse.Namespace, files: list[str] | None = None) -> dict[str, Any]:
    """Run the control group as the options say."""
    if args.crop < 16:
        raise RugaError(f"--crop {args.crop}: expected at least 16 px")
    if not 0.0 <= args.threshold <= 1.0:
        raise RugaError(f"--threshold {args.threshold}: expected 0..1")
    chosen = parse_files(files) if files else default_files()
    return run_control(chosen, args.crop, prep_from(args), select_metrics(args.metrics), args.threshold,
                       progress=True)


def build_parser(p: argparse.ArgumentParser) -> argparse.ArgumentParser:
    p.description = __doc__.splitlines()[0].split(": ", 1)[1]
    add_arguments(p)
    add_prep_arguments(p)
    p.add_argument("--json", dest="json_out", metavar="FILE", help="write the report as JSON")
    return p


def run(args: argparse.Namespace) -> int:
    report = report_from(args, args.files)
    print(format_report(report))
    if args.json_out:
        write_json(args.json_out, report)
        print(args.json_out, file=sys.stderr)
    return 0
