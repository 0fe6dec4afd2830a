# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""Folds that follow a curved compression field, as numbers.

bend_rings (rugakit.author.scenes.bend_deform) shortens a 0.1 m plane by 30 % along the radii of rings about
o = (0, -0.1): the compression direction is radial everywhere (no shear: the map keeps angles), so folds should
be rings with the material's wavelength. The references are that geometry (written here from the scene's
definition), the film-on-foundation wavelength of rugakit.reference.folds, and NumPy measurements.
"""

from __future__ import annotations

import os

import numpy as np

from rugakit.reference import folds as R
from rugakit.author import scenes as S
from rugakit.author.scene import scene_text
from rugakit.reference import motions as M
from rugakit.contract.presets import load_presets
from rugakit.reference.strain import rasterize_uv

P = load_presets()["skin_elbow"]["ruga_wrinkles"]
LAM = R.wavelength(P["film_thickness"], P["stiffness_ratio"])
SIDE, CENTRE = M.BEND_SIDE, M.BEND_CENTRE


def _h(ctx, name):
    return ctx.images[f"{name}.height"][..., 0].astype(np.float64)


def _rest_xy(n):
    """Rest (x, y) of each pixel centre of an n x n bake over st in [0, 1]^2 (row 0 at t near 1)."""
    c = (np.arange(n) + 0.5) / n
    return np.meshgrid((c - 0.5) * SIDE, (0.5 - c) * SIDE)


def _polar(h, rho0, rho1, phi1=0.3, nr=720, nphi=600):
    """The height resampled on rings: rows at polar angles in [-phi1, phi1] about o, columns at rest radii."""
    return R.ring_resample(h, SIDE, (0.0, -CENTRE), rho0, rho1, phi1, nr, nphi)


def _half_lag(p, dx, axis):
    """Lag (m) at which the autocorrelation of p along `axis` first falls below 1/2 (rugakit.reference.folds)."""
    return R.half_correlation_lag(p, dx, axis)


def check_crests_are_the_rings(ctx):
    """The height's gradient points along the radius (crests along the rings) in every folded 12.5 mm tile:
    the structure tensor's angle to the radial direction (the scene's compression direction, analytic)."""
    g = ctx.images["bend.height_gradient"][..., :2].astype(np.float64)
    n = g.shape[0]
    x, y = _rest_xy(n)
    r = np.hypot(x, y + CENTRE)
    ux, uy = x / r, (y + CENTRE) / r
    d = ctx.images["bend.compression_dir"][..., :2].astype(np.float64)
    dev = np.degrees(np.arccos(np.clip(np.abs(d[..., 0] * ux + d[..., 1] * uy), 0, 1)))
    print(f"    the shader's compression direction vs the radius: max {dev.max():.2f} deg")
    # constant over each triangle: off the pixel's radius by at most the angle a 2.1 mm face spans at 50 mm
    assert dev.max() < np.degrees(np.sqrt(2) * SIDE / S.BEND_N / 0.05), "the scene's compression is not radial"
    angles = R.ring_crest_angles(g, SIDE, (0.0, -CENTRE))
    print(f"    {len(angles)} tiles: crest angle to the rings max {max(angles):.2f} deg, median {np.median(angles):.2f}")
    assert len(angles) > 48 and max(angles) < 5.0, f"crests off the rings by up to {max(angles):.1f} deg"


def check_wavelength_across_the_rings(ctx):
    """The power-spectrum peak along the radii (rest radii 55-145 mm) is the material's wavelength."""
    p, rho, _ = _polar(_h(ctx, "bend"), 0.055, 0.145)
    lam = R.spectral_peak_wavelength(p, rho[1] - rho[0])
    print(f"    across the rings: {lam * 1e3:.3f} mm, formula 2 pi h (r/3)^(1/3) = {LAM * 1e3:.3f} mm")
    assert abs(lam / LAM - 1) < 0.05, f"wavelength {lam * 1e3:.3f} mm vs {LAM * 1e3:.3f} mm"


def check_crests_coherent_along_the_rings(ctx):
    """Along the curved crests (arc length on each ring) the height stays correlated above 1/2 for at least one
    wavelength at every radius (the isotropic kernel: 0.69), and on the widest rings (> 30 wavelengths) for at
    least 0.8 of the flat plane's length along its straight crests."""
    flat = _h(ctx, "flat")
    flat_half = _half_lag(flat, SIDE / flat.shape[0], axis=0) / LAM  # along y: the crests of a compression along x
    rows = []
    for r0, r1 in ((0.06, 0.09), (0.09, 0.12), (0.12, 0.145)):
        p, rho, phi = _polar(_h(ctx, "bend"), r0, r1)
        ds = 0.5 * (r0 + r1) * (phi[1] - phi[0])
        rows.append((r0, r1, _half_lag(p, ds, axis=0) / LAM))
    print("    along-crest autocorrelation halves at (wavelengths): "
          + ", ".join(f"rings {a * 1e3:.0f}-{b * 1e3:.0f} mm: {v:.2f}" for a, b, v in rows) + f"; flat plane {flat_half:.2f}")
    assert min(v for _, _, v in rows) >= 1.0, "crests shorter than a wavelength on the curved field"
    assert rows[-1][2] >= 0.8 * flat_half, f"widest rings {rows[-1][2]:.2f} vs flat {flat_half:.2f} wavelengths"


def _triangles(n, mesh):
    """Triangle of each pixel: the fan triangulation, the diagonal Cycles splits these quads along (their
    compression_dir is constant on either side of it)."""
    _, tri_st = mesh.triangles()
    return rasterize_uv(np.asarray(mesh.st, dtype=np.float64)[tri_st], n, n)[0]


def check_no_seams_between_triangles(ctx):
    """The compression direction is constant over each triangle (P and Pref are linear there), so the fold
    field's direction changes from triangle to triangle; the kernels' phases are measured from their own
    impulses, so the phase jumps at triangle edges by the turn of the direction across the edge times the
    kernel's reach along the crest. The Gabor sum turns that into a height jump scaled by its envelope, the
    phasor into one at full contrast everywhere (and larger where the intensity is low and the phase moves
    most, as 1 / |G|): measured (rugakit.reference.folds.facet_seams) on 2.1 mm faces of a field turning at radii
    50-150 mm, 0.058 (phasor) and 0.028 (Gabor option) of the rms height for the elbow preset, bounded at 7 % and
    4 %; about half as much for the forehead's long crests on faces half the size (subdividing, or binding
    per-vertex strain, is the remedy)."""
    coarse = S.bend_rings().meshes[0].meshdata()
    fine_scene = S.bend_rings(2 * S.BEND_N)
    path = os.path.join(ctx.out_dir, "bend_rings_fine.usda")
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(scene_text(fine_scene))
    ctx.bake("forehead96", path, ["height"], [1024, 1024], args=["--preset", "skin_forehead"])
    seams = {}
    for name in ("bend", "bend_gabor", "cheek", "forehead48"):
        h = _h(ctx, name)
        seams[name] = R.facet_seams(h, _triangles(h.shape[0], coarse))
    flat_mesh = S.plane_uniaxial_compress().meshes[0].meshdata()
    seams["flat"] = R.facet_seams(_h(ctx, "flat"), _triangles(512, flat_mesh))
    seams["forehead96"] = R.facet_seams(_h(ctx, "forehead96"), _triangles(1024, fine_scene.meshes[0].meshdata()))
    print("    height jumps at face edges / rms height: " + ", ".join(f"{k} {v:.4f}" for k, v in seams.items()))
    assert abs(seams["flat"]) < 0.005, "a straight field has no face-to-face change: the measure is off"
    for name, bound in (("bend", 0.07), ("cheek", 0.07), ("bend_gabor", 0.04)):
        assert seams[name] < bound, f"{name}: seams at face edges ({seams[name]:.3f} of the rms height)"
    ratio = seams["forehead96"] / seams["forehead48"]
    assert 0.35 < ratio < 0.65, f"seams with faces half the size: {ratio:.2f} of the coarse mesh's (about 1/2)"
