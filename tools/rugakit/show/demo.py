# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""``ruga demo``: the pictures of the method, rendered into one directory (``build/demo/`` by the preset).

- ``fig1_elbow.png``: the bent elbow without Ruga, with Gabor noise (the artist response) and with the default
  phasor folds (skin preset), side by side (paper Fig. 1);
- ``elbow_bend.gif`` and ``elbow_bend/frame_NNNN.png``: the bend as an animated sequence;
- ``tension_sheet.png``: the tension map <stretch, compression, 0> over the animation;
- ``sweep_rho_omega.png``: the wrinkle height over a rho x omega grid, for lookdev;
- ``fig2_layers.png``: close-up of the mesostructure (dynamic wrinkles) with the microstructure layered on (Fig. 2);
- ``fig3_stages.png``: the composition stages of the skin pattern (Fig. 3);
- ``fig3_exemplars.png``: the fitted skin and leather presets beside their exemplars, at the same texel;
- ``fit_candidates.png``: the skin scans, the shipped fit and the skin fits measured but not shipped;
- ``fig4_materials.png``: the four materials — skin, leather, rubber, gold — on the bent elbow (Fig. 4);
- ``fig5_face.png``: the real face (ICT-FaceKit, data/ict_face) neutral, surprised and smiling, without and
  with Ruga's physical folds (forehead skin; the eye corners and the cheeks painted as periorbital and cheek
  skin through the Region Masks of ict_face_regions.usda), and its tension map;
- ``folds_curved.png``: folds on a curved compression field (scenes/bend_rings.usda), with and without the per-vertex
  strain (tools/ruga strain), and the seams a kernel that
  reaches too far along the crests makes there (docs/folds.md);
- ``fig6_folds.png``: folds over the shortening (3-40 %), the skin preset's Gabor option against its phasor folds,
  as shaded relief and a height profile across the folds;
- ``folds_phasor.png``: the phasor folds beside the Gabor option and Blender's Gabor Texture (its value, and its
  phase through the same profile) on the same patch, with each one's envelope coefficient of variation;
- ``fig8_micro_strain.png``: 1 cm of cheek skin at rest, stretched 20 % and compressed 20 %: the furrows' strain
  response in height, normal and roughness;
- ``fig7_wrinklemaps.png``: authored wrinkle maps on the face (made by ``ruga wrinklemap`` at the peak frames),
  driven by the compression along each map's direction, beside the procedural folds and with them;
- ``fig9_face_glsl.png``: the face at the surprise baked by ``ruga bake`` with Fig. 5's parameters through OSL
  and through GLSL (``--backend glsl``: the genglsl node, the painted regions as vertex streams), and their
  difference (where no OpenGL can be had, skipped, saying why);
- ``quickstart_face.png``: the README quickstart's close-up of the face (``ruga render face --beauty --camera
  eye_corner``);
- ``presets/<preset>.png``: one thumbnail per preset of shaders/presets.json (wrinkles and microstructure on the
  elbow's ``inside`` view at full bend), the README's gallery and ``tools/ruga presets NAME``.

``--quick`` halves resolutions and samples. ``--publish DIR`` also copies the README's images into DIR.
"""

from __future__ import annotations

import argparse
import os
import shutil
import time
from typing import Any

import numpy as np

from ..author import wrinklemap
from ..author.scenes import ELBOW_VIEWS, FACE_VIEWS
from ..contract.interface import ShaderInterface
from ..contract.presets import load_presets, preset_values, region_values
from ..io.exr import read_exr
from ..io.sheet import contact_sheet, display_data, save_gif, save_image, to_display
from ..io.usdmesh import read_stage
from ..render import bake, render
from ..render.glslbake import library_dir
from ..render.harness import Session
from ..site.display import ruga_gl_missing
from ..site.errors import RugaError
from ..site.paths import DATA_DIR, SCENES_DIR, available_shaders, build_dir
from ..site.progress import note, track
from .demo_folds import fig6_folds, folds_curved, folds_phasor
from .demo_micro import exemplar_sheet, fig3, fig8_micro_strain, fit_candidates_sheet
from .sweep import build_parser as sweep_parser, run as sweep_run

#: The scenes' named views (rugakit.author.scenes, the cameras under /World/Cameras): the inside of the elbow's bend,
#: its 2.5 cm close-up, and the face's eye corner.
ELBOW_VIEW, ELBOW_CLOSE = ELBOW_VIEWS
FACE_VIEW = FACE_VIEWS[0]
ELBOW_SUN = (0.0, 0.5, -0.85)  # travelling down the arm's axis: the folds' crests catch it
SKIN_FALLBACK = {"base_color": [0.8, 0.52, 0.42], "roughness": 0.4, "subsurface_weight": 0.15,
                 "subsurface_radius": [1.0, 0.35, 0.2], "subsurface_scale": 0.002}
MATERIALS = ("skin", "leather", "rubber", "gold")
#: The ICT face (data/ict_face): a three-quarter view of the forehead and the right eye corner.
FACE = os.path.join(DATA_DIR, "ict_face", "ict_face_expressions.usdc")
#: Its painted skin regions (tools/ruga facemask; data/ict_face/README.md): eye corners, cheeks, forehead.
FACE_REGIONS = os.path.join(os.path.dirname(FACE), "ict_face_regions.usda")
FACE_SUN = (-0.3, 0.45, -0.84)  # from above, grazing the forehead: horizontal lines catch it
FACE_FRAMES = ((1.0, "neutral"), (7.0, "surprise"), (30.0, "smile"))


def _log(msg: str) -> None:
    note("demo", msg)


def _material(preset: str) -> dict[str, Any]:
    return dict(load_presets().get(preset, {}).get("material", SKIN_FALLBACK))


#: Fig. 1's panels: label, parameters over the skin preset (None: no wrinkles). The Gabor option as plain anisotropic Gabor noise under the artist response (rho, omega): the look of the
#: paper's wrinkles, shown beside the default phasor folds.
GABOR_ARTIST = {"response_model": "artist", "fold_noise": "gabor", "bandwidth": 1.0, "crest_length": 1.0,
                "crease": 0.0}
FIG1_PANELS = (("without: base mesh only", None), ("Gabor noise (artist, fold_noise gabor)", GABOR_ARTIST),
               ("phasor folds (skin preset, the default)", {}))


def fig1(session: Any, wrinkles: Any, out: str, w: int, h: int, spp: int) -> str:
    """Without wrinkles, with the artist response and with the physical folds, side by side."""
    from PIL import Image  # Pillow: only where an image is written

    tiles = []
    for label, extra in FIG1_PANELS:
        params = preset_values(wrinkles, "skin")
        if extra is None:
            params.update(response_model="artist", rho=0.0)
        else:
            params.update({k: wrinkles.coerce(k, v) for k, v in extra.items()})
        session.set_beauty([(wrinkles, params)], _material("skin"), sun_direction=ELBOW_SUN, sun_strength=3.0)
        session.look_at(ELBOW_VIEW.eye, ELBOW_VIEW.target, w, h, lens=ELBOW_VIEW.lens)
        tmp = os.path.join(out, f".fig1_{len(tiles)}.png")
        session.render_beauty(tmp, w, h, spp)
        tiles.append((np.asarray(Image.open(tmp).convert("RGB")), label))
        os.unlink(tmp)
    path = os.path.join(out, "fig1_elbow.png")
    save_image(contact_sheet([t for t, _ in tiles], [lab for _, lab in tiles], len(tiles),
                             "Elbow bent 120 degrees: the same mesh without Ruga, with Gabor noise and with the "
                             "phasor folds"), path)
    return path


def bend_sequence(session: Any, wrinkles: Any, scene: str, out: str, w: int, h: int, spp: int,
                  frames: list[float]) -> tuple[str, str]:
    """The bend, frame by frame (PNG sequence + GIF)."""
    from PIL import Image  # Pillow: only where an image is written

    seq_dir = os.path.join(out, "elbow_bend")
    os.makedirs(seq_dir, exist_ok=True)
    session.set_beauty([(wrinkles, preset_values(wrinkles, "skin"))], _material("skin"),
                       sun_direction=ELBOW_SUN, sun_strength=3.0)
    session.look_at(ELBOW_VIEW.eye, ELBOW_VIEW.target, w, h, lens=ELBOW_VIEW.lens)
    images = []
    for i, f in enumerate(frames, 1):
        _log(f"bend sequence [{i}/{len(frames)}] frame {f:g}")
        session.set_points(read_stage(scene, f))
        path = os.path.join(seq_dir, f"frame_{int(f):04d}.png")
        session.render_beauty(path, w, h, spp)
        images.append(np.asarray(Image.open(path).convert("RGB")))
    gif = os.path.join(out, "elbow_bend.gif")
    save_gif(images + images[-2:0:-1], gif, fps=12)  # there and back
    return gif, seq_dir


def tension_sheet(session: Any, wrinkles: Any, scene: str, out: str, w: int, h: int, frames: list[float]) -> str:
    """The tension map through the scene's own camera (side view: compressed inside, stretched outside)."""
    session.set_shader(wrinkles, {})
    session.set_camera(read_stage(scene, frames[0]).camera, w, h)
    tiles = []
    for f in frames:
        session.set_points(read_stage(scene, f))
        tiles.append(to_display(session.render_output("tension", w, h, 4), 2.0))
    path = os.path.join(out, "tension_sheet.png")
    save_image(contact_sheet(tiles, [f"frame {f:g}" for f in frames], 5,
                             "tension map <stretch, compression, 0> x2 over the bend"), path)
    return path


def _layers(session: Any, preset: str, micro: bool = True) -> list[tuple[Any, dict[str, Any]]]:
    w = ShaderInterface.load("ruga_wrinkles")
    layers = [(w, preset_values(w, preset))]
    if micro:
        m = ShaderInterface.load("ruga_microstructure")
        layers.append((m, preset_values(m, preset)))
    return layers


def fig2(session: Any, out: str, w: int, h: int, spp: int) -> str:
    """Close-up: wrinkles alone | wrinkles + microstructure."""
    from PIL import Image  # Pillow: only where an image is written

    tiles, labels = [], []
    for label, micro in (("mesostructure: dynamic wrinkles", False), ("+ microstructure (pores, furrows)", True)):
        session.set_beauty(_layers(session, "skin", micro), _material("skin"), sun_direction=ELBOW_SUN, sun_strength=3.0)
        session.look_at(ELBOW_CLOSE.eye, ELBOW_CLOSE.target, w, h, lens=ELBOW_CLOSE.lens)
        tmp = os.path.join(out, f".fig2_{len(tiles)}.png")
        session.render_beauty(tmp, w, h, spp * 2, denoise=False)  # the denoiser would wipe the pores out
        tiles.append(np.asarray(Image.open(tmp).convert("RGB")))
        labels.append(label)
        os.unlink(tmp)
    path = os.path.join(out, "fig2_layers.png")
    save_image(contact_sheet(tiles, labels, 2, "Layered mesostructure and microstructure, elbow close-up"), path)
    return path


def fig4(session: Any, out: str, w: int, h: int, spp: int) -> str:
    """The four materials on the bent elbow."""
    from PIL import Image  # Pillow: only where an image is written

    tiles = []
    for preset in MATERIALS:
        _log(f"Fig. 4: {preset}")
        session.set_beauty(_layers(session, preset, True), _material(preset), sun_direction=ELBOW_SUN,
                           sun_strength=3.0)
        session.look_at(ELBOW_VIEW.eye, ELBOW_VIEW.target, w, h, lens=ELBOW_VIEW.lens)
        tmp = os.path.join(out, f".fig4_{preset}.png")
        session.render_beauty(tmp, w, h, spp)
        tiles.append(np.asarray(Image.open(tmp).convert("RGB")))
        os.unlink(tmp)
    path = os.path.join(out, "fig4_materials.png")
    save_image(contact_sheet(tiles, list(MATERIALS), 4, "Material response presets (paper Fig. 4)"), path)
    return path


def preset_thumbnails(session: Any, out: str, w: int, h: int, spp: int) -> list[str]:
    """``presets/<preset>.png``: every preset's wrinkles and microstructure on the elbow's inside view."""
    from PIL import Image  # Pillow: only where an image is written

    folder = os.path.join(out, "presets")
    os.makedirs(folder, exist_ok=True)
    paths = []
    for preset in load_presets():
        session.set_beauty(_layers(session, preset, True), _material(preset), sun_direction=ELBOW_SUN,
                           sun_strength=3.0)
        session.look_at(ELBOW_VIEW.eye, ELBOW_VIEW.target, w, h, lens=ELBOW_VIEW.lens)
        path = os.path.join(folder, f"{preset}.png")
        session.render_beauty(path, w, h, spp)
        Image.open(path).convert("RGB").save(path, optimize=True)
        paths.append(path)
    return paths


def face_params(wr: Any) -> dict[str, Any]:
    """Fig. 5's wrinkles: the forehead skin preset, the eye corners (region) as skin_eyes, the cheeks (region2) as
    skin_cheek."""
    return {**preset_values(wr, "skin_forehead"), **region_values(wr, "region_", "skin_eyes"),
            **region_values(wr, "region2_", "skin_cheek")}


def fig5_face(out: str, w: int, h: int, spp: int) -> str:
    """The ICT face: neutral / surprise / smile, without and with the physical folds, and the tension map.

    The face is read through its painted skin regions (``FACE_REGIONS``, made by ``tools/ruga facemask``): the
    primvars ``region`` (eye corners) and ``region2`` (cheeks) become mesh attributes that the harness wires into
    the wrinkles' Region Mask and Region 2 Mask (wiring.bind_primvars); forehead skin elsewhere."""
    from PIL import Image  # Pillow: only where an image is written

    wr = ShaderInterface.load("ruga_wrinkles")
    params = face_params(wr)
    scene = FACE_REGIONS if os.path.exists(FACE_REGIONS) else FACE
    session = Session()
    stage = read_stage(scene, 1.0)
    for md in stage.meshes:  # the cage-resolution head as a subdivision surface: smooth strain (its README)
        md.subdivision = "catmullClark"
    session.load_stage(stage)
    rows: dict[str, list[np.ndarray]] = {"without": [], "with": [], "tension": []}
    for f, name in FACE_FRAMES:
        _log(f"Fig. 5: face, {name} (frame {f:g})")
        session.set_points(read_stage(scene, f))
        for key, layers in (("without", []), ("with", [(wr, params)])):
            session.set_beauty(layers, _material("skin_forehead"), sun_direction=FACE_SUN, sun_strength=3.0)
            session.look_at(FACE_VIEW.eye, FACE_VIEW.target, w, h, lens=FACE_VIEW.lens)
            tmp = os.path.join(out, f".fig5_{key}_{int(f)}.png")
            session.render_beauty(tmp, w, h, spp)
            rows[key].append(np.asarray(Image.open(tmp).convert("RGB")))
            os.unlink(tmp)
        session.set_shader(wr, {})
        session.look_at(FACE_VIEW.eye, FACE_VIEW.target, w, h, lens=FACE_VIEW.lens)
        rows["tension"].append(to_display(session.render_output("tension", w, h, 4), 2.0))
    tiles, labels = [], []
    for key, text in (("without", ""), ("with", " + Ruga"), ("tension", ": tension")):
        for (f, name), img in zip(FACE_FRAMES, rows[key]):
            tiles.append(img)
            labels.append(f"{name}{text}")
    path = os.path.join(out, "fig5_face.png")
    save_image(contact_sheet(tiles, labels, 3, "ICT face, physical folds: forehead, eye corners (skin_eyes), "
                             "cheek (skin_cheek)"), path)
    return path


def sweep(out: str, res: int) -> str:
    path = os.path.join(out, "sweep_rho_omega.png")
    args = sweep_parser(argparse.ArgumentParser()).parse_args(
        [os.path.join(SCENES_DIR, "plane_uniaxial_compress.usda"), "--bake", "--res", str(res), str(res),
         "--x", "rho=0.0001,0.0003,0.0006,0.001", "--y", "omega=100,250,500", "--param", "response_model=artist",
         "-o", path])
    sweep_run(args)
    return path


def build_parser(p: argparse.ArgumentParser) -> argparse.ArgumentParser:
    p.description = __doc__.splitlines()[0].split(": ", 1)[1]
    p.add_argument("--out", default=None, help="output directory (default: <build>/demo)")
    p.add_argument("--quick", action="store_true", help="half resolution and samples")
    p.add_argument("--publish", metavar="DIR", help="also copy the README's images into DIR (e.g. docs/images)")
    p.add_argument("--threads", type=int, default=0, help="render threads (0: all cores)")
    return p


def quickstart_face(out: str) -> list[str]:
    """The README quickstart's last command as a user types it, into ``quickstart_face.png``."""
    path = os.path.join(out, "quickstart_face.png")
    _cli(render, ["face", "--beauty", "--camera", "eye_corner", "--res", "384", "-o", path])
    return [path]


def _cli(module: Any, argv: list[str]) -> None:
    """Run a subcommand in this process, as a user types it."""
    parser = argparse.ArgumentParser()
    module.build_parser(parser)
    module.run(parser.parse_args(argv))


def fig7_wrinklemaps(out: str, res: int, spp: int) -> str:
    """Authored wrinkle maps on the ICT face, made by ``ruga wrinklemap`` at the peak frames (the forehead at
    surprise, the eye corners at the smile, each over its painted mask) and blended by ruga_wrinklemaps from the
    compression along each map's own direction: at surprise and at the smile, the maps alone, the procedural
    folds alone, and both (the maps under the folds)."""
    from PIL import Image  # Pillow: only where an image is written

    regions = os.path.join(DATA_DIR, "ict_face", "ict_face_regions.1001.png")
    maps = {}
    for name, frame, channel in (("forehead", 7, 2), ("crows", 30, 0)):
        maps[name] = os.path.join(out, f".map_{name}.tx")
        _cli(wrinklemap, ["face", "--frame", str(frame), "--res", "512", "--mask", regions, "--mask-channel",
                          str(channel), "-o", maps[name]])
    blend = []
    for i, (name, channel) in enumerate((("forehead", 2), ("crows", 0)), 1):
        blend += ["--param", f"maps.map{i}={maps[name]}", "--param", f"maps.map{i}_direction=map", "--param",
                  f"maps.map{i}_mask={regions}", "--param", f"maps.map{i}_mask_channel={channel}", "--param",
                  f"maps.map{i}_full=0.1"]
    no_folds = ["--param", "wrinkles.response_model=artist", "--param", "wrinkles.rho=0"]
    tiles, labels = [], []
    for frame, expression in ((7, "surprise"), (30, "smile")):
        for label, extra in (("authored maps", ["--maps", *blend, *no_folds]), ("procedural folds", []),
                             ("maps + folds", ["--maps", *blend])):
            tmp = os.path.join(out, f".fig7_{frame}_{len(tiles)}.png")
            _cli(render, ["face", "--beauty", "--camera", "eye_corner", "--frame", str(frame), "--res", str(res),
                          "--spp", str(spp), *extra, "-o", tmp])
            tiles.append(np.asarray(Image.open(tmp).convert("RGB")))
            labels.append(f"{expression}: {label}")
            for f in (tmp, tmp[:-4] + ".exr"):
                os.unlink(f)
    for f in maps.values():
        os.unlink(f)
    path = os.path.join(out, "fig7_wrinklemaps.png")
    save_image(contact_sheet(tiles, labels, 3, "ICT face: authored wrinkle maps driven by directional strain, "
                             "and the procedural folds"), path)
    return path


def _shaded(normal: np.ndarray) -> np.ndarray:
    """A bump normal lit by FACE_SUN (Lambert, white at normal incidence), (H, W, 1)."""
    light = -np.asarray(FACE_SUN, dtype=np.float64) / np.linalg.norm(FACE_SUN)
    return np.clip(normal[..., :3] @ light, 0.0, 1.0)[..., None]


def _unit(v: np.ndarray) -> np.ndarray:
    """Vectors along the last axis, normalised (zero stays zero)."""
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-30)


def _covered_box(data: np.ndarray) -> tuple[slice, slice]:
    """The rows and columns of the pixels a bake covers (non-zero), with a few pixels' margin."""
    rows, cols = np.nonzero(np.abs(data).sum(-1) > 0)
    if not len(rows):
        raise RugaError("the face bake covers no pixel of the UV tile")
    pad = 4
    return (slice(max(rows.min() - pad, 0), rows.max() + pad + 1),
            slice(max(cols.min() - pad, 0), cols.max() + pad + 1))


def fig9_face_glsl(out: str, res: int) -> str:
    """The ICT face at the surprise (frame 7, the forehead lines) baked by one ``ruga bake`` command with Fig. 5's
    parameters (face_params: the painted regions bound as primvars) through OSL and through GLSL, the UV tile
    1001 cropped to the face: the height and the bump normal lit by FACE_SUN, each beside the other backend's and
    their difference (|height difference| 100x, white at 1 % of the height's 99.5th percentile, the normals' angle
    white at 0.5 degree)."""
    wr = ShaderInterface.load("ruga_wrinkles")
    argv = ["face", "--frame", "7", "--shader", "ruga_wrinkles", "--res", str(res)]
    for k, v in face_params(wr).items():
        argv += ["--param", f"{k}={' '.join(map(str, v)) if isinstance(v, (list, tuple)) else v}"]
    baked = {}
    for backend in ("osl", "glsl"):
        files = {o: os.path.join(out, f".fig9_{backend}_{o}.exr") for o in ("height", "bump_normal")}
        _cli(bake, [*argv, "--backend", backend, *[a for o, f in files.items() for a in ("-o", f"{o}={f}")]])
        baked[backend] = {o: read_exr(f).astype(np.float64) for o, f in files.items()}
        for f in files.values():
            os.unlink(f)
    osl, glsl = baked["osl"], baked["glsl"]
    box = _covered_box(osl["bump_normal"])
    covered = np.abs(osl["bump_normal"]).sum(-1) > 0
    peak = float(np.percentile(np.abs(osl["height"][covered]), 99.5)) or 1.0  # a few sliver pixels spike
    heights, note_ = display_data([osl["height"][box], glsl["height"][box]], 0.5 / peak)
    diff = to_display(np.abs(glsl["height"] - osl["height"])[box] * 100.0 / peak)
    angle = np.degrees(np.arccos(np.clip((_unit(osl["bump_normal"]) * _unit(glsl["bump_normal"])).sum(-1), -1, 1)))
    angle[~covered] = 0.0
    lit = [to_display(_shaded(b["bump_normal"])[box]) for b in (osl, glsl)]
    tiles = [*heights, diff, *lit, to_display(angle[box][..., None] / 0.5)]
    labels = [f"OSL: height ({note_})", "GLSL: height", "|GLSL - OSL| height, x100 (white: 1 % of the peak)",
              "OSL: bump normal, lit", "GLSL: bump normal, lit", "angle between them (white: 0.5 deg)"]
    path = os.path.join(out, "fig9_face_glsl.png")
    save_image(contact_sheet(tiles, labels, 3, f"ICT face at the surprise (frame 7), UV tile 1001 at {res} px: one "
                             "ruga bake command through OSL and through GLSL (--backend glsl)"), path)
    return path


def _steps(args: argparse.Namespace, out: str, session: Any, wrinkles: Any, scene: str) -> list[tuple[str, Any]]:
    """The demo's figures in order: (what, a function returning the paths it wrote)."""
    k = 2 if args.quick else 1
    frames = [1.0, 4.0, 7.0, 10.0, 13.0, 16.0, 19.0, 22.0, 24.0, 25.0]
    steps: list[tuple[str, Any]] = [
        ("Fig. 1: elbow without / with wrinkles", lambda: [fig1(session, wrinkles, out, 480 // k, 360 // k, 32 // k)]),
        ("tension map over the bend", lambda: [tension_sheet(session, wrinkles, scene, out, 200 // k, 200 // k, frames)]),
        ("bend sequence", lambda: list(bend_sequence(session, wrinkles, scene, out, 320 // k, 240 // k, 16 // k,
                                                     [float(f) for f in range(1, 26, 2)]))),
    ]
    if "ruga_microstructure" in available_shaders():
        def at_full_bend() -> None:
            session.set_points(read_stage(scene, 25))

        steps += [
            ("Fig. 2: layers", lambda: (at_full_bend(), [fig2(session, out, 400 // k, 300 // k, 32 // k)])[1]),
            ("Fig. 4: materials", lambda: [fig4(session, out, 280 // k, 210 // k, 24 // k)]),
            ("preset thumbnails", lambda: preset_thumbnails(session, out, 200 // k, 150 // k, 16 // k)),
            # each of these starts its own Session, which resets Blender's data: run them after the shared one
            ("Fig. 3: composition stages", lambda: [fig3(out, 256 // k)]),
            ("Fig. 3b: the fitted presets beside their exemplars", lambda: [exemplar_sheet(out)]),
            ("the skin fits measured and not shipped", lambda: [fit_candidates_sheet(out)]),
            ("Fig. 8: the microstructure under strain", lambda: [fig8_micro_strain(out, 256 // k)]),
        ]
    steps += [
        ("rho x omega sweep", lambda: [sweep(out, 160 // k)]),
        ("Fig. 6: folds over the shortening", lambda: [fig6_folds(out, 192 // k)]),
        ("phasor folds against Gabor sums", lambda: [folds_phasor(out, 256 // k)]),
        ("folds on a curved compression field", lambda: [folds_curved(out, 512 // k)]),
    ]
    if os.path.exists(FACE):
        steps.append(("Fig. 5: the face", lambda: [fig5_face(out, 320 // k, 320 // k, 8 // k)]))
        steps.append(("the quickstart's close-up", lambda: quickstart_face(out)))
        steps.append(("Fig. 7: authored wrinkle maps", lambda: [fig7_wrinklemaps(out, 320 // k, 8 // k)]))
        missing = ruga_gl_missing()
        if missing is None and not os.path.isfile(os.path.join(library_dir(), "genglsl", "mx_ruga_wrinkles.glsl")):
            missing = "no genglsl library in the build (no C preprocessor: tools/install-gl-deps installs cpp)"
        if missing is None:
            steps.append(("Fig. 9: the face through OSL and GLSL", lambda: [fig9_face_glsl(out, 384 // k)]))
        else:
            _log(f"Fig. 9 skipped: {missing}")
    else:
        _log(f"Fig. 5 skipped: {FACE} is not here")
    return steps


def run(args: argparse.Namespace) -> int:
    t0 = time.time()
    out = os.path.abspath(args.out or os.path.join(build_dir(), "demo"))
    os.makedirs(out, exist_ok=True)
    scene = os.path.join(SCENES_DIR, "elbow.usda")
    wrinkles = ShaderInterface.load("ruga_wrinkles")
    session = Session(threads=args.threads)
    session.load_stage(read_stage(scene, 25))
    written: list[str] = []
    steps = _steps(args, out, session, wrinkles, scene)
    for _, step in track(steps, "demo", "figure", lambda s: s[0]):
        written += step()
    if args.publish:
        for path in written:
            if path.endswith((".png", ".gif")):
                dst = os.path.join(args.publish, os.path.relpath(path, out))
                os.makedirs(os.path.dirname(dst), exist_ok=True)
                shutil.copyfile(path, dst)
    for path in written:
        print(path)
    _log(f"done in {time.time() - t0:.0f} s")
    if not all(os.path.exists(p) for p in written):
        raise RugaError("some demo outputs are missing")
    return 0
