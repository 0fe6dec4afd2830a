# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""``ruga usdshade``: scenes/materials are current, pass usdchecker's rules with the Ruga definitions
registered, and the checker does catch a mistyped input or an unknown node."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys

from clihelp import REPO

TOOLS = os.path.join(REPO, "tools")
MATERIALS = os.path.join(REPO, "scenes", "materials")


def usdshade(*args: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=TOOLS)
    return subprocess.run([sys.executable, "-m", "rugakit.usdshade", *args], capture_output=True, text=True, env=env)


def _files(d):
    return sorted(f for f in os.listdir(d) if f.endswith(".usda"))


def test_committed_materials_are_current(tmp_path):
    """Regenerating from the compiled shaders and presets.json gives the committed files (else: run
    `tools/ruga usdshade` and commit scenes/materials)."""
    out = tmp_path / "scenes" / "materials"  # same depth below scenes/ as the committed folder
    out.mkdir(parents=True)
    shutil.copy(os.path.join(REPO, "scenes", "elbow.usda"), tmp_path / "scenes")
    proc = usdshade("--out", str(out))
    assert proc.returncode == 0, proc.stderr
    assert _files(out) == _files(MATERIALS)
    from rugakit.presets import load_presets

    assert {f"ruga_{p}.usda" for p in load_presets()} | {"ruga_shaders.usda", "elbow_skin.usda"} == set(_files(out))
    for f in _files(out):
        with open(os.path.join(MATERIALS, f)) as fh:
            committed = fh.read()
        assert (out / f).read_text() == committed, f"scenes/materials/{f} is stale: run 'tools/ruga usdshade'"


def test_committed_materials_pass_the_checker():
    proc = usdshade("--check")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    from rugakit.paths import available_shaders

    for s in available_shaders():
        assert f"definition {s}:" in proc.stdout and "sourceAsset resolves to it" in proc.stdout
    for f in _files(MATERIALS):
        if f != "ruga_shaders.usda":
            assert f"usdchecker rules pass: {os.path.join(MATERIALS, f)} (2 Ruga shader(s) type-checked" in proc.stdout
    # the only thing excused is RenderMan's own Bxdf
    assert proc.stdout.count("unverified here") == len(_files(MATERIALS)) - 1
    assert "unverified here: /ruga_skin/PxrSurface (PxrSurface:" in proc.stdout


def test_network_shape():
    from rugakit.bpyenv import ensure_bpy_site

    ensure_bpy_site()
    from pxr import Usd, UsdShade

    stage = Usd.Stage.Open(os.path.join(MATERIALS, "elbow_skin.usda"))
    mesh = stage.GetPrimAtPath("/World/Cylinder")
    mat, _ = UsdShade.MaterialBindingAPI(mesh).ComputeBoundMaterial()
    assert mat.GetPath() == "/World/Looks/ruga_skin"
    surf = mat.ComputeSurfaceSource("ri")[0]
    assert UsdShade.Shader(surf).GetShaderId() == "PxrSurface"
    src = UsdShade.Shader(surf).GetInput("bumpNormal").GetConnectedSources()[0][0]
    micro = UsdShade.Shader(src.source.GetPrim())
    assert micro.GetShaderId() == "ruga_microstructure" and src.sourceName == "bump_normal"
    base = micro.GetInput("base_height").GetConnectedSources()[0][0]
    assert UsdShade.Shader(base.source.GetPrim()).GetShaderId() == "ruga_wrinkles" and base.sourceName == "height"
    assert UsdShade.Shader(mat.ComputeSurfaceSource()[0]).GetShaderId() == "UsdPreviewSurface"
    defs = Usd.Stage.Open(os.path.join(MATERIALS, "ruga_shaders.usda"))
    w = UsdShade.Shader(defs.GetPrimAtPath("/ruga_wrinkles"))
    assert w.GetImplementationSource() == "sourceAsset" and w.GetSourceAsset("osl").path == "ruga_wrinkles.oso"
    assert w.GetInput("Pref").GetSdrMetadataByKey("lockgeom") == "0"


def test_checker_catches_mistakes(tmp_path):
    out = tmp_path / "materials"
    shutil.copytree(MATERIALS, out)
    skin = out / "ruga_skin.usda"
    text = skin.read_text()
    assert "float inputs:film_thickness = " in text
    skin.write_text(text.replace("float inputs:film_thickness = ", "int inputs:film_thickness = 1 #").replace(
        'uniform token info:id = "ruga_microstructure"', 'uniform token info:id = "ruga_nosuchshader"'))
    proc = usdshade("--check", "--out", str(out))
    assert proc.returncode == 1
    assert "Incorrect type for /ruga_skin/ruga_wrinkles.inputs:film_thickness. Expected 'float'; got 'int'" in proc.stderr
    assert "Shader </ruga_skin/ruga_microstructure> has invalid shader node" in proc.stderr


# ------------------------------------------------------------------ Sdr's conventions, read back through Sdr itself
# Sdr (openusd.org/dev/api/_sdr__shader_property.html): "Nested pages should be delimited by ':'"; node roles are
# primvar, texture, field, math (openusd.org/release/api/shader_node_8h_source.html, SDR_NODE_ROLE_TOKENS);
# "primvars": the primvars the node uses, '|'-separated (SdrShaderNode::GetPrimvars).
SDR_ROLES = {"primvar", "texture", "field", "math"}
REST_NAMES = ["Pref", "__Pref", "pref", "rest_position"]  # the rest-pose lookup order of issue #17


def _registered():
    from rugakit.bpyenv import ensure_bpy_site

    ensure_bpy_site()
    from pxr import Ar, Sdr

    from rugakit.paths import shader_build_dir
    from rugakit.usdshade import register_definitions

    Ar.DefaultResolver.SetDefaultSearchPath([shader_build_dir()])
    register_definitions(os.path.join(MATERIALS, "ruga_shaders.usda"))
    return Sdr.Registry()


def _interface(name):
    proc = subprocess.run([os.path.join(REPO, "tools", "ruga"), "info", "--json", name], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    import json

    return json.loads(proc.stdout)


def test_definitions_follow_sdr_conventions():
    reg = _registered()
    from rugakit.paths import available_shaders

    for name in available_shaders():
        node = reg.GetShaderNodeByIdentifierAndType(name, "osl")
        assert node is not None, name
        assert "role" not in node.GetMetadata() or node.GetMetadata()["role"] in SDR_ROLES, node.GetMetadata()
        iface = _interface(name)
        ins = {p["name"]: p for p in iface if not p["output"]}
        outs = {p["name"] for p in iface if p["output"]}
        primvars = list(node.GetPrimvars())
        assert primvars[:2] == ["Pref", "st"], primvars
        if "rest_binding" in outs:  # the shaders that look the rest pose up themselves read every name, in order
            assert [p for p in primvars if p in REST_NAMES] == REST_NAMES, primvars
        for pname, p in ins.items():
            prop = node.GetShaderInput(pname)
            page = p["metadata"].get("page", "")
            assert prop.GetPage() == page.replace(".", ":"), (name, pname, prop.GetPage())
            assert "." not in prop.GetPage()
            assert prop.IsConnectable() == (p["metadata"].get("connectable", 1) != 0), (name, pname)
        assert not node.GetShaderInput("seed").IsConnectable() and node.GetShaderInput("Pref").IsConnectable()
        assert any(":" in pg for pg in node.GetPages()) == any("." in (p["metadata"].get("page") or "")
                                                               for p in ins.values())


PRIMVAR_PROBE = r"""
int lookup(string name, output point p) { return getattribute(name, p); }
shader primvar_probe(point Pref = P [[ int lockgeom = 0 ]], float k = 1, output float out = 0)
{
    point p = P;
    string s;
    if (getattribute("rest_position", p) || getattribute("primitive", "__Pref", p))
        out = p[0];
    string names[2] = {"pref", "rest"};          // a constant array looked up in a loop: every element
    for (int i = 0; i < 2; ++i)
        if (getattribute(names[i], p))
            out += i;
    if (lookup("my_rest", p))                      // through a function taking the name
        out += 1;
    getattribute("geom:name", s);   // a renderer attribute, not a primvar
    out += k;
}
"""


def test_primvars_read_from_the_bytecode(tmp_path):
    from clihelp import INCLUDE, ruga

    src, oso = tmp_path / "primvar_probe.osl", tmp_path / "primvar_probe.oso"
    src.write_text(PRIMVAR_PROBE)
    assert ruga("oslc", "-I", INCLUDE, "-o", str(oso), str(src)).returncode == 0
    code = ("import json, sys; sys.path.insert(0, sys.argv[1]); from rugakit.info import query; "
            "from rugakit.usdshade import primvars_read; print(json.dumps(primvars_read(query(sys.argv[2]))))")
    proc = subprocess.run([sys.executable, "-c", code, TOOLS, str(oso)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    import json

    assert json.loads(proc.stdout.strip().splitlines()[-1]) == ["Pref", "rest_position", "__Pref", "pref", "rest",
                                                                 "my_rest"]
