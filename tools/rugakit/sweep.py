# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""``ruga sweep``: a labelled contact sheet over a grid of two shader parameters (rho x omega by default).

Each tile is one bake (UV space) or render (the scene's camera) of one output with the two parameters set;
everything else comes from ``--preset`` and ``--param``. One renderer process does every tile; progress is
printed per tile; finished tiles are cached in ``<out>.tiles/`` so an interrupted sweep resumes. Example::

    tools/ruga sweep plane_uniaxial_compress --x rho=0.0001,0.0003,0.0006 --y omega=100,250,500 -o sweep.png
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import shutil
from typing import Any

from .bake import add_common_arguments, add_res_argument, check_output_dir, parse_res, prepare, warn_unread
from .camera import add_camera_arguments, apply_camera
from .errors import RugaError
from .progress import note, track


def parse_axis(text: str) -> tuple[str, list[str]]:
    """``NAME=v1,v2,...`` -> (NAME, [v1, v2, ...])."""
    name, sep, values = text.partition("=")
    vals = [v.strip() for v in values.split(",") if v.strip()]
    if not sep or not name or not vals:
        raise RugaError(f"{text}: expected NAME=v1,v2,...")
    return name.strip(), vals


def build_parser(p: argparse.ArgumentParser) -> argparse.ArgumentParser:
    p.description = __doc__.splitlines()[0].split(": ", 1)[1]
    add_common_arguments(p)
    add_camera_arguments(p)
    p.add_argument("--shader", default="ruga_wrinkles", help="shader (default ruga_wrinkles)")
    p.add_argument("--output", default="height", help="output to show (default height)")
    p.add_argument("--x", default="rho=0.0001,0.0003,0.0006,0.001", help="column parameter NAME=v1,v2,...")
    p.add_argument("--y", default="omega=100,250,500", help="row parameter NAME=v1,v2,...")
    add_res_argument(p, [192], "tile size")
    p.add_argument("--bake", action="store_true", help="bake UV space instead of rendering the camera")
    p.add_argument("--scale", type=float, default=None,
                   help="display gain (default: 0.5/max|value| over all tiles, signed data centred on grey)")
    p.add_argument("-o", dest="out", required=True, help="contact sheet .png")
    p.add_argument("--keep-tiles", action="store_true",
                   help="keep the tile cache (<out>.tiles/) after success; an interrupted sweep always resumes from it")
    return p


def sweep_tiles(args: argparse.Namespace) -> tuple[list[Any], list[str], int, str]:
    """Render every tile; returns (data arrays, labels, columns, title)."""
    from .harness import Session

    xname, xvals = parse_axis(args.x)
    yname, yvals = parse_axis(args.y)
    iface, params, stage, scene = prepare(args, args.shader)
    iface.check_output(args.output)
    for n in (xname, yname):
        if n not in iface.inputs:
            raise RugaError(f"shader {iface.name} has no parameter '{n}' (parameters: {', '.join(iface.inputs)})")
    for flag, n, vals in (("--x", xname, xvals), ("--y", yname, yvals)):
        for v in vals:
            if not args.no_param_check:
                iface.check_value(n, iface.coerce(n, v), f"{flag} {n}={v}")
    axes = {xname: iface.coerce(xname, xvals[0]), yname: iface.coerce(yname, yvals[0])}
    warn_unread(iface, dict(params, **axes), axes)
    w, h = parse_res(args.res)
    session = Session(threads=args.threads, quiet=not args.verbose)
    session.load_stage(stage, args.subdivision, args.subdiv_levels, args.bind, args.rest_attribute)
    if not args.bake:
        apply_camera(session, stage, args, w, h)
    from .harness import read_exr, write_exr

    cache = args.out + ".tiles"
    os.makedirs(cache, exist_ok=True)
    tiles, labels = [], []
    grid = [(xv, yv) for yv in yvals for xv in xvals]
    for xv, yv in track(grid, "sweep", "tile", lambda t: f"{xname}={t[0]} {yname}={t[1]}"):
        tile_params = dict(params, **{xname: iface.coerce(xname, xv), yname: iface.coerce(yname, yv)})
        key = hashlib.sha256(json.dumps([iface.name, args.output, scene, args.frame, args.bake, w, h,
                                         sorted(tile_params.items())], default=str).encode()).hexdigest()[:16]
        tile_path = os.path.join(cache, f"tile_{key}.exr")
        if os.path.exists(tile_path):
            note("sweep", f"{xname}={xv} {yname}={yv} (cached)")
            data = read_exr(tile_path)
        else:
            session.set_shader(iface, tile_params)
            data = session.bake(args.output, w, h) if args.bake else session.render_output(args.output, w, h, 1)
            write_exr(tile_path, data)
        tiles.append(data)
        labels.append(f"{xname}={xv}\n{yname}={yv}")
    title = f"{iface.name}.{args.output}  {scene.rsplit('/', 1)[-1]}" + (f"  preset {args.preset}" if args.preset else "")
    return tiles, labels, len(xvals), title


def run(args: argparse.Namespace) -> int:
    from .sheet import contact_sheet, display_data, save_image

    if not args.out.lower().endswith(".png"):
        raise RugaError(f"-o {args.out}: the contact sheet is a .png")
    check_output_dir(args.out)
    try:
        tiles, labels, cols, title = sweep_tiles(args)
    except BaseException:
        cache = args.out + ".tiles"
        if os.path.isdir(cache) and not os.listdir(cache):  # nothing to resume from: leave nothing behind
            os.rmdir(cache)
        raise
    shown, note = display_data(tiles, args.scale)
    title += "  " + note
    save_image(contact_sheet(shown, labels, cols, title), args.out)
    if not args.keep_tiles:
        shutil.rmtree(args.out + ".tiles", ignore_errors=True)
    print(args.out)
    return 0
