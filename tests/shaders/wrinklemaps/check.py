# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""ruga_wrinklemaps' weights against a NumPy reference of the directional stretch on the affine planes.

A map at UV angle theta answers to the rest direction r = J (cos theta, sin theta), J the plane's rest Jacobian
of the UV map (diag(width, height): st spans the plane); its stretch is lambda = |F r| / |r| with the plane's
deformation gradient F (rugakit.author.scenes.PLANE_MAPS, the generator's own F: the shader sees only the mesh), its
compression eps = 1/lambda - 1, and its weight t = clamp((eps - onset)/(full - onset)), 3t^2 - 2t^3 (smooth)
or t (linear), raised to gamma.
"""

from __future__ import annotations

import math
import os
import subprocess
import tomllib

import numpy as np

from rugakit.io.exr import read_exr, write_exr
from rugakit.reference.motions import PLANE_MAPS, PLANE_SIDE, _rot2

HERE = os.path.dirname(os.path.abspath(__file__))
TOL = 1e-3
F45 = _rot2(45.0) @ np.diag([0.7, 1.0]) @ _rot2(-45.0)  # plane_compress_45.usda
J = {"plane_nonconformal": np.diag([PLANE_SIDE, 0.5 * PLANE_SIDE])}  # the others: a square plane, st conformal


def _spec():
    with open(os.path.join(HERE, "test.toml"), "rb") as fh:
        return tomllib.load(fh)


def _F(scene: str) -> np.ndarray:
    return F45 if scene.startswith("plane_compress_45") else PLANE_MAPS[scene][0][:2, :2]


def weight_ref(scene: str, angle: float, onset: float, full: float, curve: str = "smooth", gamma: float = 1.0):
    j = J.get(scene, np.diag([PLANE_SIDE, PLANE_SIDE]))
    r = j @ [math.cos(math.radians(angle)), math.sin(math.radians(angle))]
    lam = np.linalg.norm(_F(scene) @ r) / np.linalg.norm(r)
    eps = 1.0 / lam - 1.0
    t = min(max((eps - onset) / max(full - onset, 1e-6), 0.0), 1.0)
    if t <= 0.0:
        return 0.0
    if curve == "smooth":
        t = t * t * (3 - 2 * t)
    return t ** gamma


def _covered(ctx, name, out):
    cov = ctx.images[f"{name}.coverage"][..., 0] > 0
    return ctx.images[f"{name}.{out}"][..., 0][cov].astype(np.float64)


def _map(params, i):
    g = lambda k, d: params.get(f"map{i}_{k}", d)  # noqa: E731
    return g("angle", [90, 0, 90, 0][i - 1]), g("onset", 0.02), g("full", 0.2), g("curve", "smooth"), g("gamma", 1)


def check_weights_follow_the_directional_compression(ctx):
    entry = _spec()["bake"][0]
    for case in entry["each"]:
        scene = case["scene"][:-5] if case["scene"].endswith(".usda") else case["scene"]
        for i in range(1, 5):
            ref = weight_ref(scene, *_map(entry["params"], i))
            got = _covered(ctx, case["case"], f"weight{i}")
            assert np.abs(got - ref).max() < TOL, (case["case"], i, got.min(), got.max(), ref)


def check_rest_and_across_the_direction_is_zero(ctx):
    for i in range(1, 5):
        assert _covered(ctx, "rest", f"weight{i}").max() == 0.0  # exactly: rest gives exactly the base
    assert _covered(ctx, "rest", "height").max() == 0.0
    assert _covered(ctx, "compress_x", "weight1").max() == 0.0  # a y map under x compression
    assert _covered(ctx, "biaxial", "weight2").max() == 0.0     # an x map under y compression (x stretched)
    assert _covered(ctx, "biaxial", "weight1").min() > 0.5


def check_full_weight_at_full_strain(ctx):
    assert _covered(ctx, "at_full", "weight2").min() > 1.0 - TOL


def check_equal_under_compression_at_45_degrees(ctx):
    w1, w2 = _covered(ctx, "compress_45", "weight1"), _covered(ctx, "compress_45", "weight2")
    ref = weight_ref("plane_compress_45", 0.0, 0.02, 0.3)
    assert ref > 0.1 and np.abs(w2 - weight_ref("plane_compress_45", 0.0, 0.1, 0.6)).max() < TOL
    # the same response parameters for both: bake once more with map1 and map2 alike
    ctx.bake("alike_45", "plane_compress_45.usda", ["weight1", "weight2", "coverage"], [8],
             {"map1_angle": 90, "map2_angle": 0, "map1_onset": 0.02, "map2_onset": 0.02, "map1_full": 0.3,
              "map2_full": 0.3})
    a, b = _covered(ctx, "alike_45", "weight1"), _covered(ctx, "alike_45", "weight2")
    assert np.abs(a - b).max() < 1e-5 and np.abs(a - ref).max() < TOL, (a.mean(), b.mean(), ref)


def check_rig_weights_and_region(ctx):
    strain = weight_ref("plane_uniaxial_compress", 0.0, 0.1, 0.6)
    assert np.abs(_covered(ctx, "multiply", "weight2") - 0.5 * strain).max() < TOL
    assert np.abs(_covered(ctx, "external", "weight2") - 0.5).max() < TOL
    assert np.abs(_covered(ctx, "external", "weight1") - 0.25).max() < TOL  # the rig's value, any compression
    assert _covered(ctx, "multiply", "weight1").max() == 0.0                # strain 0 gates it
    assert np.abs(_covered(ctx, "multiply", "weight3") - 0.5 * strain).max() < TOL  # region 0.5, external 1


def _height_map(ctx, name: str, amp: float, waves: int) -> str:
    """A bump-slopes texture (tools/ruga b2r) of h = amp sin(2 pi waves s): its moments give height and slope."""
    n = 256
    s = (np.arange(n) + 0.5) / n
    h = np.repeat((amp * np.sin(2 * np.pi * waves * s))[None, :], n, axis=0)[..., None].astype(np.float32)
    exr = os.path.join(ctx.out_dir, f"{name}.exr")
    write_exr(exr, h)
    tx = os.path.join(ctx.out_dir, f"{name}.tx")
    proc = subprocess.run([ctx.ruga, "b2r", exr, "-o", tx], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    return tx


def check_a_height_map_adds_its_weighted_height(ctx):
    """On the x-compressed plane (weight w of map 2 from the reference), height = base + w scale h(s), its
    gradient w scale dh/ds; at rest the same map adds nothing (weight 0): exactly the base."""
    amp, waves, scale, base = 0.001, 2, 0.5, 0.0002
    tx = _height_map(ctx, "sine", amp, waves)
    params = {"map2": tx, "map2_angle": 0, "map2_onset": 0.1, "map2_full": 0.6, "map2_scale": scale,
              "base_height": base}
    for name, scene in (("map_x", "plane_uniaxial_compress"), ("map_rest", "plane_rest")):
        ctx.bake(name, scene, ["height", "height_gradient", "weight2", "coverage"], [64], params)
    w = weight_ref("plane_uniaxial_compress", 0.0, 0.1, 0.6)
    s = (np.arange(64) + 0.5) / 64
    cov = ctx.images["map_x.coverage"][..., 0] > 0
    href = base + w * scale * amp * np.sin(2 * np.pi * waves * s)[None, :].repeat(64, 0)
    gref = w * scale * amp * 2 * np.pi * waves * np.cos(2 * np.pi * waves * s)[None, :].repeat(64, 0)
    hgot, ggot = ctx.images["map_x.height"][..., 0], ctx.images["map_x.height_gradient"][..., 0]
    peak = w * scale * amp
    assert np.abs(hgot - href)[cov].max() < 0.02 * peak, np.abs(hgot - href)[cov].max() / peak
    # the slope away from the map's border columns, whose one-sided differences are the map's own (maketx)
    inner = cov.copy()
    inner[:, [0, -1]] = False
    assert np.abs(ggot - gref)[inner].max() < 0.03 * peak * 2 * np.pi * waves
    rest = ctx.images["map_rest.height"][..., 0][ctx.images["map_rest.coverage"][..., 0] > 0]
    assert np.all(rest == np.float32(base))


def check_a_missing_map_adds_nothing(ctx):
    """A map that cannot be read is, to the shader (past the CLI's own refusal), a warning and no height; the
    weight is still computed."""
    ctx.bake("missing", "plane_uniaxial_compress", ["height", "weight2", "coverage"], [8],
             {"map2": "/no/such/map.tx", "map2_angle": 0}, args=["--no-param-check"])
    assert _covered(ctx, "missing", "height").max() == 0.0 and _covered(ctx, "missing", "weight2").min() > 0.99


def check_the_maps_unresolved_slopes_reach_the_stack(ctx):
    """In the stack maps -> wrinkles -> microstructure, the maps' slope covariance enters ruga_wrinkles as
    base_slope_covariance and leaves in its slope_covariance (at rest, where the folds add none), widening its
    roughness (bump-to-roughness) over the base roughness."""
    cov = (1e-3, 2e-4, 5e-4)
    ctx.bake("stack", "plane_rest", ["slope_covariance", "roughness", "coverage"], [8],
             {"base_slope_covariance": list(cov)}, shader="ruga_wrinkles")
    ctx.bake("stack0", "plane_rest", ["roughness", "coverage"], [8], {}, shader="ruga_wrinkles")
    covered = ctx.images["stack.coverage"][..., 0] > 0
    got = ctx.images["stack.slope_covariance"][covered].astype(np.float64)
    assert np.abs(got - cov).max() < 1e-9, got[:2]
    assert (ctx.images["stack.roughness"][..., 0][covered] > ctx.images["stack0.roughness"][..., 0][covered] + 1e-4).all()


def check_per_vertex_strain_drives_the_weights(ctx):
    """The per-vertex strain of `ruga strain` (strain_source vertex) gives the same weights as the derivatives
    on the x-compressed plane, and the binding says which was used."""
    layer = os.path.join(ctx.out_dir, "compress_strain.usda")
    proc = subprocess.run([ctx.ruga, "strain", os.path.join(ctx.repo, "scenes", "plane_uniaxial_compress.usda"),
                           "-o", layer], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    params = {"strain_source": "vertex", "map2_angle": 0, "map2_onset": 0.1, "map2_full": 0.6, "map1_angle": 90}
    ctx.bake("vertex", layer, ["weight1", "weight2", "strain_binding", "coverage"], [8], params)
    ref = weight_ref("plane_uniaxial_compress", 0.0, 0.1, 0.6)
    assert _covered(ctx, "vertex", "strain_binding").min() == 1.0
    assert np.abs(_covered(ctx, "vertex", "weight2") - ref).max() < TOL
    assert _covered(ctx, "vertex", "weight1").max() == 0.0


def _constant_map(path: str, value: float) -> None:
    write_exr(path, np.full((16, 16, 1), value, np.float32))


def check_udim_tiles_are_resolved_from_st(ctx):
    """A map named with <UDIM> is read from st's tile (Mari: 1001 + u + 10 v): on the ICT face, whose head and
    neck lie in tile 1002, a bake of each tile reads that tile's file (constant heights 1 and 2, scaled)."""
    name = os.path.join(ctx.out_dir, "const.<UDIM>.exr")
    _constant_map(name.replace("<UDIM>", "1001"), 1.0)
    _constant_map(name.replace("<UDIM>", "1002"), 2.0)
    out = os.path.join(ctx.out_dir, "udim_height.<UDIM>.exr")
    cov = os.path.join(ctx.out_dir, "udim_cov.<UDIM>.exr")
    proc = subprocess.run([ctx.ruga, "bake", "face", "--shader", "ruga_wrinklemaps", "--frame", "7", "--res", "16",
                           "--udim", "1001,1002", "--param", "weight_mode=external", "--param", f"map2={name}",
                           "--param", "map2_scale=0.001", "-o", f"height={out}", "-o", f"coverage={cov}"],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    for tile, value in (("1001", 1e-3), ("1002", 2e-3)):
        h = read_exr(out.replace("<UDIM>", tile))[..., 0]
        covered = read_exr(cov.replace("<UDIM>", tile))[..., 0] > 0
        assert covered.sum() > 10 and np.abs(h[covered] - value).max() < 1e-6, (tile, h[covered].min(), h[covered].max())


def check_a_normal_map_gives_its_slope(ctx):
    """A tangent-space normal map of constant n = (0.6, 0, 0.8) (x along +s) is the slope -n_x/n_z per unit of rest
    length: per UV unit, times the plane's 0.1 m per unit of s, times the weight and the strength."""
    path = os.path.join(ctx.out_dir, "tilt.exr")
    write_exr(path, np.tile(np.array([0.8, 0.5, 0.9], np.float32), (16, 16, 1)))  # (n + 1) / 2
    strength = 0.5
    ctx.bake("normal", "plane_uniaxial_compress", ["height", "height_gradient", "coverage"], [8],
             {"map2": path, "map2_type": "normal", "map2_scale": strength, "map2_angle": 0, "map2_onset": 0.1,
              "map2_full": 0.6})
    w = weight_ref("plane_uniaxial_compress", 0.0, 0.1, 0.6)
    covered = ctx.images["normal.coverage"][..., 0] > 0
    g = ctx.images["normal.height_gradient"][covered].astype(np.float64)
    assert np.abs(g[:, 0] - w * strength * (-0.6 / 0.8) * PLANE_SIDE).max() < 1e-5, g[:2]
    assert np.abs(g[:, 1]).max() < 1e-6 and _covered(ctx, "normal", "height").max() == 0.0
