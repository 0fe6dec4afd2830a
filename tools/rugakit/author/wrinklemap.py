# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""``ruga wrinklemap``: make an authored wrinkle map without sculpting, and check the maps a render names.

``ruga wrinklemap SCENE --frame F [--preset P] [--param K=V] -o MAP.tx`` bakes ruga_wrinkles' physical folds at a
peak expression (frame F) into a height map, finds its direction, the dominant direction of its gradient (the
principal axis of the structure tensor sum grad h grad h^T over the UV map: folds' slopes point across their
crests, along the compression), and writes the bump-slopes texture ruga_wrinklemaps reads (tools/ruga b2r:
height, slopes and their moments), with that angle recorded as ``ruga:compression_angle`` (degrees in UV
space, from +s towards +t) for ``mapN_direction = "map"``. ``--udim auto`` (or a list) bakes one tile per file,
the output name holding ``<UDIM>``; the angle is the tiles' together.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile

import numpy as np

from ..contract.wiring import MAP_ANGLE_ATTRIBUTE
from ..io.exr import write_exr
from ..render.bake import (add_common_arguments, add_res_argument, check_output_dir, parse_res, parse_udim, prepare,
                           tile_path)
from ..render.harness import Session
from ..site.bpyenv import ensure_bpy_site
from ..site.errors import RugaError
from ..site.paths import UDIM_TOKEN
from .b2r import make_moments

def dominant_angle(height: np.ndarray, covered: np.ndarray) -> float:
    """The dominant gradient direction of a baked height (rows: v down the image) in degrees in UV space from +s
    towards +t, in [0, 180): the principal axis of sum grad h grad h^T over the covered pixels."""
    hv, hs = np.gradient(height.astype(np.float64))  # per pixel; d/dt = -d/d(row)
    ht = -hv
    m = covered & np.isfinite(hs) & np.isfinite(ht)
    jss, jtt, jst = float((hs[m] ** 2).sum()), float((ht[m] ** 2).sum()), float((hs[m] * ht[m]).sum())
    if jss + jtt <= 0.0:
        raise RugaError("the baked height is flat: no folds at this frame (pick a frame where the skin compresses)")
    return math.degrees(0.5 * math.atan2(2.0 * jst, jss - jtt)) % 180.0


def mask_at(path: str, channel: int, w: int, h: int) -> np.ndarray:
    """A mask texture's channel at a bake's pixel centres (nearest texel; both span the tile's UV square with
    row 0 at v = 1), as booleans (above 0.5)."""
    ensure_bpy_site()
    import OpenImageIO as oiio  # bpy's own library: on the path once site.bpyenv puts bpy's site first

    buf = oiio.ImageBuf(path)
    if buf.has_error or buf.spec().nchannels == 0:
        raise RugaError(f"--mask {path}: not a readable image")
    img = buf.get_pixels(oiio.FLOAT)
    if channel >= img.shape[2]:
        raise RugaError(f"--mask-channel {channel}: {path} has {img.shape[2]} channels")
    rows = np.minimum(((np.arange(h) + 0.5) / h * img.shape[0]).astype(int), img.shape[0] - 1)
    cols = np.minimum(((np.arange(w) + 0.5) / w * img.shape[1]).astype(int), img.shape[1] - 1)
    return img[np.ix_(rows, cols)][..., channel] > 0.5


def build_parser(p: argparse.ArgumentParser) -> argparse.ArgumentParser:
    p.description = ("Bake ruga_wrinkles' folds at a peak frame into a wrinkle map for ruga_wrinklemaps: a "
                     "bump-slopes texture recording its dominant direction (ruga:compression_angle).")
    add_common_arguments(p)
    add_res_argument(p, [1024], "map size")
    p.add_argument("--udim", metavar="TILES", help="one map per UDIM tile: 'auto' (the tiles the UVs touch), "
                                                   "1001,1002 or 1001-1012; -o holds the <UDIM> token")
    p.add_argument("--mask", metavar="FILE", help="a region mask texture (same UV layout, <UDIM> allowed): the "
                                                   "direction is taken where it is above 0.5 (the map is not cut)")
    p.add_argument("--mask-channel", type=int, default=0, help="the mask's channel (0 R, 1 G, 2 B, 3 A)")
    p.add_argument("--keep-height", action="store_true", help="keep the baked height EXR beside the map (.height.exr)")
    p.add_argument("-o", dest="out", required=True, metavar="MAP.tx", help="the map to write (.tx)")
    return p


def run(args: argparse.Namespace) -> int:
    w, h = parse_res(args.res)
    if args.frame is None:
        raise RugaError("--frame: name the peak frame to bake the folds of (a map of the rest pose is flat)")
    iface, params, stage, scene = prepare(args, "ruga_wrinkles")
    tiles = parse_udim(args.udim, stage) if args.udim else [1001]
    if args.udim and UDIM_TOKEN not in args.out:
        raise RugaError(f"-o {args.out}: with --udim the map's name needs the {UDIM_TOKEN} token")
    for t in tiles:
        if args.mask and not os.path.isfile(tile_path(args.mask, t)):
            raise RugaError(f"--mask {args.mask}: no such file {tile_path(args.mask, t)}")
        check_output_dir(tile_path(args.out, t))
    session = Session(threads=args.threads, quiet=not args.verbose)
    session.load_stage(stage, args.subdivision, args.subdiv_levels, args.bind, args.rest_attribute)
    session.set_shader(iface, params)
    baked = {}
    for t in tiles:
        covered = session.bake("coverage", w, h, t)[..., 0] > 0
        if args.mask:
            covered &= mask_at(tile_path(args.mask, t), args.mask_channel, w, h)
        baked[t] = (session.bake("height", w, h, t)[..., 0], covered)
    angle = dominant_angle(np.concatenate([b[0] for b in baked.values()], axis=1),
                           np.concatenate([b[1] for b in baked.values()], axis=1))
    attrs = {MAP_ANGLE_ATTRIBUTE: angle, "ruga:scene": os.path.basename(scene), "ruga:frame": args.frame}
    for t, (height, _) in baked.items():
        out = tile_path(args.out, t)
        keep = os.path.splitext(out)[0] + ".height.exr"
        with tempfile.TemporaryDirectory(prefix="ruga-wrinklemap-") as tmp:
            exr = keep if args.keep_height else os.path.join(tmp, "height.exr")
            write_exr(exr, height[..., None], {MAP_ANGLE_ATTRIBUTE: f"{angle:.4f}"})
            make_moments(exr, out, attributes=attrs)
        print(out)
    print(f"ruga wrinklemap: compression angle {angle:.1f} degrees (ruga:compression_angle)", file=sys.stderr)
    return 0
