# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""The demo's microstructure figures: the stages and the scans beside the presets (Fig. 3, Fig. 4's patches), the
exemplar and fit-candidate sheets, and the cheek at rest, stretched and compressed (Fig. 8).
"""

from __future__ import annotations

import json
import os
from typing import Any

import numpy as np

from ..contract.interface import ShaderInterface
from ..contract.presets import load_presets, preset_values
from ..evaluate import fit_workers
from ..evaluate.control import CREASES_BRIGHT, SCAN_CAPTURE, load_exemplar
from ..evaluate.texstats import Capture, Prep, display, load_grey
from ..io.sheet import contact_sheet, save_image, to_display
from ..io.usdmesh import read_stage
from ..render.harness import Session
from ..site.paths import DATA_DIR, SCENES_DIR


def hillshade(h: np.ndarray, pixel: float) -> np.ndarray:
    """A height field (H, W) in metres as shaded relief in [0, 1], lit from the upper left at 45 degrees."""
    gy, gx = np.gradient(h, pixel)
    n = np.stack([-gx, gy, np.ones_like(h)], -1)
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    light = np.array([-0.5, 0.5, 0.707])
    return np.clip(n @ (light / np.linalg.norm(light)), 0, 1)


def fig3(out: str, res: int) -> str:
    """The composition stages, baked on the compressed plane: each output of the network."""
    session = Session()
    stage = read_stage(os.path.join(SCENES_DIR, "plane_uniaxial_compress.usda"))
    for md in stage.meshes:  # a 1 cm close-up of the compressed patch: folds and pores both visible
        md.points, md.rest = md.points * 0.1, md.rest * 0.1
    session.load_stage(stage)
    stages = [("ruga_wrinkles", "compression", {}, "1. compression"),
              ("ruga_wrinkles", "height", {}, "2. wrinkles"),
              ("ruga_microstructure", "cells", {"tau_s": 0.0}, "3. cells, no contrast (tau_s 0)"),
              ("ruga_microstructure", "cells", {}, "4. cells eta (Eq. 7)"),
              ("ruga_microstructure", "micro_height", {}, "5. micro height"),
              ("ruga_microstructure", "height", {"base_height": None}, "6. wrinkles + micro")]
    tiles, labels = [], []
    wr = ShaderInterface.load("ruga_wrinkles")
    wheight = None
    for shader, output, params, label in stages:
        iface = ShaderInterface.load(shader)
        p = {k: iface.coerce(k, v) for k, v in preset_values(iface, "skin").items()}
        p.update({k: v for k, v in params.items() if v is not None})
        session.set_shader(iface, p)
        data = session.bake(output, res, res)
        if "base_height" in params:  # the layered sum: the baked wrinkle height plus this layer
            if wheight is None:
                session.set_shader(wr, {})
                wheight = session.bake("height", res, res)
                session.set_shader(iface, p)
            data = session.bake("micro_height", res, res) + wheight
        if shader == "ruga_wrinkles" and output == "height":
            wheight = data
        if output == "compression":  # a strain: shown on a fixed scale (0 black, 0.5 white)
            tiles.append(to_display(data / 0.5, 1.0))
        elif "height" in output:  # heights as shaded relief, so folds and pores both read
            tiles.append(to_display(hillshade(data[..., 0], 0.01 / res)[..., None], 1.0))
        else:
            lo, hi = float(np.percentile(data, 1)), float(np.percentile(data, 99))
            tiles.append(to_display((data - lo) / max(hi - lo, 1e-12), 1.0))
        labels.append(label)
    tiles += _scan_beside_preset(res)
    labels += ["7. skin scan (forehead), 0.12 mm texel", "8. 'skin' micro height, 0.12 mm texel"]
    path = os.path.join(out, "fig3_stages.png")
    save_image(contact_sheet(tiles, labels, 4, "Composition of the skin pattern (1 cm patch, compressed 30%); "
                             "7-8: the fitted preset beside the scan at the scan's texel"), path)
    return path


#: The poses of the strain-response figure: (label, stretch along x); y is left as it is.
MICRO_STRAIN_POSES = (("rest", 1.0), ("stretched 20% along x", 1.2), ("compressed 20% along x", 0.8))


def fig8_micro_strain(out: str, res: int) -> str:
    """The same 1 cm of cheek skin (the skin_cheek preset's microstructure) at rest, stretched 20 % and compressed
    20 % along x: its height as shaded relief and its bumped normal at ``res`` px (UV space, so the same skin in
    every row), and its in-shader roughness at 0.4 mm texels, where the fine octave is past resolution and goes to
    the bump-to-roughness (one fixed scale for every row)."""
    iface = ShaderInterface.load("ruga_microstructure")
    params = {k: iface.coerce(k, v) for k, v in preset_values(iface, "skin_cheek").items()}
    session = Session()
    rest = read_stage(os.path.join(SCENES_DIR, "plane_rest.usda"))
    for md in rest.meshes:  # a 1 cm patch
        md.points, md.rest = md.points * 0.1, md.rest * 0.1
    session.load_stage(rest)
    session.set_shader(iface, params)
    tiles, labels, rough = [], [], []
    for label, stretch in MICRO_STRAIN_POSES:
        pose = read_stage(os.path.join(SCENES_DIR, "plane_rest.usda"))
        for md in pose.meshes:
            md.points = md.points * 0.1 * np.array([stretch, 1.0, 1.0])
        session.set_points(pose)
        h = session.bake("micro_height", res, res)[..., 0].astype(np.float64)
        n = session.bake("bump_normal", res, res)
        r = session.bake("roughness", 24, 24)
        rough.append(float(r[..., 0].mean()))
        tiles += [to_display(hillshade(h, 0.01 / res)[..., None], 1.0),
                  to_display(0.5 + 0.5 * n, 1.0),
                  to_display(np.repeat(np.repeat(r, res // 24 + 1, 0), res // 24 + 1, 1)[:res, :res] / 0.6, 1.0)]
        labels += [f"{label}\nheight", f"{label}\nnormal", f"{label}\nroughness {rough[-1]:.3f}"]
    path = os.path.join(out, "fig8_micro_strain.png")
    save_image(contact_sheet(tiles, labels, 3, "1 cm of cheek skin: the furrows answer to the strain across them "
                             "(roughness at 0.4 mm texels, 0 black to 0.6 white)"), path)
    return path


#: The exemplars the skin and leather presets were fitted to (data/; provenance in its README).
SKIN_EXEMPLARS = ("skin_forehead_disp_512.png", "skin_scalp_left_384.png", "skin_scalp_right_384.png",
                  "skin_jaw_left_384.png", "skin_chin_384.png")
LEATHER_EXEMPLARS = ("leather037_roughness_512.png", "leather037_roughness_br_512.png")
EXEMPLAR_TEXEL = 0.12e-3  # metres per pixel of the scans (an estimate, data/README.md)


def exemplar_sheet(out: str, size: int = 192) -> str:
    """The fitted skin and leather presets beside the exemplars they were fitted to, at the same texel: each
    exemplar's central ``size`` px crop and the preset's ``micro_height`` baked on a flat patch of ``size`` px at
    the exemplars' 0.12 mm texel (pattern seeds 0, 1, ...), every tile preprocessed alike (the fit's high-pass of
    8 px, standardised) and shown over +-3 standard deviations. The leather roughness maps are shown as the fit
    reads them, height = 1 - roughness (creases low)."""
    prep = Prep(highpass=8.0, scale=1)
    session, iface = _micro_patch(size)
    presets = load_presets()
    tiles, labels = [], []
    for preset, files in (("skin", SKIN_EXEMPLARS), ("leather", LEATHER_EXEMPLARS)):
        t, l = _exemplar_tiles(files, size, prep)
        tiles += t
        labels += l
        params = presets[preset]["ruga_microstructure"]
        tiles += _preset_tiles(session, iface, params, len(files), size, prep, preset)
        labels += [f"'{preset}' preset, seed {seed}" for seed in range(len(files))]
    path = os.path.join(out, "fig3_exemplars.png")
    side = size * EXEMPLAR_TEXEL * 1e3
    save_image(contact_sheet(tiles, labels, len(SKIN_EXEMPLARS),
                             f"Fitted presets beside their exemplars, {side:.0f} mm patches at 0.12 mm per pixel "
                             "(high-passed, standardised)"), path)
    return path


def _micro_patch(size: int) -> tuple[Any, Any]:
    """A renderer session holding a flat ``size`` px patch at the scans' texel, and ruga_microstructure's interface:
    where the microstructure sheets bake their tiles."""
    session = Session()
    session.load_stage(fit_workers.patch_stage(size, EXEMPLAR_TEXEL))
    return session, ShaderInterface.load("ruga_microstructure")


def _exemplar_tiles(files: tuple[str, ...], size: int, prep: Any) -> tuple[list[np.ndarray], list[str]]:
    """The central ``size`` px of each exemplar in data/ as the fit reads it (leather maps negated), preprocessed by
    ``prep`` and shown over +-3 standard deviations, with their labels."""
    tiles, labels = [], []
    for f in files:
        img = load_exemplar(os.path.join(DATA_DIR, f), f in CREASES_BRIGHT)
        y0, x0 = (img.shape[0] - size) // 2, (img.shape[1] - size) // 2
        tiles.append(display(prep.apply(img[y0:y0 + size, x0:x0 + size], f)))
        stem = os.path.splitext(f)[0].replace("_disp", "")
        labels.append(f"{stem.replace('_roughness', '')}, negated" if f in CREASES_BRIGHT else stem)
    return tiles, labels


def _preset_tiles(session: Any, iface: Any, params: dict[str, Any], n: int, size: int, prep: Any,
                  name: str, captures: list[tuple[Any, float]] | None = None) -> list[np.ndarray]:
    """micro_height of ``params`` on the session's patch for pattern seeds 0..n-1, preprocessed like the exemplars;
    with ``captures`` (a (texstats.Capture, band) per tile), first recorded as that exemplar was (ruga fit --capture)."""
    tiles = []
    for seed in range(n):
        session.set_shader(iface, {k: iface.coerce(k, v) for k, v in {**params, "seed": seed}.items()})
        img = session.bake("micro_height", size, size)[..., 0].astype(np.float64)
        if captures:
            cap, band = captures[seed]
            img = cap.apply(img, band, name)
        tiles.append(display(prep.apply(img, name)))
    return tiles


def _scan_captures(files: tuple[str, ...]) -> list[tuple[Any, float]]:
    """The skin scans' recording (control.SCAN_CAPTURE) with each file's own band depth, for _preset_tiles."""
    cap = Capture.parse(SCAN_CAPTURE)
    return [(cap, cap.band(load_exemplar(os.path.join(DATA_DIR, f)))) for f in files]


#: Skin fits measured and not shipped (docs/notes/evaluation-journal.md, "Searching harder"): (label, record, extra values).
#: The earlier fit and the finalists fit are shown as they shipped or would ship, with the literature octave at
#: 0.17 mm plateaus; all three compared their candidates with the scans unrecorded (no ruga fit --capture).
REJECTED_FITS = (("earlier fit", "skin_fit_uncaptured.json", {"cell_octaves": 2, "cell_lacunarity": 2.4, "cell_gain": 0.35}),
                 ("finalists fit", "skin_fit_finalists.json", {"cell_octaves": 2, "cell_lacunarity": 28.4, "cell_gain": 0.35}),
                 ("bounded fit", "skin_fit_bounded.json", {}))


def fit_candidates_sheet(out: str, size: int = 192) -> str:
    """Four skin exemplars, the shipped skin preset (as baked, and as each column's scan would have recorded it: what
    the fit compared) and the skin fits measured but not shipped (REJECTED_FITS), each baked on a ``size`` px patch
    at the scans' texel for pattern seeds 0-3, preprocessed as the fit sees them."""
    prep = Prep(highpass=8.0, scale=1)
    session, iface = _micro_patch(size)
    shipped = load_presets()["skin"]["ruga_microstructure"]
    files = SKIN_EXEMPLARS[:4]
    tiles, labels = _exemplar_tiles(files, size, prep)
    fits = [("shipped 'skin'", shipped, None), ("shipped, as recorded", shipped, _scan_captures(files))]
    for label, record, extra in REJECTED_FITS:
        with open(os.path.join(DATA_DIR, "fit", record), encoding="utf-8") as fh:
            fits.append((label, {**shipped, **json.load(fh)["fitted"], **extra}, None))
    for label, params, captures in fits:
        tiles += _preset_tiles(session, iface, params, len(files), size, prep, label, captures)
        labels += [f"{label}, seed {seed}" for seed in range(len(files))]
    path = os.path.join(out, "fit_candidates.png")
    save_image(contact_sheet(tiles, labels, len(files), "Skin scans; the shipped fit, baked and as recorded; three "
                             f"fits not shipped ({size * EXEMPLAR_TEXEL * 1e3:.0f} mm at 0.12 mm/px, high-passed)"), path)
    return path


def _scan_beside_preset(res: int) -> list[np.ndarray]:
    """Fig. 3's last two tiles: 1 cm of the forehead scan and the skin preset's micro_height baked on a flat 1 cm
    patch at the scan's texel (83 px of 0.12 mm), both high-passed and standardised alike, shown at ``res`` px."""
    n = int(round(0.01 / EXEMPLAR_TEXEL))
    prep = Prep(highpass=8.0, scale=1)
    scan = load_grey(os.path.join(DATA_DIR, SKIN_EXEMPLARS[0]))
    y0, x0 = (scan.shape[0] - n) // 2, (scan.shape[1] - n) // 2
    session, iface = _micro_patch(n)
    params = load_presets()["skin"]["ruga_microstructure"]
    session.set_shader(iface, {k: iface.coerce(k, v) for k, v in params.items()})
    bake = session.bake("micro_height", n, n)[..., 0].astype(np.float64)
    idx = np.arange(res) * n // res  # nearest-neighbour enlargement: the texels stay visible
    return [display(prep.apply(img, name))[idx][:, idx] for img, name in
            ((scan[y0:y0 + n, x0:x0 + n], "scan"), (bake, "skin"))]
