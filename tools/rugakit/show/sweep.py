# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""``ruga sweep``: a labelled contact sheet over a grid of two shader parameters (rho x omega by default).

Each tile is one bake (UV space) or render (the scene's camera) of one output with the two parameters set;
everything else comes from ``--preset`` and ``--param``. One renderer process does every tile (or the workers of
a Dask cluster, ``--scheduler``); progress is printed per tile; finished tiles are cached in ``<out>.tiles/`` so
an interrupted sweep resumes. Example::

    tools/ruga sweep plane_uniaxial_compress --x rho=0.0001,0.0003,0.0006 --y omega=100,250,500 -o sweep.png
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import shutil
from typing import Any

from ..io.exr import read_exr, write_exr
from ..io.sheet import contact_sheet, display_data, save_image
from ..io.usdmesh import read_stage
from ..render.bake import add_common_arguments, add_res_argument, check_output_dir, parse_res, prepare, warn_unread
from ..render.camera import add_camera_arguments, apply_camera
from ..render.harness import Session
from ..render.process import run_task
from ..site.errors import RugaError
from ..site.progress import note, track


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
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="render the tiles on the Dask scheduler at ADDRESS (tcp://host:8786) (docs/cluster.md)")
    p.add_argument("--keep-tiles", action="store_true",
                   help="keep the tile cache (<out>.tiles/) after success; an interrupted sweep always resumes from it")
    return p


def sweep_tiles(args: argparse.Namespace) -> tuple[list[Any], list[str], int, str]:
    """Render every tile not in the cache (here, or on ``--scheduler``'s cluster); returns (data arrays, labels,
    columns, title)."""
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
    cache = args.out + ".tiles"
    os.makedirs(cache, exist_ok=True)
    tasks, labels = [], []
    for yv in yvals:
        for xv in xvals:
            tile_params = dict(params, **{xname: iface.coerce(xname, xv), yname: iface.coerce(yname, yv)})
            key = hashlib.sha256(json.dumps([iface.name, args.output, scene, args.frame, args.bake, w, h,
                                             sorted(tile_params.items())], default=str).encode()).hexdigest()[:16]
            tasks.append({"args": args, "scene": scene, "iface": iface, "params": tile_params, "res": (w, h),
                          "path": os.path.join(cache, f"tile_{key}.exr"), "label": f"{xname}={xv} {yname}={yv}"})
            labels.append(f"{xname}={xv}\n{yname}={yv}")
    todo = []
    for t in tasks:
        if os.path.exists(t["path"]):
            note("sweep", f"{t['label']} (cached)")
        else:
            todo.append(t)
    if args.scheduler:
        _sweep_on_cluster(args.scheduler, todo)
    elif todo:
        renderer = TileRenderer(todo[0])
        for t in track(todo, "sweep", "tile", lambda t: t["label"]):
            renderer.render(t)
    tiles = [read_exr(t["path"]) for t in tasks]
    title = f"{iface.name}.{args.output}  {scene.rsplit('/', 1)[-1]}" + (f"  preset {args.preset}" if args.preset else "")
    return tiles, labels, len(xvals), title


class TileRenderer:
    """A renderer session holding a sweep's scene (and camera): renders tile after tile into the cache, here or in
    a cluster worker."""

    def __init__(self, task: dict[str, Any]) -> None:
        args = task["args"]
        stage = read_stage(task["scene"], args.frame)
        self.session = Session(threads=args.threads, quiet=not args.verbose)
        self.session.load_stage(stage, args.subdivision, args.subdiv_levels, args.bind, args.rest_attribute)
        if not args.bake:
            apply_camera(self.session, stage, args, *task["res"])

    def render(self, task: dict[str, Any]) -> str:
        """One tile into its cache file (atomically); returns its path."""
        args, (w, h) = task["args"], task["res"]
        self.session.set_shader(task["iface"], task["params"])
        data = self.session.bake(args.output, w, h) if args.bake else self.session.render_output(args.output, w, h, 1)
        write_exr(task["path"], data)
        return task["path"]


def sweep_task(task: dict[str, Any]) -> dict[str, Any]:
    """One tile in a cluster worker; the worker keeps its session for the next tile of the same sweep."""
    setup = {k: v for k, v in vars(task["args"]).items() if k not in ("layers", "x", "y")}
    key = json.dumps([task["scene"], task["res"], setup], sort_keys=True, default=str)
    run_task("sweep", key, lambda: TileRenderer(task), lambda renderer: renderer.render(task))
    return task


def _sweep_on_cluster(address: str, todo: list[dict[str, Any]]) -> None:
    """The tiles on the scheduler at ``address``, with a progress bar here."""
    # distributed is imported here, not at the top: a local sweep does not pay for starting it
    from ..render import cluster  # Dask: only with --scheduler

    try:
        with cluster.DaskPool(address) as pool:
            for _ in track(pool.imap_unordered(sweep_task, todo), "sweep", "tile", lambda t: t["label"],
                           total=len(todo)):
                pass
    finally:
        cluster.remove_stale([t["path"] for t in todo])


def run(args: argparse.Namespace) -> int:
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
