# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""``ruga render``: render a USD scene through its camera (or a default framing from +Z).

Data: ``--shader NAME --output OUT`` renders the shader output as data (Emission, Standard view transform, no
denoising, one-pixel box filter) into a 32-bit float EXR; ``-o`` naming a ``.png`` also writes an 8-bit preview
of the same data (values clamped to [0, 1]). Same command, same bytes.

Beauty: ``--beauty`` renders the lit material: ruga_wrinkles (and ruga_microstructure with ``--micro``) into a
Principled BSDF — bump normal, and bump-to-roughness into Roughness/Anisotropic/Tangent unless ``--no-b2r`` —
with the preset's "material" block (``--material KEY=VALUE`` overrides), a studio HDRI and a key sun. Writes the
PNG (sRGB display through OpenColorIO's view transform) and a scene-linear EXR beside it.
"""

from __future__ import annotations

import argparse
import os
import sys

import numpy as np

from ..contract.presets import load_presets
from ..io.atomic import atomic_output
from ..io.colour import add_colour_arguments, resolve as resolve_colour, use_config
from ..io.exr import write_exr
from ..site.bpyenv import ensure_bpy_site
from ..site.errors import RugaError
from .bake import add_common_arguments, add_res_argument, check_output_dir, metadata, parse_res, prepare
from .camera import add_camera_arguments, apply_camera
from .harness import Session


def build_parser(p: argparse.ArgumentParser) -> argparse.ArgumentParser:
    p.description = __doc__.splitlines()[0].split(": ", 1)[1]
    add_common_arguments(p)
    add_camera_arguments(p)
    add_colour_arguments(p)
    p.add_argument("--shader", default="ruga_wrinkles", help="a shader built by the project, or the path of any .oso")
    p.add_argument("--output", help="the shader output to render as data (not with --beauty)")
    p.add_argument("--beauty", action="store_true", help="render the lit material instead of a data output")
    p.add_argument("--micro", action="store_true", help="beauty: layer ruga_microstructure on the wrinkles")
    p.add_argument("--maps", action="store_true",
                   help="beauty: authored wrinkle maps (ruga_wrinklemaps) under the wrinkles: set them with "
                        "--param maps.map1=FILE ... (the procedural folds add on top)")
    p.add_argument("--no-b2r", action="store_true", help="beauty: plain bump, without bump-to-roughness")
    p.add_argument("--material", action="append", default=[], metavar="KEY=VALUE",
                   help="beauty: Principled BSDF setting (base_color=r,g,b roughness=... metallic=...)")
    p.add_argument("--sun", default="0,0.5,-0.85", help="beauty: direction the key light travels (x,y,z)")
    p.add_argument("--sun-strength", type=float, default=3.0, help="beauty: key light strength")
    p.add_argument("--env", default="studio.exr", help="beauty: Blender studio HDRI name (studio.exr, forest.exr...)")
    p.add_argument("--env-strength", type=float, default=0.6, help="beauty: environment strength")
    p.add_argument("--no-denoise", action="store_true", help="beauty: keep the render noise (for measurements)")
    add_res_argument(p, [512])
    p.add_argument("--spp", type=int, default=None,
                   help="samples per pixel (default: 1 for data, pixel centres through a box filter; 16 for --beauty)")
    p.add_argument("-o", dest="out", required=True, metavar="FILE", help="output .exr (or .png: writes both)")
    return p


def write_png(path: str, data: np.ndarray) -> None:
    """8-bit preview of data in [0, 1] (no display transform: this is data, not a beauty image)."""
    ensure_bpy_site()
    import OpenImageIO as oiio  # bpy's own library: on the path once site.bpyenv puts bpy's site first

    rgb = data if data.shape[2] == 3 else np.repeat(data[..., :1], 3, axis=2)
    img = (np.clip(np.nan_to_num(rgb), 0, 1) * 255 + 0.5).astype(np.uint8)
    with atomic_output(path) as tmp:
        out = oiio.ImageOutput.create(tmp)
        spec = oiio.ImageSpec(img.shape[1], img.shape[0], 3, oiio.UINT8)
        ok = out is not None and out.open(tmp, spec) and out.write_image(img)
        if out is not None:
            out.close()
        if not ok:
            raise RugaError(f"{path}: cannot write PNG: {oiio.geterror()}")


def _floats(text: str, what: str) -> list[float]:
    try:
        return [float(x) for x in text.replace(",", " ").split()]
    except ValueError:
        raise RugaError(f"{what} {text}: expected numbers") from None


def run_beauty(args: argparse.Namespace) -> int:
    """The lit material through the camera."""
    w, h = args.res
    if not args.out.lower().endswith(".png"):
        raise RugaError(f"-o {args.out}: a beauty render is written as .png (with a linear .exr beside it)")
    colour = resolve_colour(args)
    names = ["ruga_wrinklemaps"] * args.maps + [args.shader] + ["ruga_microstructure"] * args.micro
    iface, params, stage, scene = prepare(args, names[0], tuple(names[1:]))
    layers = args.layers  # --param NAME=V reaches every layer that has NAME; LAYER.NAME=V one layer
    material = dict(load_presets().get(args.preset or "skin", {}).get("material", {}))
    for item in args.material:
        k, sep, v = item.partition("=")
        if not sep:
            raise RugaError(f"--material {item}: expected KEY=VALUE")
        vals = _floats(v, f"--material {k}")
        material[k] = vals if len(vals) > 1 else vals[0]
    sun = _floats(args.sun, "--sun")
    if len(sun) != 3:
        raise RugaError(f"--sun {args.sun}: expected x,y,z")
    print(f"ruga: note: {colour.describe()}", file=sys.stderr)
    use_config(colour)
    session = Session(threads=args.threads, quiet=not args.verbose)
    session.load_stage(stage, args.subdivision, args.subdiv_levels, args.bind, args.rest_attribute)
    session.set_beauty(layers, material, environment=args.env, env_strength=args.env_strength,
                       sun_strength=args.sun_strength, sun_direction=tuple(sun), b2r=not args.no_b2r)
    apply_camera(session, stage, args, w, h)
    data = session.render_beauty(args.out, w, h, args.spp, view=colour.view, display=colour.display,
                                 denoise=not args.no_denoise)
    base = os.path.splitext(args.out)[0]
    meta = dict(metadata(iface, scene, args.frame, "beauty", params), **colour.exr_tags())
    write_exr(base + ".exr", data[..., :3], meta)
    print(args.out)
    print(base + ".exr")
    return 0


def run(args: argparse.Namespace) -> int:
    w, h = args.res = parse_res(args.res)
    if args.spp is None:
        args.spp = 16 if args.beauty else 1
    if args.spp < 1:
        raise RugaError(f"--spp {args.spp}: at least 1")
    check_output_dir(args.out)
    if args.beauty:
        return run_beauty(args)
    if not args.output:
        raise RugaError("name the shader output to render with --output (or render the lit material with --beauty)")
    base, ext = os.path.splitext(args.out)
    if ext.lower() not in (".exr", ".png"):
        raise RugaError(f"-o {args.out}: expected a .exr or .png file name")
    iface, params, stage, scene = prepare(args, args.shader)
    iface.check_output(args.output)
    session = Session(threads=args.threads, quiet=not args.verbose)
    session.load_stage(stage, args.subdivision, args.subdiv_levels, args.bind, args.rest_attribute)
    session.set_shader(iface, params)
    apply_camera(session, stage, args, w, h)
    data = session.render_output(args.output, w, h, args.spp)
    write_exr(base + ".exr", data, metadata(iface, scene, args.frame, args.output, params))
    print(base + ".exr")
    if ext.lower() == ".png":
        write_png(args.out, data)
        print(args.out)
    return 0
