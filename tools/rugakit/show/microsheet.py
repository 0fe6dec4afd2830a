# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""``ruga microsheet``: contact sheets of ruga_microstructure per preset, over cell density, distortion and sigma_t.

One sheet per preset (``--preset a,b`` or ``all``, the default: every preset that sets the shader). Rows are
cell densities, columns every distortion x sigma_t pair; each tile is a render (or, with ``--bake``, a
UV bake) of one output with the three parameters set on top of the preset and ``--param``. Values are numbers
or ``xF``, a factor on the preset's own value (``x0.5,x1,x2``). By default the camera looks straight down at
the middle of the scene from above, framing ``--field`` metres, so tiles show the pattern at its real size;
``--field 0`` uses the scene's camera. ``bump_normal`` tiles are shaded with a fixed light from the upper left,
other outputs are shown as data (signed ones centred on grey). One renderer process does every tile of every
preset; progress is printed per tile. Examples::

    tools/ruga microsheet plane_rest --preset skin -o skin.png
    tools/ruga microsheet plane_rest -o sheets/micro_{preset}.png            # every preset that sets the shader
"""

from __future__ import annotations

import argparse
import copy
import os
import sys
from typing import Any

import numpy as np

from ..contract.presets import load_presets
from ..io.sheet import contact_sheet, display_data, save_image, to_display
from ..render.bake import add_common_arguments, prepare
from ..render.harness import Session
from ..site.errors import RugaError
from .sweep import parse_axis

SHADER = "ruga_microstructure"
AXES = ("cell_density", "distortion", "sigma_t")
#: Light of the shaded bump tiles (surface frame, +z out of the surface): from the upper left, 45 deg high.
LIGHT = (-0.5, 0.5, 0.707)


def build_parser(p: argparse.ArgumentParser) -> argparse.ArgumentParser:
    p.description = __doc__.splitlines()[0].split(": ", 1)[1]
    add_common_arguments(p)  # its --preset here takes a comma-separated list or 'all' (the default): one sheet each
    p.add_argument("--shader", default=SHADER, help=f"shader (default {SHADER}: a built name or an .oso)")
    p.add_argument("--output", default="bump_normal", help="output to show (default bump_normal, shaded)")
    p.add_argument("--density", default="x0.5,x1,x2", help="row values of cell_density (default x0.5,x1,x2)")
    p.add_argument("--distortion", default="0,x1,x2", help="distortion values (default 0,x1,x2)")
    p.add_argument("--sigma", default="x0.5,x1,x2", help="sigma_t values (default x0.5,x1,x2)")
    p.add_argument("--res", type=int, nargs=2, default=[160, 160], metavar=("W", "H"), help="tile size")
    p.add_argument("--field", type=float, default=0.004,
                   help="width of the region a tile shows, in scene units, seen from above (0: the scene's camera)")
    p.add_argument("--bake", action="store_true", help="bake UV space instead of rendering")
    p.add_argument("--scale", type=float, default=None,
                   help="display gain for data outputs (default: 0.5/max|value| per sheet, signed data on grey)")
    p.add_argument("-o", dest="out", required=True,
                   help="sheet .png; with several presets it must contain {preset}")
    return p


def parse_values(text: str, name: str) -> list[str]:
    """``v1,v2,...`` -> the values as given (numbers or ``xF``)."""
    _, vals = parse_axis(f"{name}={text}")
    for v in vals:
        try:
            float(v[1:] if v.lower().startswith("x") else v)
        except ValueError:
            raise RugaError(f"{name} value '{v}': expected a number or xFACTOR") from None
    return vals


def resolve_value(text: str, base: float) -> float:
    """A number, or ``xF`` times ``base``."""
    return float(text[1:]) * base if text.lower().startswith("x") else float(text)


def fmt(v: float) -> str:
    return f"{v:.4g}"


def presets_for(spec: str | None, shader: str) -> list[str]:
    """The preset names a ``--preset`` value selects."""
    presets = load_presets()
    if spec in (None, "", "all"):
        names = [n for n, p in presets.items() if shader in p]
        if not names:
            raise RugaError(f"no preset sets {shader}")
        return names
    names = [n.strip() for n in spec.split(",") if n.strip()]
    for n in names:
        if n not in presets:
            raise RugaError(f"unknown preset '{n}' (presets: {', '.join(sorted(presets))})")
    return names


def top_camera(stage: Any, field: float) -> dict:
    """A camera above the middle of the meshes' bounding box, looking down -Z, framing ``field`` units."""

    pts = np.concatenate([np.asarray(md.points, dtype=np.float64).reshape(-1, 3) for md in stage.meshes])
    lo, hi = np.nanmin(pts, 0), np.nanmax(pts, 0)
    c = (lo + hi) / 2
    h = 2.0 * field
    m = np.eye(4)
    m[3, :3] = (c[0], c[1], hi[2] + h)  # USD row-vector transform: translation in the last row
    return {"transform": m.tolist(), "focal_length": 1.0, "horizontal_aperture": field / h,
            "clipping_range": (0.1 * h, 10.0 * h + float(hi[2] - lo[2]))}


def shade(normals: Any) -> Any:
    """Lambert shading of unit normals under LIGHT, as (H, W, 1) data in [0, 1]."""

    light = np.asarray(LIGHT) / np.linalg.norm(LIGHT)
    return np.clip((np.nan_to_num(normals[..., :3]) * light).sum(-1, keepdims=True), 0.0, 1.0)


def sheet_tiles(args: argparse.Namespace, session: Any, iface: Any, params: dict[str, Any], preset: str,
                counter: list[int], total: int) -> tuple[list[Any], list[str], int]:
    """Render one preset's tiles; returns (data arrays, labels, columns)."""
    dens = parse_values(args.density, "--density")
    dists = parse_values(args.distortion, "--distortion")
    sigmas = parse_values(args.sigma, "--sigma")
    base = {n: float(params.get(n, iface.inputs[n]["default"])) for n in AXES}
    w, h = args.res
    tiles, labels = [], []
    for dv in dens:
        for xv in dists:
            for sv in sigmas:
                vals = {"cell_density": resolve_value(dv, base["cell_density"]),
                        "distortion": resolve_value(xv, base["distortion"]),
                        "sigma_t": resolve_value(sv, base["sigma_t"])}
                counter[0] += 1
                print(f"ruga microsheet: [{counter[0]}/{total}] {preset}: "
                      + " ".join(f"{k}={fmt(v)}" for k, v in vals.items()), file=sys.stderr, flush=True)
                session.set_shader(iface, dict(params, **{k: iface.coerce(k, v) for k, v in vals.items()}))
                data = session.bake(args.output, w, h) if args.bake else session.render_output(args.output, w, h, 1)
                tiles.append(data)
                labels.append(f"density {fmt(vals['cell_density'])}\n"
                              f"dist {fmt(vals['distortion'])}  sigma {fmt(vals['sigma_t'])}")
    return tiles, labels, len(dists) * len(sigmas)


def display(tiles: list[Any], output: str, scale: float | None) -> tuple[list[Any], str]:
    """uint8 tiles and a note for the title: shaded normals, or data scaled like ``ruga sweep``."""
    if output == "bump_normal":
        return [to_display(shade(t), 1.0) for t in tiles], "shaded"
    return display_data(tiles, scale)


def run(args: argparse.Namespace) -> int:
    if not args.out.lower().endswith(".png"):
        raise RugaError(f"-o {args.out}: the contact sheet is a .png")
    if min(args.res) < 1 or max(args.res) > 4096:
        raise RugaError("--res W H: each 1..4096")
    if args.field < 0:
        raise RugaError("--field must be >= 0")
    for text, name in ((args.density, "--density"), (args.distortion, "--distortion"), (args.sigma, "--sigma")):
        parse_values(text, name)
    names = presets_for(args.preset, SHADER)
    if len(names) > 1 and "{preset}" not in args.out:
        raise RugaError(f"-o {args.out}: {len(names)} presets make {len(names)} sheets; put {{preset}} in the name")
    # validate every preset (shader, parameters, scene) before the renderer starts
    prepared = []
    for name in names:
        sub = copy.copy(args)
        sub.preset = name
        iface, params, stage, scene = prepare(sub, args.shader)
        iface.check_output(args.output)
        for n in AXES:
            if n not in iface.inputs:
                raise RugaError(f"shader {iface.name} has no parameter '{n}'")
        prepared.append((name, iface, params))
    w, h = args.res
    session = Session(threads=args.threads, quiet=not args.verbose)
    session.load_stage(stage, args.subdivision, args.subdiv_levels, args.bind, args.rest_attribute)
    if not args.bake:
        session.set_camera(top_camera(stage, args.field) if args.field > 0 else stage.camera, w, h)
    per_sheet = (len(parse_values(args.density, "--density")) * len(parse_values(args.distortion, "--distortion"))
                 * len(parse_values(args.sigma, "--sigma")))
    counter = [0]
    for name, iface, params in prepared:
        tiles, labels, cols = sheet_tiles(args, session, iface, params, name, counter, per_sheet * len(prepared))
        shown, note = display(tiles, args.output, args.scale)
        view = "UV bake" if args.bake else (f"field {fmt(args.field)}" if args.field > 0 else "scene camera")
        title = f"{iface.name}.{args.output} ({note})  {os.path.basename(scene)}  preset {name}  {view}"
        path = args.out.replace("{preset}", name)
        os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
        save_image(contact_sheet(shown, labels, cols, title), path)
        print(path)
    return 0
