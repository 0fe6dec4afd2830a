# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""``ruga mtlx``: nodedefs from the compiled interfaces, validated by MaterialX; the OSL MaterialX generates
from them compiles; and the genosl function computes what the shader computes (baked side by side)."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from clihelp import INCLUDE, REPO, ruga
from rugakit.contract.wiring import PRIMVAR_INPUTS
from rugakit.contract.realtime import HOST_INPUTS

TOOLS = os.path.join(REPO, "tools")
MX_TYPES = {"float": "float", "int": "integer", "string": "string", "color": "color3", "point": "vector3",
            "vector": "vector3", "normal": "vector3"}


def mtlx(*args: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=TOOLS)
    return subprocess.run([sys.executable, "-m", "rugakit.emit.mtlx", *args], capture_output=True, text=True, env=env)


def _info(name):
    proc = ruga("info", "--json", name)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


@pytest.fixture(scope="module")
def library(tmp_path_factory):
    out = tmp_path_factory.mktemp("mtlx")
    keep = out / "generated"
    proc = mtlx("--out", str(out), "--check", "--keep", str(keep))
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return out, keep, proc.stdout


def test_validates_and_generated_osl_compiles(library):
    out, keep, report = library
    from rugakit.site.paths import available_shaders

    assert f"valid: {out}/ruga/ruga_defs.mtlx" in report
    assert f"valid: {out}/ruga/genosl/ruga_genosl_impl.mtlx" in report
    # layered in that order: the authored maps under the procedural folds under the microstructure
    assert "valid: document instancing ruga_wrinklemaps, ruga_wrinkles, ruga_microstructure" in report
    for s in available_shaders():
        assert f"compiled: genosl shader for node {s} -> mx_{s}.oso" in report
        assert (keep / f"mx_{s}.oso").stat().st_size > 0
    # the last node's shader holds the whole network: wrinkles' outputs feed the microstructure
    code = (keep / "mx_ruga_microstructure.osl").read_text()
    assert "mx_ruga_wrinkles(" in code and "ruga_wrinkles_height" in code
    # the rest pose arrives through MaterialX's standard geompropvalue node, reading the primvar Pref
    assert "mx_geompropvalue_vector(" in code and 'getattribute(geomprop' in code


@pytest.mark.parametrize("name", ["ruga_wrinkles", "ruga_microstructure", "ruga_wrinklemaps"])
def test_genglsl_validates_and_compiles(library, name):
    """Each GLSL shader's genglsl nodegraph validates, and the GLSL MaterialX generates for it compiles and links
    (Mesa's software OpenGL under Xvfb here; skipped, with the reason, where no OpenGL exists)."""
    out, _, report = library
    skipped = [line for line in report.splitlines() if line.startswith("skipped: compiling the genglsl")]
    if skipped:
        pytest.skip(skipped[0])
    assert f"valid: {out}/ruga/genglsl/ruga_genglsl_impl.mtlx" in report
    # each per-vertex primvar input bound through a geompropvalue of its name, read from a vertex stream
    public = ET.parse(out / "ruga" / "ruga_defs.mtlx").getroot().find(f"nodedef[@name='ND_{name}']")
    primvars = [p for p in ("Pref", *PRIMVAR_INPUTS) if public.find(f"input[@name='{p}']") is not None]
    assert "strain_diag" in primvars and ("region" in primvars) == (name == "ruga_wrinkles")
    assert (f"compiled: genglsl shader for node {name} (GLSL 4.00, linked; primvars bound as geomprops: "
            f"{', '.join(primvars)})") in report
    code = (out / "ruga" / "genglsl" / f"mx_{name}.glsl").read_text()
    # self-contained GLSL: the headers expanded, no include, no string
    assert "#include" not in code and '"' not in code and f"void {name}_shade(" in code
    root = ET.parse(out / "ruga" / "genglsl" / "ruga_genglsl_impl.mtlx").getroot()
    graph = root.find(f"nodegraph[@name='NG_{name}_genglsl']")
    assert graph.get("nodedef") == f"ND_{name}" and graph.get("target") == "genglsl"
    # the shading point and normal come from MaterialX's standard nodes, in object space
    for category in ("position", "normal"):
        node = graph.find(category)
        assert node.find("input[@name='space']").get("value") == "object"
    internal = root.find(f"nodedef[@name='ND_{name}_genglsl']")
    names = [e.get("name") for e in public.findall("input")]
    assert [e.get("name") for e in internal.findall("input")] == names + ["position", "normal", "bake_footprint"]
    body = graph.find(f"{name}_genglsl")
    assert {e.get("name"): e.get("interfacename") for e in body.findall("input") if e.get("interfacename")} == \
        {n: n for n in names}


@pytest.mark.parametrize("name", ["ruga_wrinkles", "ruga_microstructure", "ruga_wrinklemaps"])
def test_metal_and_vulkan_generate(library, name):
    """MaterialX's Metal generator (genmsl inherits genglsl) and its Vulkan GLSL generator take each genglsl node
    as it is; the Vulkan GLSL compiles to SPIR-V, both stages, where glslangValidator is installed."""
    _, _, report = library
    skipped = [line for line in report.splitlines() if line.startswith("skipped: Metal and Vulkan")]
    if skipped:
        pytest.skip(skipped[0])
    assert f"generated: Metal (genmsl) shader for node {name} (not compiled: no Metal compiler off macOS)" in report
    vulkan = f"generated: Vulkan GLSL 4.50 shader for node {name} "
    if shutil.which("glslangValidator"):
        assert vulkan + "(compiled to SPIR-V by glslangValidator, after the fix-ups of MaterialX's output)" in report
    else:
        assert vulkan + "(not compiled: no glslangValidator (glslang-tools))" in report


def test_genglsl_network_compiles(library):
    """ruga_wrinklemaps feeding ruga_wrinkles feeding ruga_microstructure through the network's links, as GLSL: one
    program holds the three function files (their shared headers once, by their include guards), and it compiles
    and links."""
    _, _, report = library
    skipped = [line for line in report.splitlines() if line.startswith("skipped: compiling the genglsl")]
    if skipped:
        pytest.skip(skipped[0])
    assert ("compiled: genglsl network ruga_wrinklemaps -> ruga_wrinkles -> ruga_microstructure (GLSL 4.00, linked)"
            in report)


def test_nodedefs_follow_the_compiled_interfaces(library):
    out, _, _ = library
    root = ET.parse(out / "ruga" / "ruga_defs.mtlx").getroot()
    impls = ET.parse(out / "ruga" / "genosl" / "ruga_genosl_impl.mtlx").getroot()
    from rugakit.site.paths import available_shaders

    for s in available_shaders():
        nd = root.find(f"nodedef[@name='ND_{s}']")
        assert nd is not None and nd.get("node") == s and nd.get("doc")
        iface = _info(s)
        ins = [p for p in iface if not p["output"]]
        outs = [p for p in iface if p["output"]]
        # the shader's inputs, then its real-time ones (textures GLSL samples and what OSL asks about the files)
        host = HOST_INPUTS.get(s, {})
        assert [e.get("name") for e in nd.findall("input")] == [p["name"] for p in ins] + list(host)
        assert {e.get("name"): e.get("type") for e in nd.findall("input")[len(ins):]} == \
            {k: kind for k, (kind, _, _) in host.items()}
        assert [e.get("name") for e in nd.findall("output")] == [p["name"] for p in outs]
        for e, p in zip(nd.findall("input"), ins):
            want = {"Pref": "vector3", "st": "vector2"}.get(p["name"], MX_TYPES[p["type"]])
            assert e.get("type") == want, p["name"]
            assert e.get("uiname") == p["metadata"]["label"] and e.get("doc") == p["metadata"]["help"]
            assert e.get("uifolder") == p["metadata"]["page"].replace(".", "/")
            if p["metadata"].get("widget") == "popup":
                assert e.get("enum") == p["metadata"]["options"].replace("|", ",") and e.get("uniform") == "true"
            # MaterialX Specification, Geometric Properties: UV0 is predefined (texcoord, index 0); the rest pose is
            # no standard geomprop, so Pref takes the shader's value default and the user binds a geompropvalue
            if p["name"] == "st":
                assert e.get("defaultgeomprop") == "UV0" and e.get("value") is None
            if p["name"] == "Pref":
                assert e.get("defaultgeomprop") is None
                assert [float(x) for x in e.get("value").split(",")] == pytest.approx(p["default"])
        # nodedef outputs: "defaultinput" (an input of the same type passed through) and/or "default" (a constant)
        inputs = {e.get("name"): e.get("type") for e in nd.findall("input")}
        for e, p in zip(nd.findall("output"), outs):
            if e.get("defaultinput") is not None:
                assert inputs[e.get("defaultinput")] == e.get("type"), p["name"]
            if p["name"] in ("bump_normal", "specular_normal"):  # OSL default N: no constant stands for it
                assert e.get("default") is None
            else:
                want = p["default"] if isinstance(p["default"], list) else [p["default"]]
                assert [float(x) for x in e.get("default").split(",")] == pytest.approx(want), p["name"]
        passed = {e.get("name"): e.get("defaultinput") for e in nd.findall("output") if e.get("defaultinput")}
        assert passed == {"height": "base_height", "height_gradient": "base_gradient", "roughness": "base_roughness"}
        im = impls.find(f"implementation[@nodedef='ND_{s}']")
        assert im.get("target") == "genosl" and im.get("function") == f"mx_{s}"
        assert (out / "ruga" / "genosl" / im.get("file")).is_file()
    # no custom geometric property: every geompropdef a library defines must name a standard one or be blind
    for gp in root.findall("geompropdef"):
        assert gp.get("geomprop") in (None, "position", "normal", "tangent", "bitangent", "texcoord", "geomcolor")


def _osl_literal(t, v):
    if t == "string":
        return json.dumps(v)
    if t in ("color", "point", "vector", "normal"):
        return f"{t}({', '.join(repr(float(x)) for x in v)})"
    return repr(v)


def _probe_source(name, iface, genosl_dir):
    """A shader with the same interface that runs the genosl function mx_<name> instead of the shader body."""
    params, call, copy = [], [], []
    for p in iface:
        n, t = p["name"], p["type"]
        if p["output"]:
            mx_t = {"color": "color", "point": "vector", "normal": "vector", "vector": "vector"}.get(t, t)
            params.append(f"output {t} {n} = 0")
            call.append(f"{n}_mx")
            copy.append((f"    {mx_t} {n}_mx;", f"    {n} = {t}({n}_mx);" if mx_t != t else f"    {n} = {n}_mx;"))
        elif n in ("Pref", "st"):
            params.append(f"point {n} = {'P' if n == 'Pref' else 'point(u, v, 0)'} [[ int lockgeom = 0 ]]")
            call.append("vector(Pref)" if n == "Pref" else "vector2(st[0], st[1])")
        else:
            params.append(f"{t} {n} = {_osl_literal(t, p['default'])}")
            call.append(f"vector({n})" if t in ("point", "normal") else n)
    # the real-time inputs follow the shader's (the genosl function takes and ignores them): empty textures and
    # their defaults, with MaterialX's genosl texture type (its generator declares it in every shader it writes)
    host = HOST_INPUTS.get(name, {})
    last = sum(not p["output"] for p in iface)
    call[last:last] = ['textureresource("", "")' if kind == "filename" else repr(default)
                       for kind, default, _ in host.values()]
    texture_type = "struct textureresource { string filename; string colorspace; };\n" if host else ""
    return (f'#include "vector2.h"\n{texture_type}#include "mx_{name}.osl"\n'
            f"shader probe_mx_{name}(\n    " + ",\n    ".join(params) + ")\n{\n"
            + "\n".join(c[0] for c in copy) + f"\n    mx_{name}({', '.join(call)});\n"
            + "\n".join(c[1] for c in copy) + "\n}\n")


#: non-default inputs, distinct per parameter, so that the wrapper's positional call into <shader>_shade() is
#: checked argument by argument (two same-typed arguments swapped would change these bakes)
NON_DEFAULT = {
    "ruga_wrinkles": {"response_model": "physical", "strain_measure": "euler_almansi", "film_thickness": 0.0003,
                      "stiffness_ratio": 120.0, "region": 0.3, "region_film_thickness": 0.0004,
                      "region_stiffness_ratio": 40.0, "region2": 0.25, "region2_film_thickness": 0.0009,
                      "region2_stiffness_ratio": 80.0, "crest_length": 2.0, "crease": 0.3, "full_compression": 0.3,
                      "stretch_smoothing": 3.0, "bandwidth": 0.8, "impulses": 6, "seed": 3, "filter_width": 1.5,
                      "base_roughness": 0.4, "base_height": 0.0001},
    "ruga_microstructure": {"metric": "manhattan", "jitter": 0.7, "sigma_t": 0.04, "furrow_profile": 0.5,
                            "cell_octaves": 3, "cell_lacunarity": 3.0, "cell_gain": 0.5, "seed": 5,
                            "noise_space": "uv", "uv_scale": 0.2, "distortion": 0.2, "distortion_scale": 1.3,
                            "distortion_octaves": 2, "distortion_lacunarity": 2.5, "distortion_gain": 0.4,
                            "tau_s": 0.3, "eps_l": -0.1, "eps_u": 0.8, "gabor_frequency": 300.0,
                            "gabor_bandwidth": 1.2, "gabor_impulses": 6, "pore_radius": 5e-5, "pore_depth": 4e-5,
                            "micro_amplitude": 6e-5, "wrinkle_amount": 0.4, "wrinkle_flattening": 0.3,
                            "base_roughness": 0.25, "filter_width": 1.5},
}


@pytest.mark.parametrize("shader, outputs", [("ruga_wrinkles", ["height", "tension", "bump_normal", "roughness",
                                                                 "slope_covariance"]),
                                             ("ruga_microstructure", ["height", "cells", "roughness", "bump_normal"])])
@pytest.mark.parametrize("inputs", ["defaults", "non_default"])
def test_genosl_function_matches_the_shader(library, tmp_path, shader, outputs, inputs):
    """Baked on the compressed plane: the genosl function (through a probe shader) equals the .oso, at the
    defaults and at a set of distinct non-default inputs."""
    out, keep, _ = library
    iface = _info(shader)
    src = tmp_path / f"probe_mx_{shader}.osl"
    src.write_text(_probe_source(shader, iface, out / "ruga" / "genosl"))
    oso = tmp_path / f"probe_mx_{shader}.oso"
    proc = ruga("oslc", "-I", INCLUDE, "-I", str(out / "ruga" / "genosl"), "-I", str(keep / "genosl_include"),
                "-o", str(oso), str(src))
    assert proc.returncode == 0, proc.stderr
    from rugakit.render.harness import Session
    from rugakit.contract.interface import ShaderInterface
    from rugakit.io.usdmesh import read_stage

    stage = read_stage(os.path.join(REPO, "scenes", "plane_uniaxial_compress.usda"))
    session = Session(threads=2)
    session.load_stage(stage, subdivision="none")
    got, want = {}, {}
    params = NON_DEFAULT[shader] if inputs == "non_default" else {}
    for label, path, store in (("mx", str(oso), got), ("oso", shader, want)):
        session.set_shader(ShaderInterface.load(path), params)
        for o in outputs:
            store[o] = session.bake(o, 32, 32)
    for o in outputs:
        scale = max(float(np.abs(want[o]).max()), 1e-12)
        assert np.abs(want[o]).max() > 0 or o == "height", o
        assert np.allclose(got[o], want[o], rtol=1e-4, atol=1e-5 * scale), \
            f"{shader}.{o}: max |diff| {np.abs(got[o] - want[o]).max():.3g} (max {scale:.3g})"


def test_missing_genosl_is_reported(tmp_path):
    """Run under bpy's embedded MaterialX (no genosl): --check fails with the one-line explanation."""
    code = ("import sys; sys.path.insert(0, sys.argv[1]); from rugakit.site.bpyenv import ensure_bpy_site; "
            "ensure_bpy_site(); from rugakit.emit import mtlx; sys.exit(mtlx.main(['--out', sys.argv[2], '--check']))")
    proc = subprocess.run([sys.executable, "-c", code, TOOLS, str(tmp_path)], capture_output=True, text=True)
    assert proc.returncode == 1 and "PyPI 'MaterialX' wheel" in proc.stderr, proc.stderr
