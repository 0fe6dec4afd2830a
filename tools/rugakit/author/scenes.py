# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""Generators of Ruga's reference scenes (the committed ``scenes/*.usda``), with their analytic strain.

``python -m rugakit.author.scenes [--out DIR] [--check]`` writes every scene as text USD into ``scenes/`` (or DIR);
the output is deterministic (same bytes every run). ``--check`` regenerates into a temporary directory and
exits 1 if a committed file is missing or differs.

Every scene: upAxis Z, metersPerUnit 1 (metres), a ``/World`` Xform holding the mesh and a camera
``/World/Camera`` (planes seen from +Z looking down −Z, cylinders and the sphere from −Y looking along +Y,
framing the mesh over all frames; lens and apertures in tenths of a scene unit as USD specifies: a 50 mm
lens on a 36 mm square back), ``primvars:st`` (texCoord2f), ``primvars:Pref`` (point3f, vertex),
startTimeCode/endTimeCode at 24 time codes per second, and the analytic strain in the layer's ``doc`` and
``customLayerData`` (``ruga:analytic``; constant cases also ``ruga:principalStretches`` = (σ1, σ2)).

Static scenes author ``points`` as a default value (no time samples), so any frame reads the same pose.
Animated scenes sample ``points`` at integer frames; USD interpolates linearly between them, so their
analytic functions hold exactly at integer frames only.

The motions and their analytic strains (the planes' maps, the elbow's bend, the twist, the squash, the sweep and
the rings) are :mod:`rugakit.reference.motions`: closed forms written independently of
:mod:`rugakit.reference.strain`, for tests.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path
from typing import Callable

import numpy as np

from ..contract.command import module_main
from ..io.atomic import atomic_output
from ..reference.motions import (ANIM_FRAMES, BEND_SIDE, COMPRESS_SWEEP, PLANE_MAPS, PLANE_SIDE, SWEEP_SIDE,
                                 bend_deform, elbow_deform, plane_analytic, sphere_scale, twist_deform)
from ..site.paths import SCENES_DIR
from .scene import Scene, SceneMesh, View, cylinder, grid_plane, scene_text, uv_sphere


# ----------------------------------------------------------------------------------------------- data


#: The elbow's views: the inside of the bend at its full 120° (the compressed side faces the arc's centre, +x),
#: and a 2.5 cm close-up of it where the microstructure's cells are 8 px at 320 px.
ELBOW_VIEWS = (
    View("inside", (0.17, -0.08, 0.03), (0.035, 0.0, 0.0), 50.0, 25.0,
         "The inside of the bend at 120 degrees, about 10 cm across: the folds across the compression."),
    View("inside_close", (0.06875, -0.02, 0.0075), (0.035, 0.0, 0.0), 50.0, 25.0,
         "A 2.5 cm close-up of the inside of the bend: the folds and the microstructure's cells."),
)
#: The ICT face's views: a 10 cm three-quarter close-up of the right eye corner (the face's +x side) with the
#: forehead above it and the cheek below, about 0.3 mm per pixel at 320 px (the 2.6 mm crow's feet resolved).
FACE_VIEWS = (
    View("eye_corner", (0.155, -0.30, 0.075), (0.04, -0.08, 0.04), 70.0, 30.0,
         "The right eye corner, forehead and cheek, three-quarter, 10 cm across, at the broad smile (frame 30): "
         "crow's feet fan from the eye corner; frame 7 (surprise) shows the forehead lines."),
)


# ------------------------------------------------------------------------------------------ geometry


# -------------------------------------------------------------------------------------------- scenes


def _plane_scene(name: str, doc: str, width: float = PLANE_SIDE, height: float = PLANE_SIDE) -> Scene:
    """A static plane scene deformed by PLANE_MAPS[name]."""
    mesh = grid_plane(width, height)
    F, t = PLANE_MAPS[name]
    mesh.points = mesh.rest @ F.T + t
    ref = plane_analytic(name)
    return Scene(
        name=name,
        doc=doc,
        meshes=[mesh],
        layer_data={"ruga:principalStretches": (ref["sigma1"], ref["sigma2"])},
    )


def plane_rest() -> Scene:
    """Square 0.1 m plane in XY, 16×16 quads, st = ((x+0.05)/0.1, (y+0.05)/0.1); points = rest: zero strain."""
    return _plane_scene("plane_rest", plane_rest.__doc__ or "")


def plane_uniaxial_stretch() -> Scene:
    """plane_rest with x scaled by 1.5: principal stretches (1.5, 1), stretch along x."""
    return _plane_scene("plane_uniaxial_stretch", plane_uniaxial_stretch.__doc__ or "")


def plane_uniaxial_compress() -> Scene:
    """plane_rest with x scaled by 0.7: principal stretches (1, 0.7), compression along x."""
    return _plane_scene("plane_uniaxial_compress", plane_uniaxial_compress.__doc__ or "")


def plane_biaxial() -> Scene:
    """plane_rest with x scaled by 1.3 and y by 0.8: principal stretches (1.3, 0.8)."""
    return _plane_scene("plane_biaxial", plane_biaxial.__doc__ or "")


def plane_pure_shear() -> Scene:
    """plane_rest under F = [[1, 0.3], [0.3, 1]] (XY): stretches (1.3, 0.7), stretch at 45°, compression at 135°."""
    return _plane_scene("plane_pure_shear", plane_pure_shear.__doc__ or "")


def plane_simple_shear() -> Scene:
    """plane_rest under x' = x + 0.4 y: stretches sqrt(1.04) ± 0.2; the rest-space stretch direction is at
    atan(σ1) ≈ 50.65° to x (deformed: atan(1/σ1) ≈ 39.35°), compression at 90° to it."""
    return _plane_scene("plane_simple_shear", plane_simple_shear.__doc__ or "")


def plane_rigid() -> Scene:
    """plane_rest rotated 37° about (1,2,3)/√14 and moved by (0.3, −0.2, 0.5): zero strain."""
    return _plane_scene("plane_rigid", plane_rigid.__doc__ or "")


def plane_nonconformal() -> Scene:
    """0.1 × 0.05 m plane, 16×16 quads, st spanning [0,1]² (UV map stretched 2:1, not conformal), compressed
    by F = R(30°) diag(0.6, 1) R(−30°): true principal stretches (1, 0.6), compression at 30° to x. The
    paper's model (F = g·G⁻¹) gives other values here because G is not a multiple of I."""
    return _plane_scene("plane_nonconformal", plane_nonconformal.__doc__ or "", PLANE_SIDE, 0.5 * PLANE_SIDE)


def compress_sweep() -> Scene:
    """0.2 m square plane, 16×16 quads, st spanning [0,1]², shortened along x by COMPRESS_SWEEP[frame - 1]
    (frames 1-9: 0, 1, 2, 3, 5, 10, 20, 30, 40 %): principal stretches (1, 1 - shortening), compression
    along x. For the physical response's sweep."""
    mesh = grid_plane(SWEEP_SIDE, SWEEP_SIDE)
    mesh.samples = {i + 1: mesh.rest * np.array([1.0 - e, 1.0, 1.0]) for i, e in enumerate(COMPRESS_SWEEP)}
    return Scene(name="compress_sweep", doc=compress_sweep.__doc__ or "", meshes=[mesh], start=1,
                 end=len(COMPRESS_SWEEP))


BEND_N = 48


def bend_rings(n: int = BEND_N) -> Scene:
    """0.1 m square plane, 48×48 quads (n), st spanning [0,1]², shortened 30 % along the radius of rings about
    (0, −0.1) (rest radii 50-150 mm), angles kept: a compression field whose direction turns with position
    (radial everywhere), for folds that must follow a curved field (their crests are the rings).
    Principal stretches at rest radius ρ: 0.7 across the rings (radial, the compression), ρ′/ρ along them,
    ρ′ = 0.1 + 0.7 (ρ − 0.1) (1.3 at ρ = 50 mm, 1 at 100 mm, 0.9 at 150 mm)."""
    mesh = grid_plane(BEND_SIDE, BEND_SIDE, n)
    mesh.points = bend_deform(mesh.rest)
    return Scene(name="bend_rings", doc=bend_rings.__doc__ or "", meshes=[mesh])


def _animated(mesh: SceneMesh, deform: Callable[[np.ndarray, float], np.ndarray]) -> SceneMesh:
    """Sample `deform` at every integer frame of ANIM_FRAMES."""
    mesh.samples = {f: deform(mesh.rest, f) for f in range(ANIM_FRAMES[0], ANIM_FRAMES[1] + 1)}
    return mesh


def _elbow(name: str, nu: int, nv: int, subdivision: str) -> Scene:
    """An elbow scene of the given resolution (see :func:`elbow`)."""
    return Scene(
        name=name,
        doc=(elbow.__doc__ or "") + f" This file: {nu}×{nv} quads, subdivisionScheme {subdivision}.",
        meshes=[_animated(cylinder(nu, nv, subdivision), elbow_deform)],
        start=ANIM_FRAMES[0],
        end=ANIM_FRAMES[1],
        view="side",
    )


def elbow() -> Scene:
    """Bending cylinder (R = 0.04 m, L = 0.4 m along Z, z in ±0.2), frames 1..25, bend angle 0 → 120°
    (smoothstep in time), pure bending about the centre into the XZ plane towards +x: the neutral axis keeps
    its length on an arc of radius Rb = L/angle, cross-sections stay circular and normal to the arc. A point
    at rest angle θ (distance y = R cos θ from the axis, towards the inside) has axial stretch
    (Rb − y)/Rb = 1 − R cos θ·angle/L and circumferential stretch 1 (rigid cross-sections)."""
    scene = _elbow("elbow", 48, 40, "catmullClark")
    scene.views = ELBOW_VIEWS
    return scene


def elbow_cage() -> Scene:
    """The elbow with subdivisionScheme none (the faceted cage): a layer over elbow.usda (sublayered)."""
    scene = _elbow("elbow_cage", 48, 40, "none")
    scene.base = "./elbow.usda"
    return scene


def elbow_fine() -> Scene:
    """The elbow at 96×80 quads, subdivisionScheme none (refinement studies)."""
    return _elbow("elbow_fine", 96, 80, "none")


def _twist(name: str, nu: int, nv: int) -> Scene:
    """A twist scene of the given resolution (see :func:`twist`)."""
    return Scene(
        name=name,
        doc=(twist.__doc__ or "") + f" This file: {nu}×{nv} quads.",
        meshes=[_animated(cylinder(nu, nv, "none"), twist_deform)],
        start=ANIM_FRAMES[0],
        end=ANIM_FRAMES[1],
        view="side",
    )


def twist() -> Scene:
    """Twisting cylinder (R = 0.04 m, L = 0.4 m), frames 1..25: the cross-section at z turns by
    φ = κ z (z0 = 0), κ growing 0 → (π/2)/0.4 rad/m (smoothstep in time). In arc-length coordinates
    (Rθ, z): G = I, g = [[1, γ], [γ, 1 + γ²]], γ = Rκ; principal stretches sqrt(1 + γ²/4) ± γ/2
    (σ1 σ2 = 1), uniform over the surface."""
    return _twist("twist", 48, 40)


def twist_fine() -> Scene:
    """The twist at 96×80 quads (refinement studies)."""
    return _twist("twist_fine", 96, 80)


def sphere_squash() -> Scene:
    """UV sphere (R = 0.05 m, 48 around × 24 bands, triangle fans at the welded poles, lat-long st), frame 1
    rest, frame 2 squashed by A = diag(1, 1, 0.6). Principal stretches: those of A on the tangent plane,
    sqrt(eig(Pᵀ AᵀA P)) for an orthonormal tangent basis P, i.e. (1, sqrt(n_z² + 0.36 (1 − n_z²)))
    for the unit normal n."""
    mesh = uv_sphere(48, 24)
    mesh.samples = {f: mesh.rest * np.array([1.0, 1.0, sphere_scale(f)]) for f in (1, 2)}
    return Scene(name="sphere_squash", doc=sphere_squash.__doc__ or "", meshes=[mesh], start=1, end=2, view="side")


def face() -> Scene:
    """The ICT face (data/ict_face, MIT: scanned expression blend shapes, frames 1-40 at 24 fps; the
    expressions' frames are in its README) with its painted skin regions, as a Catmull-Clark surface (the
    cage-resolution head, smooth strain), and its named views. A layer over
    ../data/ict_face/ict_face_regions.usda; the face has no analytic strain."""
    return Scene(name="face", doc=face.__doc__ or "", meshes=[], start=1, end=40,
                 base="../data/ict_face/ict_face_regions.usda", overrides={"/World/Head": "catmullClark"},
                 views=FACE_VIEWS)


SCENES: dict[str, Callable[[], Scene]] = {
    f.__name__: f
    for f in (
        plane_rest,
        plane_uniaxial_stretch,
        plane_uniaxial_compress,
        plane_biaxial,
        plane_pure_shear,
        plane_simple_shear,
        plane_rigid,
        plane_nonconformal,
        compress_sweep,
        bend_rings,
        elbow,
        elbow_cage,
        elbow_fine,
        twist,
        twist_fine,
        sphere_squash,
        face,
    )
}


# ------------------------------------------------------------------------------------------- writing


#: Refinement-study scenes (~8 MB of text each): generated on demand (``ruga scenes --extra DIR``) or in
#: memory by tests, never committed.
EXTRA = ("elbow_fine", "twist_fine")
COMMITTED = tuple(n for n in SCENES if n not in EXTRA)
#: Committed scenes that are layers over real data (no analytic strain, their own time range and camera)
DATA_LAYERS = ("face",)
#: The analytic reference scenes
REFERENCE = tuple(n for n in COMMITTED if n not in DATA_LAYERS)


def write_scenes(out: str | Path, names: list[str] | tuple[str, ...] | None = None) -> list[Path]:
    """Write the named scenes (the committed set by default) as ``<out>/<name>.usda``; return the paths."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for name in names or COMMITTED:
        path = out / f"{name}.usda"
        with atomic_output(str(path)) as tmp:
            Path(tmp).write_text(scene_text(SCENES[name]()), encoding="utf-8", newline="\n")
        paths.append(path)
    return paths


def check_scenes(out: str | Path) -> list[str]:
    """Regenerate the committed scenes into a temporary directory; return the names of files that differ."""
    out = Path(out)
    bad = []
    with tempfile.TemporaryDirectory(prefix="ruga-scenes-") as tmp:
        for fresh in write_scenes(tmp):
            committed = out / fresh.name
            if not committed.is_file() or committed.read_bytes() != fresh.read_bytes():
                bad.append(fresh.name)
    return bad


def build_parser(ap: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Arguments of ``ruga scenes`` / ``python -m rugakit.author.scenes``."""
    ap.description = __doc__.split("\n\n")[0]
    ap.add_argument("--out", default=SCENES_DIR, help="directory of the .usda files (default: %(default)s)")
    ap.add_argument("--check", action="store_true", help="exit 1 if a file in --out differs from a fresh generation")
    ap.add_argument("--extra", metavar="DIR", help=f"also write the refinement scenes ({', '.join(EXTRA)}) into DIR")
    return ap


def run(args: argparse.Namespace) -> int:
    """Write the scenes, or with --check compare them with a fresh generation."""
    if args.check:
        bad = check_scenes(args.out)
        for name in bad:
            print(f"scenes: {Path(args.out) / name} is missing or differs from a fresh generation", file=sys.stderr)
        if bad:
            print("scenes: run 'tools/ruga scenes' to regenerate", file=sys.stderr)
            return 1
        print(f"scenes: {len(COMMITTED)} files in {args.out} are up to date")
        return 0
    for path in write_scenes(args.out):
        print(path)
    if args.extra:
        for path in write_scenes(args.extra, EXTRA):
            print(path)
    return 0


def main(argv: list[str] | None = None) -> int:
    """``python -m rugakit.author.scenes`` (what ``tools/ruga scenes`` runs)."""
    return module_main("scenes", build_parser, run, argv)


if __name__ == "__main__":
    sys.exit(main())
