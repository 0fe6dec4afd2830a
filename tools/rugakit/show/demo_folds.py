# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""The demo's fold figures, baked on the rest pose: the folds over the compression sweep (Fig. 6), the phasor
field beside Blender's Gabor Texture through the same profile, and folds on a curved compression field.
"""

from __future__ import annotations

import os

import numpy as np

from ..author.strain import mesh_strain
from ..contract.interface import ShaderInterface
from ..contract.presets import load_presets, preset_values
from ..evaluate.blender_gabor import bake_gabor
from ..io.sheet import contact_sheet, save_image, to_display
from ..io.usdmesh import read_stage
from ..reference.folds import crease_ratio, critical_strain, envelope_cv, wavelength
from ..reference.motions import COMPRESS_SWEEP, SWEEP_SIDE
from ..render.harness import Session
from ..site.paths import SCENES_DIR
from ..site.progress import note
from .demo_micro import hillshade


def fig6_folds(out: str, res: int) -> str:
    """Baked 5 cm of the compress_sweep plane at 3, 10, 20, 30, 40 % shortening: the skin preset's Gabor option
    against its phasor folds (the default), shaded relief (same light), and one row of the height across the folds
    below each."""
    scene = os.path.join(SCENES_DIR, "compress_sweep.usda")
    wr = ShaderInterface.load("ruga_wrinkles")
    session = Session()
    session.load_stage(read_stage(scene, 1.0))
    full = 4 * res  # bake the 0.2 m plane, show its central quarter (5 cm)
    tiles, labels = [], []
    for label, extra in (("Gabor option", {"fold_noise": "gabor"}), ("phasor", {})):
        session.set_shader(wr, dict(preset_values(wr, "skin"), **extra))
        for e in (0.03, 0.1, 0.2, 0.3, 0.4):
            f = COMPRESS_SWEEP.index(e) + 1
            session.set_points(read_stage(scene, float(f)))
            h = session.bake("height", full, full)[..., 0].astype(np.float64)
            c = h[full // 2 - res // 2:full // 2 + res // 2, full // 2 - res // 2:full // 2 + res // 2]
            relief = hillshade(c, SWEEP_SIDE / full)
            prof = np.ones((res // 3, res))
            row = c[res // 2]
            span = max(3.0 * c.std(), 1e-12)  # per tile: the profile's shape (its growth shows in the relief)
            ys = np.clip(((0.5 - 0.45 * row / span) * (res // 3)).astype(int), 0, res // 3 - 1)
            for x in range(res):
                prof[ys[x]:, x] = 0.35
            tiles.append(to_display(np.concatenate([relief, prof], 0)[..., None], 1.0))
            labels.append(f"{label} {e:.0%}")
    path = os.path.join(out, "fig6_folds.png")
    save_image(contact_sheet(tiles, labels, 5, "5 cm of skin under 3-40 % shortening: the Gabor option (top), the phasor folds"), path)
    return path


#: Blender's Gabor Texture with Ruga's fold kernel reach: its kernels (radius 1 in scaled space, exp(-pi d^2), the
#: same 0.05 truncation as gabor.h) span Frequency wavelengths, and the skin preset's bandwidth 0.3 gives a radius of
#: sqrt(-ln 0.05 / pi) / K(0.3) = 4.43 wavelengths (include/ruga/noise/gabor.h).
BLENDER_KERNEL_FREQUENCY = 4.43


def folds_phasor(out: str, res: int) -> str:
    """The skin preset's phasor folds on the compress_sweep plane shortened 30 %, beside its Gabor option and
    Blender's Gabor Texture on the same patch (its Value, and its Phase through the same crease profile), each as
    shaded relief of the central 5 cm, labelled with the envelope coefficient of variation of the whole 0.2 m
    bake (reference.folds.envelope_cv). Returns the image's path; prints the four numbers."""
    scene = os.path.join(SCENES_DIR, "compress_sweep.usda")
    wr = ShaderInterface.load("ruga_wrinkles")
    skin = load_presets()["skin"]["ruga_wrinkles"]
    full = 4 * res
    fields = []
    session = Session()
    session.load_stage(read_stage(scene, 8.0))
    for label, extra in (("Ruga phasor", {}), ("Ruga Gabor option", {"fold_noise": "gabor"})):
        session.set_shader(wr, dict(preset_values(wr, "skin"), **extra))
        fields.append((label, session.bake("height", full, full)[..., 0].astype(np.float64)))
    del session
    r = float(crease_ratio(0.3, critical_strain(skin["stiffness_ratio"]), 0.35, skin["crease"]))
    g = bake_gabor(scene, 8.0, full, 1.0 / wavelength(skin["film_thickness"], skin["stiffness_ratio"]), ratio=r,
                   kernel_frequency=BLENDER_KERNEL_FREQUENCY)
    rms = fields[0][1].std()
    fields.append(("Blender Gabor phase + profile", g["profile"] * rms))
    fields.append(("Blender Gabor value", (g["value"] - g["value"].mean()) / g["value"].std() * rms))
    tiles, labels = [], []
    c0 = full // 2 - res // 2
    for label, h in fields:
        cv = envelope_cv(h)
        note("demo", f"folds_phasor: {label}: envelope coefficient of variation {cv:.3f}")
        tiles.append(to_display(hillshade(h[c0:c0 + res, c0:c0 + res], SWEEP_SIDE / full)[..., None], 1.0))
        labels.append(f"{label}: CV {cv:.2f}")
    path = os.path.join(out, "folds_phasor.png")
    save_image(contact_sheet(tiles, labels, 2, "Skin shortened 30 %, envelope CV"), path)
    return path


def folds_curved(out: str, res: int) -> str:
    """The curved compression field of tests/shaders/folds_curved (scenes/bend_rings.usda): the elbow's fine folds
    follow the rings; the cheek's broad folds with the fine folds' long kernel show the per-triangle steps of the
    compression direction as seams, with the cheek's own isotropic kernel they do not (docs/folds.md). Second row:
    the same with the per-vertex strain of tools/ruga strain (strain_source; continuous strain, curved crests)."""
    wr = ShaderInterface.load("ruga_wrinkles")
    session = Session()
    stage = read_stage(os.path.join(SCENES_DIR, "bend_rings.usda"))
    elbow = load_presets()["skin_elbow"]["ruga_wrinkles"]
    cases = (("skin_elbow", {}, "skin_elbow: rings at 4 mm"),
             ("skin_cheek", {"bandwidth": elbow["bandwidth"], "crest_length": elbow["crest_length"]},
              "skin_cheek with the fine folds' kernel:\nseams along the triangles"),
             ("skin_cheek", {}, "skin_cheek, its own isotropic kernel"))
    tiles, labels = [], []
    for vertex in (False, True):
        if vertex:
            for md in stage.meshes:
                md.strain = mesh_strain(md)
        session.load_stage(stage)
        for preset, extra, label in cases:
            params = preset_values(wr, preset)
            params.update({k: wr.coerce(k, v) for k, v in extra.items()})
            session.set_shader(wr, params)
            h = session.bake("height", res, res)[..., 0].astype(np.float64)
            grey = np.clip((h - h.mean()) / max(6.0 * h.std(), 1e-30) + 0.5, 0.0, 1.0)  # +-3 std, linear grey
            tiles.append(np.repeat((grey * 255 + 0.5).astype(np.uint8)[..., None], 3, axis=2))
            labels.append(label.split(":")[0] + ", per-vertex strain (ruga strain)" if vertex else label)
    path = os.path.join(out, "folds_curved.png")
    save_image(contact_sheet(tiles, labels, 3, "bend_rings: 30 % radial shortening about a point below the plane "
                             "(rings 50-150 mm), baked height over the 0.1 m plane; top: strain from derivatives, "
                             "bottom: per-vertex strain"), path)
    return path
