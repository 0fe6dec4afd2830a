# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""``ruga facemask``: the painted skin regions of a face, made from its own rest geometry.

ruga_wrinkles blends three physical materials with two masks (``region``, ``region2``; response.h,
``ruga_region_weights``): material 0 everywhere else, 1 where ``region`` is 1, 2 where ``region2`` is 1. For a
face: 0 = forehead skin (``skin_forehead``: long horizontal lines), 1 = periorbital skin (``skin_eyes``: fine
crow's feet), 2 = cheek (``skin_cheek``: a few broad folds).

The regions are placed from landmarks the mesh itself has, its eye openings (the two boundary loops mirrored
in x), so the same code paints any head in the ICT-FaceKit topology and frame (metres, Z up, looking down -Y):

- eye centre (e_x, e_y, e_z): the mean of a loop's points (|x| for the pair), eye width W: the loop's x extent;
- ``region`` (eyes): d_e = sqrt(((|x| - e_x - EYE_DX W) / (EYE_AX W))^2 + ((z - e_z) / (EYE_AZ W))^2), weight
  1 - smoothstep((d_e - 1) / FADE): 1 inside the ellipse (shifted out towards the temple: past the outer eye
  corner where the crow's feet fan out, over the lids, short of the nose bridge), 0 from 1 + FADE radii on;
- ``region2`` (cheek): the same with the ellipse centred at (e_x + CHEEK_DX W, e_z + CHEEK_DZ W), semi-axes
  CHEEK_AX W, CHEEK_AZ W (the malar cheek under the eye, which a smile pushes up), times (1 - region): the eyes
  win where the two meet, so region + region2 <= 1;
- both times a front gate 1 - smoothstep((y - e_y - FRONT_Y0) / FRONT_FADE) (not behind the temples).

Written as vertex primvars ``region``/``region2`` in a USD layer that sublayers the face (``-o``; the harness,
the add-on and renderers that bind primvars to ``lockgeom = 0`` parameters pick them up by name) and/or as an
RGB texture per UDIM tile (``--texture PATTERN`` with ``<UDIM>``; R = region, G = region2, B = 1 - R - G, 8 bit,
the vertex values interpolated over each triangle; no chart: B = 1). Each file is written to a temporary file and
renamed into place. Painting a different head by hand: keep the channel meaning above.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

import numpy as np

from ..io.atomic import atomic_output
from ..io.udim import udim_tiles
from ..io.usdmesh import export_layer, overlay_layer, read_stage
from ..reference.motions import smoothstep
from ..reference.strain import rasterize_uv
from ..site.errors import RugaError

#: The region shapes, in eye widths W (the ICT head: W = 24 mm, so EYE_AX W = 25 mm).
SHAPE = {"EYE_DX": 0.3, "EYE_AX": 1.05, "EYE_AZ": 0.75, "CHEEK_DX": 0.6, "CHEEK_DZ": -1.75, "CHEEK_AX": 1.35, "CHEEK_AZ": 1.15,
         "FADE": 0.4, "FRONT_Y0": 2.0, "FRONT_FADE": 0.6}
#: The mask primvars, in the order of the texture channels R, G.
MASKS = ("region", "region2")


def boundary_loops(face_counts: np.ndarray, face_indices: np.ndarray) -> list[np.ndarray]:
    """The vertex sets of the mesh's boundary loops (edges used by one face), by walking them."""
    counts = np.asarray(face_counts, dtype=np.int64)
    idx = np.asarray(face_indices, dtype=np.int64)
    starts = np.cumsum(counts) - counts
    nxt = idx.copy()
    for s, c in zip(starts, counts):
        nxt[s:s + c] = np.roll(idx[s:s + c], -1)
    uses: dict[tuple[int, int], int] = {}
    for a, b in zip(idx.tolist(), nxt.tolist()):
        key = (a, b) if a < b else (b, a)
        uses[key] = uses.get(key, 0) + 1
    adj: dict[int, list[int]] = {}
    for (a, b), k in uses.items():
        if k == 1:
            adj.setdefault(a, []).append(b)
            adj.setdefault(b, []).append(a)
    loops, seen = [], set()
    for v0 in sorted(adj):
        if v0 in seen:
            continue
        stack, comp = [v0], []
        seen.add(v0)
        while stack:
            v = stack.pop()
            comp.append(v)
            for w in adj[v]:
                if w not in seen:
                    seen.add(w)
                    stack.append(w)
        loops.append(np.array(sorted(comp), dtype=np.int64))
    return loops


def eye_landmarks(rest: np.ndarray, face_counts: np.ndarray, face_indices: np.ndarray) -> dict[str, float]:
    """Eye centre (|x|, y, z) and width from the two boundary loops that mirror each other in x."""
    loops = boundary_loops(face_counts, face_indices)
    cands = [(rest[lp].mean(axis=0), rest[lp]) for lp in loops if abs(rest[lp, 0].mean()) > 0.1 * np.ptp(rest[:, 0]) / 2]
    best = None
    for i in range(len(cands)):
        for j in range(i + 1, len(cands)):
            (ci, pi), (cj, pj) = cands[i], cands[j]
            if ci[0] * cj[0] >= 0:
                continue
            err = np.linalg.norm(ci * [-1, 1, 1] - cj)
            if best is None or err < best[0]:
                best = (err, (ci, pi), (cj, pj))
    if best is None or best[0] > 0.05 * np.ptp(rest[:, 0]):
        raise RugaError("no pair of mirrored boundary loops (eye openings) found on the mesh")
    (ci, pi), (cj, pj) = best[1], best[2]
    return {"x": float((abs(ci[0]) + abs(cj[0])) / 2), "y": float((ci[1] + cj[1]) / 2),
            "z": float((ci[2] + cj[2]) / 2), "width": float((np.ptp(pi[:, 0]) + np.ptp(pj[:, 0])) / 2)}


def region_masks(rest: np.ndarray, eye: dict[str, float], shape: dict[str, float] = SHAPE) -> dict[str, np.ndarray]:
    """(N,) ``region`` (eyes) and ``region2`` (cheek) weights at the rest points (module docstring)."""
    w = eye["width"]
    ax = np.abs(rest[:, 0])

    def ellipse(cx: float, cz: float, a: float, b: float) -> np.ndarray:
        d = np.hypot((ax - cx) / (a * w), (rest[:, 2] - cz) / (b * w))
        return 1.0 - smoothstep((d - 1.0) / shape["FADE"])

    front = 1.0 - smoothstep((rest[:, 1] - eye["y"] - shape["FRONT_Y0"] * w) / (shape["FRONT_FADE"] * w))
    eyes = ellipse(eye["x"] + shape["EYE_DX"] * w, eye["z"], shape["EYE_AX"], shape["EYE_AZ"]) * front
    cheek = ellipse(eye["x"] + shape["CHEEK_DX"] * w, eye["z"] + shape["CHEEK_DZ"] * w, shape["CHEEK_AX"],
                    shape["CHEEK_AZ"]) * front * (1.0 - eyes)
    return {"region": eyes, "region2": cheek}


def mask_texture(mesh: Any, masks: dict[str, np.ndarray], res: int, tile: int) -> np.ndarray:
    """(res, res, 3) float RGB of UDIM ``tile`` (row 0 at the top): R = region, G = region2, B = 1 - R - G,
    the vertex values interpolated linearly over the covering triangle (no triangle: 0, 0, 1)."""
    tri_v, tri_st = mesh.triangles()
    du, dv = (tile - 1001) % 10, (tile - 1001) // 10
    st = np.asarray(mesh.st, dtype=np.float64)[tri_st] - [du, dv]
    idx, _ = rasterize_uv(st, res, res)
    out = np.zeros((res, res, 3))
    out[..., 2] = 1.0
    rows, cols = np.nonzero(idx >= 0)
    t = idx[rows, cols]
    p = np.stack([(cols + 0.5) / res, 1.0 - (rows + 0.5) / res], axis=1)
    a, b, c = st[t, 0], st[t, 1], st[t, 2]
    m = np.stack([b - a, c - a], axis=2)  # (n, 2, 2): columns are the edges
    lam = np.linalg.solve(m, (p - a)[..., None])[..., 0]
    bary = np.stack([1.0 - lam.sum(axis=1), lam[:, 0], lam[:, 1]], axis=1)
    for ch, name in enumerate(MASKS):
        v = masks[name][tri_v[t]]  # (n, 3)
        out[rows, cols, ch] = (bary * v).sum(axis=1)
    out[rows, cols, 2] = 1.0 - out[rows, cols, 0] - out[rows, cols, 1]
    return np.clip(out, 0.0, 1.0)


def write_layer(path: str, face: str, prim: str, masks: dict[str, np.ndarray], record: dict[str, Any]) -> None:
    """A USD layer sublayering ``face`` (relative path) with ``over`` ``prim``'s float vertex primvars, atomically."""
    layer = overlay_layer(path, face, "ruga:facemask", record,
                          "Painted skin regions for ruga_wrinkles (tools/ruga facemask): region = periorbital skin "
                          "(Region material), region2 = cheek (Region 2 material), the rest forehead skin")
    from pxr import Sdf, Vt  # bpy's own library: on the path once site.bpyenv puts bpy's site first

    spec = Sdf.CreatePrimInLayer(layer, prim)  # "over" specs down to the mesh, no stage opened (nothing loaded)
    for name in MASKS:
        attr = Sdf.AttributeSpec(spec, f"primvars:{name}", Sdf.ValueTypeNames.FloatArray)
        attr.default = Vt.FloatArray([float(x) for x in np.round(masks[name], 6)])
        attr.SetInfo("interpolation", "vertex")
    export_layer(layer, path)


def write_texture(path: str, rgb: np.ndarray) -> None:
    """An 8-bit RGB PNG, atomically."""
    from PIL import Image  # Pillow: only where an image is written

    with atomic_output(path) as tmp:
        Image.fromarray(np.round(np.clip(rgb, 0, 1) * 255).astype(np.uint8), "RGB").save(tmp)


def build_parser(p: argparse.ArgumentParser) -> argparse.ArgumentParser:
    p.description = __doc__.splitlines()[0].split(": ", 1)[1]
    p.add_argument("face", help="USD file of the face (one mesh with a rest pose), e.g. data/ict_face/ict_face_expressions.usdc")
    p.add_argument("-o", "--output", help="USD layer to write (sublayers the face, adds primvars region, region2)")
    p.add_argument("--texture", metavar="PATTERN", help="RGB texture per UDIM tile, PATTERN with <UDIM> (R region, "
                   "G region2, B the rest)")
    p.add_argument("--res", type=int, default=256, help="texture resolution per tile (default 256)")
    return p


def run(args: argparse.Namespace) -> int:
    if not args.output and not args.texture:
        raise RugaError("nothing to write: give -o LAYER.usda and/or --texture PATTERN.<UDIM>.png")
    if args.texture and "<UDIM>" not in args.texture:
        raise RugaError(f"--texture {args.texture}: the pattern needs <UDIM>")
    if args.res < 8:
        raise RugaError(f"--res {args.res}: at least 8")
    stage = read_stage(args.face, None)
    if len(stage.meshes) != 1:
        raise RugaError(f"{args.face}: {len(stage.meshes)} meshes (expected one face mesh)")
    mesh = stage.meshes[0]
    eye = eye_landmarks(mesh.rest, mesh.face_counts, mesh.face_indices)
    masks = region_masks(mesh.rest, eye)
    record = {"eye": {k: round(v, 6) for k, v in eye.items()}, "shape": SHAPE,
              "channels": {"region": "skin_eyes", "region2": "skin_cheek", "rest": "skin_forehead"}}
    print(f"ruga facemask: eye centre (+-{eye['x']:.4f}, {eye['y']:.4f}, {eye['z']:.4f}) m, width {eye['width']:.4f} m; "
          f"eyes {np.mean(masks['region'] > 0.5):.1%}, cheek {np.mean(masks['region2'] > 0.5):.1%} of the points",
          file=sys.stderr)
    written = []
    if args.output:
        write_layer(args.output, args.face, mesh.path, masks, record)
        written.append(args.output)
    if args.texture:
        for tile in udim_tiles(np.asarray(mesh.st)):
            path = args.texture.replace("<UDIM>", str(tile))
            write_texture(path, mask_texture(mesh, masks, args.res, tile))
            written.append(path)
    for path in written:
        print(path)
    return 0
