# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""``ruga bake``: evaluate a compiled shader over the UV space of a USD scene into 32-bit float EXRs.

Pixel (column c, row r, row 0 at the top of the file) holds the shader at st = ((c+0.5)/W, 1 - (r+0.5)/H)
(Blender's bake samples 0.001 and 0.002 pixels past that centre; ``--backend glsl`` samples the same point).
With ``--udim`` each UDIM tile (1001 + u + 10 v) is baked into its own file, the ``<UDIM>`` token of the
output name replaced by the tile number, pixel (c, r) of tile (u, v) at st = (u + (c+0.5)/W, v + 1 - (r+0.5)/H).
A float output is one channel ``Y``; a color/vector/point/normal output is ``R``,``G``,``B``. Pixels no UV
chart covers are 0 (``-o coverage=FILE`` writes the chart mask). Same command, same bytes.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import sys
from typing import Any

import numpy as np

from ..contract.interface import ShaderInterface
from ..contract.presets import preset_values
from ..io.colour import DATA_TAGS
from ..io.exr import write_exr
from ..io.sheet import display_data, save_image
from ..io.udim import udim_offset, udim_tiles
from ..io.usdmesh import read_stage, rest_frame_warning, rest_frames_warning
from ..site.errors import RugaError
from ..site.paths import UDIM_TOKEN, resolve_scene
from ..site.progress import note, track
from .camera import check_camera_args, pick_camera, view_frame
from .glslbake import bake_glsl, check_glsl_job
from .harness import Session
from .mapcheck import check_maps
from .process import run_task


def add_common_arguments(p: argparse.ArgumentParser) -> None:
    """Arguments shared by ``bake`` and ``render``."""
    p.add_argument("scene", help="a .usda/.usdc/.usd file, or the name of a scene in scenes/ (e.g. elbow)")
    p.add_argument("--frame", type=float, default=None, help="time code of the deformed pose (default: start)")
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                   help="set a shader parameter: every layer that has NAME (render --beauty --micro has two), or "
                        "one layer with LAYER.NAME=VALUE (LAYER: maps, wrinkles, micro, or a shader name)")
    p.add_argument("--preset", help="apply a named preset (explicit --param values override it)")
    p.add_argument(
        "--subdivision",
        choices=("auto", "none"),
        default="auto",
        help="auto: catmullClark meshes become render-time subdivision surfaces; none: render the cages",
    )
    p.add_argument("--subdiv-levels", type=int, default=2, help="Catmull-Clark levels for subdivision meshes")
    p.add_argument("--threads", type=int, default=0, help="render threads (0: all cores)")
    p.add_argument("--allow-static-rest", action="store_true", help="accept a mesh with no rest pose (Pref = P)")
    p.add_argument("--bind", choices=("param", "lookup", "none"), default="param",
                   help="how the rest pose reaches the shader, as hosts do it: param, an Attribute node into the "
                        "Pref parameter; lookup, the shader's own getattribute of the attribute's name; none, "
                        "not at all (default: %(default)s)")
    p.add_argument("--rest-attribute", metavar="NAME",
                   help="store the rest pose under this attribute name (default: the USD primvar's own name: "
                        "Pref, __Pref, pref or rest_position)")
    p.add_argument("--no-param-check", action="store_true",
                   help="pass --param values that the parameters' metadata forbids (an option not listed, a number "
                        "outside min/max, a texture file that cannot be read) to the shader as they are, to try its "
                        "own guards")
    p.add_argument("--verbose", action="store_true", help="show the renderer's own messages")


def add_res_argument(p: argparse.ArgumentParser, default: list[int], what: str = "image size") -> None:
    """The one ``--res W [H]`` form of every command (read back by :func:`parse_res`)."""
    p.add_argument("--res", type=int, nargs="+", default=default, metavar=("W", "H"),
                   help=f"{what} W [H] (H defaults to W; default: {' '.join(map(str, default))})")


def parse_frames(text: str, start: float, end: float) -> list[float]:
    """``A:B:STEP`` (inclusive), ``A,B,C`` or ``all``."""
    if text == "all":
        text = f"{start:g}:{end:g}:1"
    try:
        if ":" in text:
            parts = [float(x) for x in text.split(":")]
            a, b = parts[0], parts[1]
            step = parts[2] if len(parts) > 2 else 1.0
            if step <= 0:
                raise ValueError
            out, f = [], a
            while f <= b + 1e-9:
                out.append(round(f, 6))
                f += step
            return out
        return [float(x) for x in text.split(",")]
    except ValueError:
        raise RugaError(f"--frames {text}: expected A:B[:STEP], a comma list, or 'all'") from None


def frame_path(pattern: str, frame: float) -> str:
    """Replace the run of '#' in `pattern` with the zero-padded frame number."""
    m = re.search(r"#+", pattern)
    if not m:
        return pattern
    return pattern[:m.start()] + f"{int(round(frame)):0{len(m.group())}d}" + pattern[m.end():]


def parse_udim(text: str, stage: Any) -> list[int]:
    """``auto`` (every tile the meshes' UVs touch), ``1001,1002`` or a range ``1001-1012``."""
    if text == "auto":

        tiles = udim_tiles(np.concatenate([np.asarray(md.st)[np.asarray(md.st_indices)] for md in stage.meshes]))
        if not tiles:
            raise RugaError("--udim auto: the meshes have no finite UV coordinates")
        return tiles
    try:
        tiles: list[int] = []
        for part in text.split(","):
            a, sep, b = part.partition("-")
            lo, hi = int(a), int(b) if sep else int(a)
            if hi < lo:
                raise ValueError
            tiles += list(range(lo, hi + 1))
        for t in tiles:
            udim_offset(t)
    except ValueError:
        raise RugaError(f"--udim {text}: expected 'auto', a comma list of tiles (1001,1002) or a range (1001-1012)") from None
    return sorted(set(tiles))


def tile_path(pattern: str, tile: int) -> str:
    """Replace the <UDIM> token by the tile number."""
    return pattern.replace(UDIM_TOKEN, str(tile))


def parse_res(values: list[int]) -> tuple[int, int]:
    """``--res W [H]``, the same for every subcommand: (W, H), H defaulting to W, each 1..16384."""
    if not 1 <= len(values) <= 2 or min(values) < 1 or max(values) > 16384:
        raise RugaError(f"--res {' '.join(map(str, values))}: expected W [H], each 1..16384")
    return values[0], values[-1]


def check_output_dir(path: str, flag: str = "-o") -> None:
    """Refuse an output whose directory is missing or not writable before anything renders."""
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise RugaError(f"{flag} {path}: the directory {folder} does not exist")
    if not os.access(folder, os.W_OK):
        raise RugaError(f"{flag} {path}: the directory {folder} is not writable")


def parse_outputs(items: list[str]) -> list[tuple[str, str]]:
    """``OUTPUT=FILE`` pairs from ``-o``."""
    pairs = []
    for item in items:
        name, sep, path = item.partition("=")
        if not sep or not name or not path:
            raise RugaError(f"-o {item}: expected OUTPUT=FILE.exr")
        if not path.lower().endswith(".exr"):
            raise RugaError(f"-o {item}: output files are OpenEXR; use a .exr name")
        check_output_dir(path)
        pairs.append((name, path))
    return pairs


def warn_unread(iface: Any, params: dict[str, Any], explicit: dict[str, Any]) -> None:
    """One warning line (stderr) for each parameter set on the command line that the shader will not read with
    the others as set (its ``read_when`` metadata; ShaderInterface.unread)."""
    for name, why in iface.unread(params).items():
        if name in explicit:
            print(f"ruga: warning: {iface.name} reads {name} only when {why}: setting {name} has no effect",
                  file=sys.stderr)


#: short names of the layers of a multi-layer render, for ``--param LAYER.NAME=VALUE``
LAYER_ALIASES = {"wrinkles": "ruga_wrinkles", "micro": "ruga_microstructure", "microstructure": "ruga_microstructure",
                 "maps": "ruga_wrinklemaps", "wrinklemaps": "ruga_wrinklemaps"}


def route_params(items: list[str], ifaces: list[Any]) -> dict[str, list[str]]:
    """``--param`` items per layer: ``NAME=VALUE`` to every layer with that parameter, ``LAYER.NAME=VALUE`` (a
    shader name or an alias of :data:`LAYER_ALIASES`) to that layer alone. A name no layer has is an error
    (a single layer's own message, which lists its parameters)."""
    by_name = {i.name: i for i in ifaces}
    routed: dict[str, list[str]] = {i.name: [] for i in ifaces}
    for item in items:
        key, sep, value = item.partition("=")
        layer, dot, pname = key.strip().rpartition(".")
        if dot:
            target = by_name.get(layer) or by_name.get(LAYER_ALIASES.get(layer, ""))
            if target is None:
                raise RugaError(f"--param {item}: this render has no layer '{layer}' (layers: "
                                f"{', '.join(by_name)})")
            routed[target.name].append(f"{pname}{sep}{value}")
            continue
        hits = [i for i in ifaces if key.strip() in i.inputs] or ifaces[:1]
        if len(ifaces) > 1 and key.strip() not in hits[0].inputs:
            raise RugaError(f"--param {item}: no layer of this render ({', '.join(by_name)}) has a parameter "
                            f"'{key.strip()}'")
        for i in hits:
            routed[i.name].append(item)
    return routed


def layer_params(args: argparse.Namespace, ifaces: list[Any]) -> list[dict[str, Any]]:
    """Each layer's values: its part of the preset, then its ``--param`` values (route_params), held to the
    metadata unless ``--no-param-check``; a value its mode does not read is named once (warn_unread)."""
    routed = route_params(args.param, ifaces)
    out = []
    for iface in ifaces:
        params: dict[str, Any] = {}
        if args.preset:
            params.update(preset_values(iface, args.preset))
        explicit = iface.parse_params(routed[iface.name], check=not args.no_param_check)
        params.update(explicit)
        warn_unread(iface, params, explicit)
        out.append(params)
    return out


def prepare(args: argparse.Namespace, shader: str,
            extra: tuple[str, ...] = ()) -> tuple[Any, dict[str, Any], Any, str]:
    """Validate everything cheap before the renderer starts: shaders, parameters, scene, camera, rest pose.
    Returns the main shader's interface and values, the stage and the scene path; ``args.layers`` holds every
    layer's (interface, values), the ``extra`` shaders' after the main one (a multi-layer render)."""
    ifaces = [ShaderInterface.load(s) for s in (shader, *extra)]
    values = layer_params(args, ifaces)
    args.layers = list(zip(ifaces, values))
    iface, params = args.layers[0]
    scene = resolve_scene(args.scene)
    stage = read_stage(scene, args.frame)
    if hasattr(args, "look_at"):  # a command that renders through a camera (rugakit.render.camera)
        check_camera_args(args)
        pick_camera(stage.cameras, args.camera, scene)  # an unknown name fails here, before anything renders
        if view_frame(args, stage, scene):
            stage = read_stage(scene, args.frame)
    if "Pref" in iface.inputs and not args.allow_static_rest and args.bind != "none":
        for md in stage.meshes:
            if md.rest_source.startswith("points") and not md.animated:
                raise RugaError(
                    f"{scene}: mesh {md.path} has no rest pose (no primvars:Pref, __Pref, pref or rest_position, "
                    "and its points are not animated); add a Pref primvar or pass --allow-static-rest"
                )
    for layer, values in args.layers:  # the texture files a layer names, each UDIM tile the UV map touches
        if not args.no_param_check:
            check_maps(layer, values, stage)
    for note in stage.notes:
        print(f"ruga: note: {note}", file=sys.stderr)
    rest = rest_frame_warning(stage) if "Pref" in iface.inputs and not getattr(args, "frames", None) else None
    if rest:
        print(f"ruga: warning: {rest}", file=sys.stderr)
    return iface, params, stage, scene


def write_preview(path: str, data: Any) -> str:
    """An 8-bit preview of baked data, on the contact sheets' scale (sheet.display_data: 1/max|value|, signed data
    centred on grey), written atomically."""
    from PIL import Image  # Pillow: only where an image is written

    tiles, _ = display_data([data])
    save_image(Image.fromarray(tiles[0]), path)
    return path


def metadata(iface: Any, scene: str, frame: float | None, output: str, params: dict[str, Any]) -> dict[str, str]:
    """Provenance written into every EXR (no paths or times, so repeated runs give identical bytes)."""
    return {
        **DATA_TAGS,  # data, not colour: no viewer converts it (a beauty render replaces the tag)
        "ruga:shader": iface.name,
        "ruga:scene": os.path.basename(scene),
        "ruga:frame": "start" if frame is None else repr(float(frame)),
        "ruga:output": output,
        "ruga:params": json.dumps(params, sort_keys=True),
    }


def build_parser(p: argparse.ArgumentParser) -> argparse.ArgumentParser:
    p.description = __doc__.splitlines()[0].split(": ", 1)[1]
    add_common_arguments(p)
    p.add_argument("--shader", required=True, help="a shader built by the project, or the path of any .oso")
    add_res_argument(p, [256], "resolution")
    p.add_argument("-o", dest="outputs", action="append", required=True, metavar="OUTPUT=FILE.exr", help="output to write")
    p.add_argument("--frames", help="bake several frames (A:B[:STEP], A,B,C or all); output names hold #### for "
                                    "the frame number. Frames whose outputs exist are skipped: an interrupted run "
                                    "resumes where it stopped")
    p.add_argument("--force", action="store_true", help="with --frames: re-bake frames whose outputs exist")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="with --frames: bake the frames (and UDIM tiles) on the Dask scheduler at ADDRESS "
                        "(tcp://host:8786), each worker keeping its renderer session (docs/cluster.md)")
    p.add_argument("--png", action="store_true",
                   help="also write an 8-bit PNG preview beside each EXR, on the contact sheets' scale (1/max|value|, "
                        "signed data centred on grey); the EXR stays the data")
    p.add_argument("--backend", choices=("osl", "glsl"), default="osl",
                   help="osl: the compiled shader in Cycles; glsl: its MaterialX genglsl node drawn over UV space by "
                        "MaterialX's GLSL renderer (Mesa under Xvfb where no display is set), the same outputs and "
                        "files (default: %(default)s)")
    p.add_argument("--udim", metavar="TILES",
                   help="bake UDIM tiles into one file each: 'auto' (the tiles the UVs touch), 1001,1002 or "
                        "1001-1012; output names hold the <UDIM> token for the tile number")
    return p


def run(args: argparse.Namespace) -> int:
    width, height = parse_res(args.res)
    outputs = parse_outputs(args.outputs)
    pool = _connect(args)
    try:
        return _run(args, pool, width, height, outputs)
    finally:
        if pool is not None:
            pool.close()


def _run(args: argparse.Namespace, pool: Any, width: int, height: int, outputs: list[tuple[str, str]]) -> int:
    if args.backend == "glsl":
        check_glsl_job(os.path.splitext(os.path.basename(args.shader))[0], outputs,
                       {"--frames": args.frames, "--udim": args.udim, "--scheduler": args.scheduler,
                        "--png": args.png})
    iface, params, stage, scene = prepare(args, args.shader)
    for name, _ in outputs:
        iface.check_output(name)
    tiles = [1001]
    if args.udim:
        tiles = parse_udim(args.udim, stage)
        for name, path in outputs:
            if UDIM_TOKEN not in path:
                raise RugaError(f"-o {name}={path}: with --udim, output names need the {UDIM_TOKEN} token")
        print(f"ruga bake: UDIM tiles {', '.join(map(str, tiles))}", file=sys.stderr)
    elif any(UDIM_TOKEN in path for _, path in outputs):
        raise RugaError(f"an output name holds {UDIM_TOKEN}: pass --udim TILES (or 'auto')")
    job = {"scene": scene, "iface": iface, "params": params, "outputs": outputs, "res": (width, height),
           "udim": bool(args.udim), "png": args.png, "threads": args.threads, "verbose": args.verbose,
           "stage": (args.frame, args.subdivision, args.subdiv_levels, args.bind, args.rest_attribute)}
    if args.backend == "glsl":
        for out in bake_glsl(job, args.frame, lambda name: metadata(iface, scene, args.frame, name, params)):
            print(out)
        return 0
    if not args.frames:
        for out in FrameBaker(job).bake(args.frame, tiles, pose=False):
            print(out)
        return 0
    for name, path in outputs:
        if "#" not in path:
            raise RugaError(f"-o {name}={path}: with --frames, output names need #### for the frame number")
    frames = parse_frames(args.frames, stage.start, stage.end)
    rest = rest_frames_warning(stage, frames) if "Pref" in iface.inputs else None
    if rest:
        print(f"ruga: warning: {rest}", file=sys.stderr)
    todo = []
    for f in frames:
        if not args.force and all(os.path.exists(tile_path(frame_path(p, f), t)) for _, p in outputs for t in tiles):
            note("bake", f"frame {f:g}: done already, skipped")
        else:
            todo.append(f)
    if pool is not None:  # one task per (frame, tile): the tiles of a frame spread over the workers
        _bake_on_cluster(pool, [{"job": job, "frame": f, "tile": t} for f in todo for t in tiles], len(tiles) > 1)
        return 0
    baker = FrameBaker(job) if todo else None
    for f in track(todo, "bake", "frame", lambda f: f"frame {f:g}"):  # here: one pose per frame for every tile
        for out in baker.bake(f, tiles):
            print(out)
    return 0


def _task_label(task: dict[str, Any], tiled: bool) -> str:
    return f"frame {task['frame']:g}" + (f", tile {task['tile']}" if tiled else "")


class FrameBaker:
    """A renderer session holding a bake ``job`` (the scene, shader, values, outputs and session options that
    ``run`` gathers; picklable), which bakes one frame's outputs after another: here, or in a cluster worker."""

    def __init__(self, job: dict[str, Any]) -> None:
        self.job = job
        frame, subdivision, levels, bind, rest_attribute = job["stage"]
        self.session = Session(threads=job["threads"], quiet=not job["verbose"])
        self.session.load_stage(read_stage(job["scene"], frame), subdivision, levels, bind, rest_attribute)
        self.session.set_shader(job["iface"], job["params"])

    def bake(self, frame: float | None, tiles: list[int], pose: bool = True) -> list[str]:
        """Bake every output at ``frame`` on ``tiles``, each written atomically (its PNG preview beside it with
        ``png``); returns the paths written. ``pose`` False: the session's pose is ``frame``'s already."""
        job, written = self.job, []
        if pose and frame is not None:
            self.session.set_points(read_stage(job["scene"], frame))
        for tile in tiles:  # the tile's outputs in one go: the float ones three to a bake (Session.bake_outputs)
            baked = self.session.bake_outputs([name for name, _ in job["outputs"]], *job["res"], tile)
            for name, pattern in job["outputs"]:
                out = tile_path(pattern if frame is None else frame_path(pattern, frame), tile)
                meta = metadata(job["iface"], job["scene"], frame, name, job["params"])
                if job["udim"]:
                    meta["ruga:udim"] = str(tile)
                write_exr(out, baked[name], meta)
                written.append(out)
                if job["png"]:
                    written.append(write_preview(os.path.splitext(out)[0] + ".png", baked[name]))
        return written


def bake_task(task: dict[str, Any]) -> dict[str, Any]:
    """One (frame, tile) of a bake job in a cluster worker: ``{"job", "frame", "tile"}`` -> the same with
    ``written``, the paths written. The worker keeps its session for the next task of the same job and runs one
    task at a time."""
    key = json.dumps({k: v for k, v in task["job"].items() if k != "iface"}, sort_keys=True, default=str)
    written = run_task("bake", key, lambda: FrameBaker(task["job"]),
                       lambda baker: baker.bake(task["frame"], [task["tile"]]))
    return {**task, "written": written}


def _connect(args: argparse.Namespace) -> Any:
    """``--scheduler``'s cluster as a cluster.DaskPool (None without it), connected before anything is loaded, so
    a bad address fails first."""
    if not args.scheduler:
        return None
    if not args.frames:
        raise RugaError("--scheduler spreads the frames of --frames over a cluster: pass --frames too")
    # distributed is imported here, not at the top: a local bake does not pay for starting it
    from .cluster import DaskPool  # Dask: only with --scheduler

    return DaskPool(args.scheduler)


def _bake_on_cluster(pool: Any, todo: list[dict[str, Any]], tiled: bool) -> None:
    """The tasks on ``pool``'s cluster, a progress bar here; the temporary files of tasks whose worker died are
    removed once nothing runs (finished outputs are kept whatever happens)."""
    from . import cluster  # Dask: only with --scheduler

    expected = [tile_path(frame_path(p, t["frame"]), t["tile"]) for t in todo for _, p in t["job"]["outputs"]]
    try:
        results = pool.imap_unordered(bake_task, todo)
        for done in track(results, "bake", "frame", lambda t: _task_label(t, tiled), total=len(todo)):
            for out in done["written"]:
                print(out)
    finally:
        removed = cluster.remove_stale(expected + [os.path.splitext(p)[0] + ".png" for p in expected])
        if removed:
            note("bake", f"removed {len(removed)} temporary file(s) left by a worker that died")
