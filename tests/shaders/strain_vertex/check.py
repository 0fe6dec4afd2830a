# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""Per-vertex strain: ruga_wrinkles with the Green-Lagrange primvars of tools/ruga strain (strain_source).

References: the closed-form principal stretches of the affine planes (reference.motions.plane_analytic), the rings of
bend_rings (the compression is radial about a point below the plane, scenes.bend_deform) with the
film-on-foundation wavelength (rugakit.reference.folds), and rugakit.reference.folds.facet_seams for the jumps at triangle edges.
"""

from __future__ import annotations

import os
import subprocess

import numpy as np

from rugakit.reference import folds as R
from rugakit.author import scenes as S
from rugakit.author.scene import scene_text
from rugakit.reference import motions as M
from rugakit.site.paths import REPO_ROOT
from rugakit.contract.presets import load_presets
from rugakit.reference.strain import rasterize_uv
from rugakit.author.strain import mesh_strain, write_layer

RUGA = os.path.join(REPO_ROOT, "tools", "ruga")
RES = [24, 24]
OUTS = ["stretch", "compression", "compression_dir", "strain_binding", "wrinkle_amount", "coverage"]
TOL = 1e-4


def _scene(ctx, name, scene=None):
    path = os.path.join(ctx.out_dir, f"{name}.usda")
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(scene_text(scene or getattr(S, name)()))
    return path


def _strain_layer(ctx, name, scene=None):
    """The scene written into the output directory and `ruga strain`'s layer over it (the user's command)."""
    path = _scene(ctx, name, scene)
    layer = os.path.join(ctx.out_dir, f"{name}.strain.usda")
    proc = subprocess.run([RUGA, "strain", path, "-o", layer], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    return layer


def _px(ctx, name, out):
    cov = ctx.images[f"{name}.coverage"][..., 0] > 0
    assert cov.all(), f"{name}: plane not fully covered"
    return ctx.images[f"{name}.{out}"][cov].astype(np.float64)


def _angle(a, b):
    return np.degrees(np.arccos(np.clip(np.abs((a * b).sum(-1)) / np.linalg.norm(a, axis=-1)
                                        / np.linalg.norm(b, axis=-1), 0, 1)))


def check_closed_form_through_the_primvars(ctx):
    """Every affine plane with its ruga strain layer: strain_binding 1 and the closed-form principal stretches
    and compression direction, as the derivatives give them, via the Pref parameter and the shader's lookup."""
    for base in ("plane_uniaxial_compress", "plane_pure_shear", "plane_simple_shear", "plane_nonconformal",
                 "plane_rigid"):
        a = M.plane_analytic(base)
        layer = _strain_layer(ctx, base)
        for bind in ("param", "lookup"):
            name = f"{base}.vertex.{bind}"
            ctx.bake(name, layer, OUTS, RES, args=["--bind", bind])
            what = f"{base} ({bind})"
            assert np.unique(_px(ctx, name, "strain_binding")).tolist() == [1.0], f"{what}: primvars not used"
            es, ec = _px(ctx, name, "stretch"), _px(ctx, name, "compression")
            assert np.abs(es - (a["sigma1"] - 1)).max() < TOL, f"{what}: stretch off the closed form"
            assert np.abs(ec - (1 / a["sigma2"] - 1)).max() < TOL, f"{what}: compression off the closed form"
            if a["compression_dir"] is not None:
                ang = _angle(_px(ctx, name, "compression_dir"), a["compression_dir"][None, :]).max()
                assert ang < 0.5, f"{what}: compression direction off by {ang:.2f} deg"


def check_primvars_drive_the_strain(ctx):
    """The tensor, not the geometry, decides when present: plane_rest carrying plane_uniaxial_compress's strain
    folds with that compression; strain_source derivatives ignores the primvars (no strain); strain_source
    vertex on a scene without them falls back to the derivatives with one warning."""
    rest_scene = S.plane_rest()
    compressed = S.plane_uniaxial_compress().meshes[0].meshdata()
    path = _scene(ctx, "plane_rest")
    layer = os.path.join(ctx.out_dir, "plane_rest.with_compression.usda")
    write_layer(layer, path, {rest_scene.meshes[0].meshdata().path: [(None, mesh_strain(compressed))]},
                {"test": "strain_vertex"})
    ctx.bake("rest.tensor", layer, OUTS, RES)
    assert np.unique(_px(ctx, "rest.tensor", "strain_binding")).tolist() == [1.0]
    assert np.abs(_px(ctx, "rest.tensor", "compression") - (1 / 0.7 - 1)).max() < TOL
    assert _px(ctx, "rest.tensor", "wrinkle_amount").min() > 0, "the primvars' compression does not fold"
    ctx.bake("rest.derivatives", layer, OUTS, RES, params={"strain_source": "derivatives"})
    assert np.unique(_px(ctx, "rest.derivatives", "strain_binding")).tolist() == [0.0]
    assert np.abs(_px(ctx, "rest.derivatives", "compression")).max() < TOL, "derivatives: strain at rest"
    assert _px(ctx, "rest.derivatives", "wrinkle_amount").max() == 0.0
    plain = _scene(ctx, "plane_uniaxial_compress")
    ctx.bake("compress.vertex_missing", plain, OUTS, [16, 16], params={"strain_source": "vertex"})
    assert np.unique(_px(ctx, "compress.vertex_missing", "strain_binding")).tolist() == [0.0]
    assert np.abs(_px(ctx, "compress.vertex_missing", "compression") - (1 / 0.7 - 1)).max() < 1e-3
    # one bake of one output (each output is its own bake pass), with the renderer's log: OSL's warnings
    proc = ctx.bake("compress.vertex_missing_log", plain, ["compression"], [16, 16],
                    params={"strain_source": "vertex"}, args=["--verbose"])
    lines = [ln for ln in (proc.stdout + proc.stderr).splitlines() if "strain_source is vertex but no usable" in ln]
    assert len(lines) == 1, f"expected one fallback warning over 256 pixels, got {len(lines)}"


def _triangles(n, mesh):
    _, tri_st = mesh.triangles()
    return rasterize_uv(np.asarray(mesh.st, dtype=np.float64)[tri_st], n, n)[0]


def check_no_seams_on_a_curved_field(ctx):
    """bend_rings, skin_forehead (crests reaching 56 mm along the rings), 2.1 mm faces: with the derivatives'
    strain the height jumps at triangle edges by 5.7 % of its rms (docs/folds.md); with ruga strain's layer
    (the direction interpolated across the faces) below 1 %, the crests still the rings within 5 deg (the
    structure tensor of the height's gradient, 12.5 mm tiles, on the elbow preset's folds of
    check_crests_coherent_along_curved_rings) and the wavelength across them the preset's."""
    p = load_presets()["skin_forehead"]["ruga_wrinkles"]
    lam = R.wavelength(p["film_thickness"], p["stiffness_ratio"])
    scene = S.bend_rings()
    plain = _scene(ctx, "bend_rings", scene)
    layer = _strain_layer(ctx, "bend_rings", scene)
    mesh = scene.meshes[0].meshdata()
    outs = ["height", "strain_binding"]
    seams = {}
    for tag, path in (("derivatives", plain), ("vertex", layer)):
        ctx.bake(f"bend.{tag}", path, outs, [1024, 1024], args=["--preset", "skin_forehead"])
        h = ctx.images[f"bend.{tag}.height"][..., 0].astype(np.float64)
        seams[tag] = R.facet_seams(h, _triangles(h.shape[0], mesh))
    print("    height jumps at face edges / rms height: " + ", ".join(f"{k} {v:.4f}" for k, v in seams.items()))
    assert seams["derivatives"] > 0.03, "the derivatives' seams are gone: the comparison cannot fail"
    assert seams["vertex"] < 0.01, f"seams with the per-vertex strain: {seams['vertex']:.4f} of the rms"
    assert np.unique(ctx.images["bend.vertex.strain_binding"][..., 0]).tolist() in ([1.0], [0.0, 1.0])
    # wavelength across the rings: the power-spectrum peak along the radii
    h = ctx.images["bend.vertex.height"][..., 0].astype(np.float64)
    prof, rho, _ = R.ring_resample(h, M.BEND_SIDE, (0.0, -M.BEND_CENTRE), 0.055, 0.145, nr=1440, nphi=400)
    got = R.spectral_peak_wavelength(prof, rho[1] - rho[0])
    print(f"    wavelength across the rings {got * 1e3:.2f} mm, formula {lam * 1e3:.2f} mm")
    assert abs(got / lam - 1) < 0.05


def check_crests_coherent_along_curved_rings(ctx):
    """skin_elbow on bend_rings: along the rings the height stays correlated as long as along the straight crests
    of the same material on a flat plane measured over the same length (each ring band's arc; a window's own mean
    removed shortens the measure, so the flat plane is cut into windows of that arc): >= 0.9 of it on every band
    with the per-vertex strain and its curved crests (gabor.h), where the derivatives' straight, per-triangle
    crests fall short on the tightest band (60-90 mm, 15-22 wavelengths)."""
    p_elbow = load_presets()["skin_elbow"]["ruga_wrinkles"]
    lam = R.wavelength(p_elbow["film_thickness"], p_elbow["stiffness_ratio"])
    scene = S.bend_rings()
    paths = {"derivatives": os.path.join(ctx.out_dir, "bend_rings.usda"),
             "vertex": os.path.join(ctx.out_dir, "bend_rings.strain.usda")}
    if not all(os.path.exists(p) for p in paths.values()):
        _strain_layer(ctx, "bend_rings", scene)
    for tag, path in paths.items():
        ctx.bake(f"elbow.{tag}", path, ["height", "height_gradient"], [512, 512], args=["--preset", "skin_elbow"])
    # the direction per 12.5 mm tile from three pattern seeds pooled: one realisation's dislocations tilt a tile
    # of three wavelengths by up to 6 degrees on their own
    for seed in (1, 2):
        ctx.bake(f"elbow.vertex{seed}", paths["vertex"], ["height_gradient"], [512, 512], params={"seed": seed},
                 args=["--preset", "skin_elbow"])
    grads = np.stack([ctx.images[f"elbow.{n}.height_gradient"][..., :2].astype(np.float64)
                      for n in ("vertex", "vertex1", "vertex2")])
    angles = R.ring_crest_angles(grads, M.BEND_SIDE, (0.0, -M.BEND_CENTRE))
    print(f"    crests vs rings (three seeds pooled): max {max(angles):.2f} deg over {len(angles)} tiles")
    assert len(angles) > 48 and max(angles) < 5.0, f"crests off the rings by up to {max(angles):.1f} deg"
    ctx.bake("elbow.flat", _scene(ctx, "plane_uniaxial_compress"), ["height"], [512, 512], args=["--preset", "skin_elbow"])
    flat = ctx.images["elbow.flat.height"][..., 0].astype(np.float64)
    dx = M.BEND_SIDE / flat.shape[0]
    rows = {}
    for r0, r1 in ((0.06, 0.09), (0.09, 0.12), (0.12, 0.145)):
        got = {}
        for tag in paths:
            h = ctx.images[f"elbow.{tag}.height"][..., 0].astype(np.float64)
            p, _, phi = R.ring_resample(h, M.BEND_SIDE, (0.0, -M.BEND_CENTRE), r0, r1)
            ds = 0.5 * (r0 + r1) * (phi[1] - phi[0])
            got[tag] = R.half_correlation_lag(p, ds) / lam
        m = int(round(ds * len(phi) / dx))  # the flat plane along its crests (y), in windows of the band's arc
        got["flat"] = np.mean([R.half_correlation_lag(flat[i:i + m], dx) / lam
                               for i in range(0, flat.shape[0] - m + 1, m // 4)])
        rows[(r0, r1)] = got
    print("    along-crest correlation halves at (wavelengths; flat plane over the same arc): " + "; ".join(
        f"{a * 1e3:.0f}-{b * 1e3:.0f} mm: derivatives {g['derivatives']:.2f}, vertex {g['vertex']:.2f}, "
        f"flat {g['flat']:.2f}" for (a, b), g in rows.items()))
    for (a, b), g in rows.items():
        assert g["vertex"] >= 0.9 * g["flat"], \
            f"rings {a * 1e3:.0f}-{b * 1e3:.0f} mm: {g['vertex']:.2f} vs flat {g['flat']:.2f}"
    tight = rows[(0.06, 0.09)]
    assert tight["derivatives"] < 0.9 * tight["flat"], \
        "the straight crests keep up on the tightest band: the check cannot fail"
