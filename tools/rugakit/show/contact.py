# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""``ruga contact``: a labelled contact sheet (PNG) of one shader output over an animation's frames.

Default: the tension map <stretch, compression, 0> of the elbow, rendered through the scene's camera at every
4th frame; ``--gif`` also writes the frames as an animated GIF. Progress goes to stderr, one line a frame.
"""

from __future__ import annotations

import argparse

from ..io.sheet import contact_sheet, save_gif, save_image, to_display
from ..io.usdmesh import read_stage
from ..render.bake import add_common_arguments, add_res_argument, parse_frames, parse_res, prepare
from ..render.camera import add_camera_arguments, apply_camera
from ..render.harness import Session
from ..site.errors import RugaError
from ..site.progress import track


def build_parser(p: argparse.ArgumentParser) -> argparse.ArgumentParser:
    p.description = __doc__.splitlines()[0].split(": ", 1)[1]
    add_common_arguments(p)
    add_camera_arguments(p)
    p.add_argument("--shader", default="ruga_wrinkles", help="shader (default ruga_wrinkles)")
    p.add_argument("--output", default="tension", help="shader output (default tension)")
    p.add_argument("--frames", default="1:25:4", help="frames: A:B[:STEP], A,B,C or all (default 1:25:4)")
    add_res_argument(p, [320, 240], "tile size")
    p.add_argument("--bake", action="store_true", help="bake UV space instead of rendering the camera")
    p.add_argument("--scale", type=float, default=2.0, help="display gain applied to the data (default 2)")
    p.add_argument("--cols", type=int, default=0, help="tiles per row (default: square-ish)")
    p.add_argument("--gif", help="also write the frames as an animated GIF")
    p.add_argument("-o", dest="out", required=True, help="contact sheet .png")
    return p


def run(args: argparse.Namespace) -> int:
    if not args.out.lower().endswith(".png"):
        raise RugaError(f"-o {args.out}: the contact sheet is a .png")
    iface, params, stage, scene = prepare(args, args.shader)
    iface.check_output(args.output)
    frames = parse_frames(args.frames, stage.start, stage.end)
    w, h = parse_res(args.res)
    session = Session(threads=args.threads, quiet=not args.verbose)
    session.load_stage(stage, args.subdivision, args.subdiv_levels, args.bind, args.rest_attribute)
    session.set_shader(iface, params)
    if not args.bake:
        apply_camera(session, stage, args, w, h)
    tiles, labels = [], []
    for f in track(frames, "contact", "frame", lambda f: f"frame {f:g}"):
        session.set_points(read_stage(scene, f))
        data = session.bake(args.output, w, h) if args.bake else session.render_output(args.output, w, h, 1)
        tiles.append(to_display(data, args.scale))
        labels.append(f"frame {f:g}")
    title = f"{iface.name}.{args.output} x{args.scale:g}  {scene.rsplit('/', 1)[-1]}"
    save_image(contact_sheet(tiles, labels, args.cols or None, title), args.out)
    print(args.out)
    if args.gif:
        save_gif(tiles, args.gif)
        print(args.gif)
    return 0
