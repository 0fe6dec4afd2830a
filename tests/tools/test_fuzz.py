# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""Fuzz both shaders: random parameter sets (extremes, zero, negative, huge, NaN, junk enum strings) on random
degenerate geometry, baked through the harness. Every output pixel must be finite and inside the range its
metadata documents (float min/max), unit vectors unit, and every output value produced.

Each face of the test plane (256 faces) carries its own parameter set, through per-face attributes wired into
the shader's inputs, so one compiled shader covers hundreds of sets; enum strings vary per bake.
``RUGA_FUZZ_VARIANTS`` (string variants per geometry, default 2: defaults, then random/junk) and
``RUGA_FUZZ_SEED`` (default 1) control the run (the junk strings meet five of the geometries, all of them with
``RUGA_FUZZ_ALL=1``); the counts tried are printed (``pytest -s``) and written to
build/tests/fuzz_<shader>.json.
"""

from __future__ import annotations

import json
import math
import os

import numpy as np
import pytest

from clihelp import SCENES
from rugakit.render.harness import Session
from rugakit.contract.interface import ShaderInterface
from rugakit.site.paths import available_shaders, build_dir
from rugakit.io.usdmesh import read_stage

STRING_VARIANTS = int(os.environ.get("RUGA_FUZZ_VARIANTS", "2"))
#: The geometries the random and junk enum strings (variants 1 and up) are crossed with: the undamaged plane and
#: one of each kind of damage (the UVs, non-finite points, the rest pose, an extreme strain). Every geometry
#: gets the per-face hostile numbers with the default strings; RUGA_FUZZ_ALL=1 crosses the strings with all.
JUNK_GEOMETRIES = ("plain", "collapsed_uv", "nan_inf", "missing_pref", "squash_1e-6")
ALL_GEOMETRIES = os.environ.get("RUGA_FUZZ_ALL") == "1"
SEED = int(os.environ.get("RUGA_FUZZ_SEED", "1"))
SHADERS = [s for s in ("ruga_wrinkles", "ruga_microstructure", "ruga_wrinklemaps") if s in available_shaders()]
UNIT_OUTPUTS = ("stretch_dir", "compression_dir", "bump_normal", "aniso_direction", "specular_normal")
RES = 48


def _geometries():
    """(name, StageData) of broken meshes: plane_uniaxial_compress edited."""
    base = read_stage(os.path.join(SCENES, "plane_uniaxial_compress.usda"))
    def variant(name, edit):
        import copy

        st = copy.deepcopy(base)
        md = st.meshes[0]
        edit(md)
        return name, st

    def collapsed_uv(md):
        md.st = md.st.copy()
        md.st[md.st[:, 0] < 0.5] = (0.25, 0.5)

    def flipped_uv(md):
        md.st = md.st.copy()
        md.st[:, 0] = 1 - md.st[:, 0]

    def zero_area(md):
        md.points = md.points.copy()
        n = len(md.points) // 3
        md.points[0:3 * n:3] = md.points[1:3 * n:3]  # every third vertex onto its neighbour

    def coincident(md):
        md.points = md.points.copy()
        md.points[:] = md.points[0]

    def nan_inf(md):
        md.points = md.points.copy()
        md.points[5] = np.nan
        md.points[17] = (np.inf, -np.inf, 0)
        md.rest = md.rest.copy()
        md.rest[40] = np.nan

    def missing_pref(md):
        md.rest = md.points.copy()

    def squash(md):
        md.points = md.rest * [1e-6, 1.0, 1.0]

    def stretch(md):
        md.points = md.rest * [1e6, 1.0, 1.0]

    def flat_rest(md):
        md.rest = md.rest * [1.0, 0.0, 0.0]

    edits = (("collapsed_uv", collapsed_uv), ("flipped_uv", flipped_uv), ("zero_area", zero_area),
             ("coincident", coincident), ("nan_inf", nan_inf), ("missing_pref", missing_pref),
             ("squash_1e-6", squash), ("stretch_1e6", stretch), ("flat_rest", flat_rest))
    return [("plain", base)] + [variant(n, f) for n, f in edits]


def _random_value(rng, p):
    """A hostile value for one parameter of the given oslquery record."""
    t, md = p["type"], p["metadata"]
    lo, hi = md.get("min", -1e6), md.get("max", 1e6)
    slo, shi = md.get("slidermin", lo), md.get("slidermax", hi)
    if t == "string":
        opts = (md.get("options") or "").split("|")
        return str(rng.choice(opts + ["", "bogus", "EUCLIDEAN", "x" * 300]))
    if t == "int":
        return int(rng.choice([int(lo), int(hi), 0, -1, 1, 2**31 - 1, -(2**31) + 1,
                               int(rng.integers(int(max(slo, -1e6)), int(min(shi, 1e6)) + 1))]))
    if t == "float":
        return float(rng.choice([lo, hi, 0.0, -0.0, -1.0, 1e30, -1e30, 1e-30, math.inf, -math.inf, math.nan,
                                 float(rng.uniform(slo, shi)), float(rng.uniform(slo, shi))]))
    if t in ("color", "point", "vector", "normal"):
        kind = rng.integers(4)
        if kind == 0:
            return (0.0, 0.0, 0.0)
        if kind == 1:
            return tuple(float(x) for x in rng.normal(size=3))
        if kind == 2:
            return tuple(float(x) for x in rng.choice([1e30, -1e30, math.nan, math.inf, 0.0], size=3))
        return tuple(float(x) for x in rng.normal(size=3) * 1e-20)
    return None


def _wire_per_face(session, iface, params_spec, rng):
    """Give every face its own hostile parameter set: per-face attributes fz_<name> read by Attribute nodes
    and linked into the shader's inputs, so one compiled shader group covers hundreds of parameter sets."""
    bpy = session.bpy
    nt = session.material.node_tree
    script = session._script
    nsets = 0
    for ob in session.objects:
        me = ob.data
        nf = len(me.polygons)
        nsets += nf
        for p in params_spec:
            name = "fz_" + p["name"]
            vec = p["type"] in ("color", "point", "vector", "normal")
            attr = me.attributes.get(name) or me.attributes.new(name, "FLOAT_VECTOR" if vec else "FLOAT", "FACE")
            default = p["default"]
            vals = []
            for _ in range(nf):
                v = _random_value(rng, p) if rng.random() < 0.5 else default
                vals.append(v)
            arr = np.asarray(vals, dtype=np.float64)
            with np.errstate(over="ignore"):
                arr32 = np.clip(arr, -3e38, 3e38).astype(np.float32)
            arr32[np.isnan(arr)] = np.nan
            attr.data.foreach_set("vector" if vec else "value", arr32.ravel())
    for p in params_spec:
        node = nt.nodes.new("ShaderNodeAttribute")
        node.attribute_type = "GEOMETRY"
        node.attribute_name = "fz_" + p["name"]
        vec = p["type"] in ("color", "point", "vector", "normal")
        nt.links.new(node.outputs["Vector" if vec else "Fac"], script.inputs[p["name"]])
    return nsets


@pytest.mark.parametrize("shader", SHADERS)
def test_fuzz_outputs_finite_and_in_range(shader):
    rng = np.random.default_rng(SEED + SHADERS.index(shader))
    iface = ShaderInterface.load(shader)
    numeric = [p for n, p in iface.inputs.items() if n not in ("Pref", "st") and p["type"] != "string"]
    strings = [p for p in iface.inputs.values() if p["type"] == "string"]
    outputs = list(iface.outputs)
    session = Session()
    tried, pixels, bad = 0, 0, []
    geometries = _geometries()
    assert set(JUNK_GEOMETRIES) <= {name for name, _ in geometries}, "JUNK_GEOMETRIES names a geometry not built"
    for gname, stage in geometries:
        session.load_stage(stage, "none")
        session.set_shader(iface, {})
        cov = session.bake("coverage", RES, RES)[..., 0] > 0
        reference = session.bake("height", RES, RES) if gname == "plain" else None
        for variant in range(STRING_VARIANTS if ALL_GEOMETRIES or gname in JUNK_GEOMETRIES else 1):
            # the enum strings: valid values (random) or junk, shared by the bake
            sparams = {p["name"]: _random_value(rng, p) for p in strings} if variant else {}
            session.set_shader(iface, sparams)
            tried += _wire_per_face(session, iface, numeric, rng)
            imgs = session.bake_outputs(outputs, RES, RES)  # float outputs three to a bake
            for out in outputs:
                img = imgs[out]
                if reference is not None and out == "height" and variant == 0:
                    # the per-face wiring must reach the shader: hostile parameters change the height
                    assert not np.array_equal(img, reference), "per-face parameters did not reach the shader"
                vals = img[cov]
                pixels += vals.size
                md = iface.outputs[out]["metadata"]
                problem = None
                if vals.size == 0:  # nothing rasterised (e.g. every vertex coincident): nothing to check
                    continue
                if not np.isfinite(vals).all():
                    problem = f"{np.count_nonzero(~np.isfinite(vals))} non-finite values"
                elif "min" in md and vals.min() < md["min"] - 1e-6:
                    problem = f"below min {md['min']} ({vals.min()})"
                elif "max" in md and vals.max() > md["max"] + 1e-6:
                    problem = f"above max {md['max']} ({vals.max()})"
                elif out in UNIT_OUTPUTS and np.abs(np.linalg.norm(vals.reshape(-1, 3), axis=1) - 1).max() > 1e-3:
                    problem = "not unit length"
                if problem:
                    bad.append({"geometry": gname, "output": out, "problem": problem, "strings": sparams})
    summary = {"shader": shader, "parameter_sets": tried, "geometries": len(geometries),
               "values_checked": int(pixels), "failures": len(bad), "seed": SEED}
    print(f"\nfuzz {shader}: {tried} parameter sets (one per face) on {summary['geometries']} geometries, "
          f"{pixels} values checked, {len(bad)} failures")
    out_dir = os.path.join(build_dir(), "tests")
    os.makedirs(out_dir, exist_ok=True)
    path = os.path.join(out_dir, f"fuzz_{shader}.json")
    with open(path, "w") as fh:
        json.dump(dict(summary, failures_detail=bad[:50]), fh, indent=1)
    assert not bad, f"{len(bad)} failing bakes, first: {json.dumps(bad[0])} (all in {path})"
