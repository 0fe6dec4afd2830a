# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""``ruga bake --backend glsl`` against the OSL bakes: on the shipped planes and the elbow, at a working resolution
and at a low one (the filtered regime: each pixel spans several folds' worth of footprint), the GLSL pattern is the
OSL pattern. Per output, over the pixels both backends cover:

- height: rms difference within 1 % of the OSL height's standard deviation;
- wrinkle_amount (dimensionless): rms difference within 1 % of the OSL wrinkle_amount's rms;
- compression_dir: within 1 degree wherever the OSL compression exceeds 2 %;
- bump_normal: within 0.5 degree, off the charts' edge pixels (whose 3x3 neighbourhood both cover: a
  rasteriser and Blender's bake may give an edge pixel to different triangles). With the phasor folds a few
  pixels (at most 1 in 1000) may differ by up to 2 degrees: near the phasor's singularities, where the kernels'
  complex sum vanishes, its phase and so the crease's slope turn on rounding (the Gabor option, which has none,
  stays within 0.5 degree everywhere: the elbow is baked with it too);
- the covered pixels agree but for a few on the charts' edges.

ruga_microstructure likewise, on the planes at rest, compressed and stretched and the elbow, high and low
(filtered: the finer octaves and the contrast noise fade to their means), with the defaults and with the options
that take other code (the domain distortion's 3D and 2D vector noise, the uv space, other metrics, U furrows,
every octave's full cells, pores at the junctions, the difference measure): height and cells within 1 % of the
OSL output's standard deviation (rms), roughness likewise (each compared with its rms where the OSL output is
uniform: fully filtered, the height and cells are their means), bump_normal within 0.5 degree off the charts'
edges.

And the public node's genglsl nodegraph, rendered through a camera as a real-time viewer would (screen
derivatives), gives the compressed plane the OSL bake's strain. Every reference is an OSL bake of the same
command; nothing here is a stored GLSL output. Skipped, saying why,
where no OpenGL can be had (tools/install-gl-deps installs Xvfb and Mesa).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from clihelp import REPO, SCENES, compile_probe, painted_layer, ruga
from rugakit.io.exr import read_exr
from rugakit.io.usdmesh import read_stage
from rugakit.render.glslbake import corner_arrays, library_dir
from rugakit.render.harness import Session
from rugakit.site.display import ruga_gl_missing

GL_MISSING = ruga_gl_missing()
if GL_MISSING is None and not os.path.isfile(os.path.join(library_dir(), "genglsl", "mx_ruga_wrinkles.glsl")):
    GL_MISSING = "no genglsl library in the build (no C preprocessor: tools/install-gl-deps installs cpp)"
pytestmark = pytest.mark.skipif(GL_MISSING is not None, reason=f"no GLSL path here: {GL_MISSING}")
OUTPUTS = ("height", "wrinkle_amount", "compression", "compression_dir", "bump_normal")
#: (scene, resolution, extra arguments): the planes at a working resolution, the uniaxial plane and the elbow
#: also low (the filtered regime), the elbow bent 120 degrees at frame 24 (Catmull-Clark, 2 levels)
CASES = [
    ("plane_uniaxial_compress", 128, ()),
    ("plane_uniaxial_compress", 32, ()),
    ("plane_biaxial", 64, ()),
    ("plane_pure_shear", 64, ()),
    ("plane_simple_shear", 64, ()),
    ("plane_nonconformal", 64, ()),
    ("elbow", 160, ("--frame", "24")),
    ("elbow", 64, ("--frame", "24")),
    ("elbow", 160, ("--frame", "24", "--param", "fold_noise=gabor")),
    # the micro-movement (OSL's perlin noise, ported to GLSL), and non-default inputs of every kind
    ("plane_uniaxial_compress", 64, ("--param", "micro_movement=0.5", "--param", "frame_time=1.37",
                                     "--param", "micro_speed=2")),
    ("plane_nonconformal", 64, ("--param", "response_model=artist", "--param", "rho=0.0005", "--param", "omega=300",
                                "--param", "seed=3", "--param", "impulses=6", "--param", "crest_length=2",
                                "--param", "strain_measure=euler_almansi", "--param", "strain_model=paper",
                                "--param", "filter_width=1.5", "--param", "crease=0.3")),
]


#: ruga_microstructure's outputs compared, and its cases (scene, resolution, extra arguments): the elbow at frame 25
MICRO_OUTPUTS = ("height", "roughness", "cells", "bump_normal")
_ELBOW = ("--frame", "25")
_DISTORTED = ("--param", "distortion=0.5", "--param", "distortion_octaves=3")
MICRO_CASES = [
    ("plane_rest", 96, ()),
    ("plane_uniaxial_compress", 96, ()),
    ("plane_uniaxial_stretch", 96, ()),
    ("elbow", 96, _ELBOW),
    ("plane_uniaxial_compress", 12, ()),
    ("elbow", 12, _ELBOW),
    ("plane_uniaxial_compress", 64, _DISTORTED),
    ("elbow", 12, _ELBOW + _DISTORTED),
    ("elbow", 64, _ELBOW + ("--param", "distortion=0.3", "--param", "noise_space=uv", "--param", "metric=manhattan",
                            "--param", "furrow_shape=U")),
    ("elbow", 64, _ELBOW + ("--param", "fine_furrows=cells", "--param", "pore_placement=junctions",
                            "--param", "cell_octaves=3", "--param", "furrow_measure=difference",
                            "--param", "distortion=0.4")),
]


def _bake(tmp_path, backend: str, scene: str, res: int, extra: tuple[str, ...], shader: str = "ruga_wrinkles",
          outputs: tuple[str, ...] = OUTPUTS) -> dict[str, np.ndarray]:
    outs = []
    for o in outputs:
        outs += ["-o", f"{o}={tmp_path}/{backend}_{o}.exr"]
    proc = ruga("bake", "--backend", backend, "--shader", shader, scene, "--res", str(res), str(res),
                *extra, *outs)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return {o: read_exr(f"{tmp_path}/{backend}_{o}.exr").astype(np.float64) for o in outputs}


def _angle(a: np.ndarray, b: np.ndarray, signless: bool = False) -> np.ndarray:
    na = a / np.maximum(np.linalg.norm(a, axis=-1, keepdims=True), 1e-30)
    nb = b / np.maximum(np.linalg.norm(b, axis=-1, keepdims=True), 1e-30)
    dot = (na * nb).sum(-1)
    return np.degrees(np.arccos(np.clip(np.abs(dot) if signless else dot, -1.0, 1.0)))


def _interior(mask: np.ndarray) -> np.ndarray:
    """Pixels whose 3x3 neighbourhood lies in ``mask``."""
    m = np.pad(mask, 1)
    h, w = mask.shape
    return np.all([m[1 + dy:1 + dy + h, 1 + dx:1 + dx + w] for dy in (-1, 0, 1) for dx in (-1, 0, 1)], axis=0)


def _covered(osl: dict[str, np.ndarray], glsl: dict[str, np.ndarray], res: int) -> np.ndarray:
    """The pixels both backends cover (checked to be most of the image and the same but for a few edge pixels)."""
    cov_osl = np.abs(osl["bump_normal"]).sum(-1) > 0
    cov_glsl = np.abs(glsl["bump_normal"]).sum(-1) > 0
    both = cov_osl & cov_glsl
    assert both.sum() > 0.2 * res * res
    assert (cov_osl ^ cov_glsl).sum() <= max(4, 0.002 * cov_osl.sum()), "covered pixels differ beyond the edges"
    return both


def _check_spread(name: str, osl: np.ndarray, glsl: np.ndarray, both: np.ndarray, uniform_ok: bool = False) -> None:
    """An output's rms difference within 1 % of the OSL output's standard deviation (of its rms where the OSL
    output is uniform, its sd below 1e-5 of its rms: float rounding, and ``uniform_ok``)."""
    ref, got = osl[..., 0][both], glsl[..., 0][both]
    sd = ref.std()
    scale = sd if sd > 1e-5 * np.sqrt(np.mean(ref ** 2)) or not uniform_ok else np.sqrt(np.mean(ref ** 2))
    assert scale > 0, f"the OSL {name} is uniform: nothing is compared"
    rms = np.sqrt(np.mean((got - ref) ** 2))
    assert rms <= 0.01 * scale, f"{name}: rms {rms:.3g} = {100 * rms / scale:.3f} % of the OSL spread {scale:.3g}"


def _check_wrinkles(osl: dict[str, np.ndarray], glsl: dict[str, np.ndarray], res: int, gabor: bool,
                    strain_tolerance: float = 0.0) -> None:
    """The rules of the module doc for ruga_wrinkles' outputs. With ``strain_tolerance``, the pixels where the
    backends' strain differs (the compression by more than it, or its direction by more than 1 degree where it
    exceeds 2 %), at most 1 % of them, are left out (test_glsl_bake_binds_primvars says why the face needs it)."""
    both = _covered(osl, glsl, res)
    if strain_tolerance:
        turned = (osl["compression"][..., 0] > 0.02) & \
            (_angle(osl["compression_dir"], glsl["compression_dir"], signless=True) > 1.0)
        apart = both & ((np.abs(osl["compression"] - glsl["compression"])[..., 0] > strain_tolerance) | turned)
        assert apart.sum() <= 0.01 * both.sum(), f"the strain differs at {apart.sum()} of {both.sum()} pixels"
        both &= ~apart
    _check_spread("height", osl["height"], glsl["height"], both)

    w_osl, w_glsl = osl["wrinkle_amount"][..., 0], glsl["wrinkle_amount"][..., 0]
    scale = np.sqrt(np.mean(w_osl[both] ** 2))
    rms = np.sqrt(np.mean((w_glsl - w_osl)[both] ** 2))
    assert rms <= 0.01 * scale, f"wrinkle_amount: rms {rms:.3g}, {100 * rms / scale:.3f} % of its rms {scale:.3g}"

    compressed = both & (osl["compression"][..., 0] > 0.02)
    assert compressed.any()
    ang = _angle(osl["compression_dir"], glsl["compression_dir"], signless=True)[compressed]
    assert ang.max() <= 1.0, f"compression_dir: {ang.max():.3f} degrees apart"

    inner = _interior(both)
    ang = _angle(osl["bump_normal"], glsl["bump_normal"])[inner]
    report = f"bump_normal: {ang.max():.3f} degrees apart, {100 * np.mean(ang > 0.5):.3f} % of pixels beyond 0.5"
    if gabor:
        assert ang.max() <= 0.5, report
    else:
        assert np.mean(ang > 0.5) <= 0.001 and ang.max() <= 2.0, report


@pytest.mark.parametrize("scene, res, extra", CASES, ids=[f"{s}-{r}" + ("-params" if e[2:] else "")
                                                           for s, r, e in CASES])
def test_glsl_bake_matches_osl(tmp_path, scene, res, extra):
    osl = _bake(tmp_path, "osl", scene, res, extra)
    glsl = _bake(tmp_path, "glsl", scene, res, extra)
    _check_wrinkles(osl, glsl, res, "fold_noise=gabor" in extra)


def _painted_plane(tmp_path) -> str:
    """plane_uniaxial_compress with two painted masks as vertex primvars over it: ``region`` a ramp across x (0 to 1)
    and ``region2`` a band along y (0.8 at its middle), so the three materials (the forehead's, region's periorbital
    and region2's cheek skin under the physical response) blend across the plane."""
    return painted_layer(os.path.join(SCENES, "plane_uniaxial_compress.usda"),
                         lambda unit: {"region": unit[:, 0],
                                       "region2": 0.8 * np.exp(-((unit[:, 1] - 0.5) / 0.2) ** 2)},
                         tmp_path / "painted_plane.usda")


def _strain_scene(tmp_path, scene: str) -> str:
    """``ruga strain`` over a shipped scene: its per-vertex strain primvars (and curvature) as a layer."""
    layer = str(tmp_path / f"{scene}_strain.usda")
    proc = ruga("strain", os.path.join(SCENES, f"{scene}.usda"), "-o", layer)
    assert proc.returncode == 0, proc.stderr
    return layer


#: bakes that bind per-vertex primvars: (what, resolution, extra arguments, the arguments of the OSL bake without
#: them): the painted plane (region masks: skin_forehead, with the regions' own defaults, the periorbital and cheek
#: skins), and ruga strain's output on the curved field (its curvature bends the crests) and on the elbow
PRIMVAR_CASES = [
    ("masks", 96, ("--preset", "skin_forehead"), "plain"),
    ("strain:bend_rings", 128, (), "derivatives"),
    ("strain:elbow", 96, ("--frame", "24"), "derivatives"),
    # the ICT face at the surprise, its painted eye corners and cheeks bound (scenes/face.usda, Catmull-Clark):
    # its UV charts leave a tenth of the tile uncovered, so the covered pixels are compared too
    ("face", 128, ("--frame", "7", "--preset", "skin_forehead"), ""),
]


@pytest.mark.parametrize("what, res, extra, without", PRIMVAR_CASES, ids=[c[0] for c in PRIMVAR_CASES])
def test_glsl_bake_binds_primvars(tmp_path, what, res, extra, without):
    """The per-vertex primvars the OSL backend binds (region masks, per-vertex strain) reach the GLSL bake, under
    the same rules; the OSL bake without them (the plane unpainted, or the strain from derivatives) differs from
    the one with them by far more than the rules allow, so the GLSL bake matches only if it reads them (the face
    has no such twin: the painted plane shows the masks count).

    The face's strain comes from the derivatives, constant per triangle, and at about 0.6 % of its pixels (at
    128 px) the two backends' compressions differ by more than 1e-4 (up to 0.02), or its direction by more than
    a degree: pixel centres that the rasteriser and Blender's bake give to neighbouring triangles, or sliver
    triangles' ill-conditioned Jacobians (data/ict_face/README.md: stretches of 0.007x-31x at the lip and eyelid
    rims); such a pixel's height may differ by an sd. Those pixels (at most 1 %) are left out there, the others
    are held to the rules (measured: height 0.06 % of the sd, bump normals within 0.3 degree)."""
    scene = (_painted_plane(tmp_path) if what == "masks" else
             _strain_scene(tmp_path, what.split(":")[1]) if what.startswith("strain:") else what)
    osl = _bake(tmp_path, "osl", scene, res, extra)
    glsl = _bake(tmp_path, "glsl", scene, res, extra)
    _check_wrinkles(osl, glsl, res, False, 0.0 if without else 1e-4)
    if not without:
        return
    plain = os.path.join(SCENES, "plane_uniaxial_compress.usda") if without == "plain" else scene
    (tmp_path / "without").mkdir()
    ref = _bake(tmp_path / "without", "osl", plain, res,
                extra + (("--param", "strain_source=derivatives") if without == "derivatives" else ()))
    both = _covered(osl, ref, res)
    rms = np.sqrt(np.mean((ref["height"] - osl["height"])[..., 0][both] ** 2))
    assert rms > 0.05 * osl["height"][..., 0][both].std(), f"the primvars change the OSL height by {rms:.3g} only"


@pytest.mark.parametrize("scene, res, extra", MICRO_CASES,
                         ids=[f"{s}-{r}" + (f"-params{i}" if e[2:] else "") for i, (s, r, e) in enumerate(MICRO_CASES)])
def test_glsl_microstructure_matches_osl(tmp_path, scene, res, extra):
    osl = _bake(tmp_path, "osl", scene, res, extra, "ruga_microstructure", MICRO_OUTPUTS)
    glsl = _bake(tmp_path, "glsl", scene, res, extra, "ruga_microstructure", MICRO_OUTPUTS)
    both = _covered(osl, glsl, res)
    assert max(osl[o][..., 0][both].std() for o in ("height", "roughness")) > 0, "the OSL bake is uniform"
    for o in ("height", "cells", "roughness"):  # fully filtered (low resolution), height and cells are uniform
        _check_spread(o, osl[o], glsl[o], both, uniform_ok=True)
    ang = _angle(osl["bump_normal"], glsl["bump_normal"])[_interior(both)]
    assert ang.max() <= 0.5, f"bump_normal: {ang.max():.3f} degrees apart"


def test_glsl_backend_refuses_what_it_does_not_do(tmp_path):
    (tmp_path / "probe").mkdir()
    probe = compile_probe(tmp_path / "probe")  # a shader of no genglsl implementation
    out = tmp_path / "out"
    out.mkdir()
    proc = ruga("bake", "--backend", "glsl", "--shader", probe, "plane_uniaxial_compress", "-o", f"height={out}/h.exr")
    assert proc.returncode != 0 and "no genglsl implementation" in proc.stderr
    proc = ruga("bake", "--backend", "glsl", "--shader", "ruga_microstructure", "plane_uniaxial_compress",
                "--no-param-check", "--param", f"height_map={tmp_path}/none.exr", "-o", f"height={out}/h.exr")
    assert proc.returncode != 0 and "no such file" in proc.stderr  # the baked height is bound: its file must exist
    proc = ruga("bake", "--backend", "glsl", "--shader", "ruga_wrinkles", "plane_uniaxial_compress",
                "--udim", "auto", "-o", f"height={out}/h_<UDIM>.exr")
    assert proc.returncode != 0 and "--udim is not supported" in proc.stderr
    assert not list(out.iterdir()) and sorted(p.name for p in tmp_path.iterdir()) == ["out", "probe"], \
        "a refused bake left files behind"


def test_realtime_node_through_a_camera(tmp_path):
    """The public node's genglsl nodegraph in a camera render (screen derivatives, MaterialX's position and normal
    nodes): the compressed plane's strain is the OSL bake's, and it folds."""
    session = Session(threads=1)
    session.load_stage(read_stage(os.path.join(REPO, "scenes", "plane_uniaxial_compress.usda")))
    np.savez(tmp_path / "mesh.npz", **corner_arrays(session))
    env = dict(os.environ, PYTHONPATH=os.path.join(REPO, "tools"))
    proc = subprocess.run([sys.executable, os.path.join(REPO, "tests", "tools", "data", "glsl_camera_probe.py"),
                           library_dir(), str(tmp_path / "mesh.npz"), str(tmp_path / "out.json")],
                          capture_output=True, text=True, env=env, timeout=300)
    assert proc.returncode == 0, proc.stderr
    got = {k: np.asarray(v) for k, v in json.loads((tmp_path / "out.json").read_text()).items()}
    assert len(got["compression"]) > 1000  # the plane fills most of the view
    osl = _bake(tmp_path, "osl", "plane_uniaxial_compress", 32, ())
    want = float(np.median(osl["compression"][..., 0]))
    assert np.abs(got["compression"] - want).max() <= 1e-4 * max(want, 1.0), (want, got["compression"].min(),
                                                                               got["compression"].max())
    assert got["height"].std() > 0.5 * osl["height"][..., 0].std()
