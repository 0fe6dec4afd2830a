# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""``ruga usdshade``: scenes/materials are current and pass usdchecker's rules with the Ruga definitions
discovered by USD itself; the checker does catch a mistyped input or an unknown node; an installed tree passes a
stock usdchecker with nothing but its ruga-env.sh."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys

from clihelp import REPO

TOOLS = os.path.join(REPO, "tools")
MATERIALS = os.path.join(REPO, "scenes", "materials")
sys.path.insert(0, TOOLS)
from rugakit.site.paths import build_dir  # noqa: E402
from rugakit.contract.presets import load_presets  # noqa: E402
from rugakit.emit.usdshade import discovery_env  # noqa: E402

DEFS = os.path.join(build_dir(), "usd", "shaders")  # the build's definitions (the usd target)
os.environ.update(discovery_env(DEFS))  # this process's Sdr discovers them, as ruga-env.sh has a pipeline's


def usdshade(*args: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=TOOLS)
    return subprocess.run([sys.executable, "-m", "rugakit.emit.usdshade", *args], capture_output=True, text=True, env=env)


def _files(d):
    return sorted(f for f in os.listdir(d) if f.endswith(".usda"))


def test_committed_materials_are_current(tmp_path):
    """Regenerating from the compiled shaders and presets.json gives the committed files (else: run
    `tools/ruga usdshade` and commit scenes/materials)."""
    out = tmp_path / "scenes" / "materials"  # same depth below scenes/ as the committed folder
    out.mkdir(parents=True)
    shutil.copy(os.path.join(REPO, "scenes", "elbow.usda"), tmp_path / "scenes")
    proc = usdshade("--out", str(out), "--definitions", str(tmp_path / "defs"))
    assert proc.returncode == 0, proc.stderr
    assert _files(out) == _files(MATERIALS)
    names = {f"ruga_{p}{s}.usda" for p in load_presets() for s in ("", "_prman")}
    assert names | {"elbow_skin.usda"} == set(_files(out))
    for f in _files(out):
        with open(os.path.join(MATERIALS, f)) as fh:
            committed = fh.read()
        assert (out / f).read_text() == committed, f"scenes/materials/{f} is stale: run 'tools/ruga usdshade'"


def test_committed_materials_pass_the_checker():
    proc = usdshade("--check")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    from rugakit.site.paths import available_shaders

    for s in available_shaders():
        assert f"definition {s}:" in proc.stdout and "its source asset resolves to it" in proc.stdout
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("usdchecker rules pass: ")]
    assert len(lines) == len(_files(MATERIALS))
    # the only thing excused is RenderMan's own Bxdf, in the RenderMan layers
    for ln in lines:
        prman = "_prman.usda" in ln
        assert ("unverified here: /ruga_" in ln and "/PxrSurface (a RenderMan Bxdf" in ln) == prman, ln


def test_network_shape():
    from rugakit.site.bpyenv import ensure_bpy_site

    ensure_bpy_site()
    from pxr import Usd, UsdShade

    stage = Usd.Stage.Open(os.path.join(MATERIALS, "elbow_skin.usda"))
    mesh = stage.GetPrimAtPath("/World/Cylinder")
    mat, _ = UsdShade.MaterialBindingAPI(mesh).ComputeBoundMaterial()
    assert mat.GetPath() == "/World/Looks/ruga_skin"
    micro = UsdShade.Shader(mat.GetPrim().GetChild("ruga_microstructure"))
    base = micro.GetInput("base_height").GetConnectedSources()[0][0]
    assert UsdShade.Shader(base.source.GetPrim()).GetShaderId() == "ruga_wrinkles" and base.sourceName == "height"
    assert UsdShade.Shader(mat.ComputeSurfaceSource()[0]).GetShaderId() == "UsdPreviewSurface"
    assert not mat.GetSurfaceOutput("ri"), "the stock-clean material carries RenderMan's Bxdf"
    # RenderMan's layer: PxrSurface fed the bump normal and the bump-to-roughness (docs/b2r.md's table)
    ri_stage = Usd.Stage.Open(os.path.join(MATERIALS, "ruga_skin_prman.usda"))
    ri = UsdShade.Material(ri_stage.GetPrimAtPath("/ruga_skin"))
    surf = UsdShade.Shader(ri.ComputeSurfaceSource("ri")[0])
    assert surf.GetShaderId() == "PxrSurface"
    for inp, out in (("bumpNormal", "bump_normal"), ("specularRoughness", "roughness"),
                     ("specularAnisotropy", "anisotropy"), ("specularAnisotropyDirection", "aniso_direction")):
        src = surf.GetInput(inp).GetConnectedSources()[0][0]
        assert UsdShade.Shader(src.source.GetPrim()).GetShaderId() == "ruga_microstructure" and src.sourceName == out
    defs = Usd.Stage.Open(os.path.join(DEFS, "ruga_wrinkles.usda"))
    w = UsdShade.Shader(defs.GetPrimAtPath("/ruga_wrinkles"))
    assert w.GetImplementationSource() == "sourceAsset"
    assert w.GetSourceAsset("osl").path == w.GetSourceAsset().path == "../../shaders/ruga_wrinkles.oso"
    assert w.GetInput("Pref").GetSdrMetadataByKey("lockgeom") == "0"


def test_checker_catches_mistakes(tmp_path):
    out = tmp_path / "materials"
    shutil.copytree(MATERIALS, out)
    skin = out / "ruga_skin.usda"
    text = skin.read_text()
    assert "float inputs:film_thickness = " in text
    skin.write_text(text.replace("float inputs:film_thickness = ", "int inputs:film_thickness = 1 #").replace(
        'uniform token info:id = "ruga_microstructure"', 'uniform token info:id = "ruga_nosuchshader"'))
    proc = usdshade("--check", "--out", str(out), "--definitions", DEFS)
    assert proc.returncode == 1
    assert "Incorrect type for /ruga_skin/ruga_wrinkles.inputs:film_thickness. Expected 'float'; got 'int'" in proc.stderr
    assert "Shader </ruga_skin/ruga_microstructure> has invalid shader node" in proc.stderr


# ------------------------------------------------------------------ Sdr's conventions, read back through Sdr itself
# Sdr (openusd.org/dev/api/_sdr__shader_property.html): "Nested pages should be delimited by ':'"; node roles are
# primvar, texture, field, math (openusd.org/release/api/shader_node_8h_source.html, SDR_NODE_ROLE_TOKENS);
# "primvars": the primvars the node uses, '|'-separated (SdrShaderNode::GetPrimvars).
SDR_ROLES = {"primvar", "texture", "field", "math"}
REST_NAMES = ["Pref", "__Pref", "pref", "rest_position"]  # the rest-pose lookup order


def _registered():
    from rugakit.site.bpyenv import ensure_bpy_site

    ensure_bpy_site()
    from pxr import Sdr

    return Sdr.Registry()


def _interface(name):
    proc = subprocess.run([os.path.join(REPO, "tools", "ruga"), "info", "--json", name], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    import json

    return json.loads(proc.stdout)


def test_definitions_follow_sdr_conventions():
    reg = _registered()
    from rugakit.site.paths import available_shaders

    for name in available_shaders():
        node = reg.GetShaderNodeByIdentifier(name)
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
        assert node.GetShaderInput("Pref").IsConnectable() and not node.GetShaderInput("pref_space").IsConnectable()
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
    code = ("import json, sys; sys.path.insert(0, sys.argv[1]); from rugakit.contract.info import query; "
            "from rugakit.emit.usdshade import primvars_read; print(json.dumps(primvars_read(query(sys.argv[2]))))")
    proc = subprocess.run([sys.executable, "-c", code, TOOLS, str(oso)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    import json

    assert json.loads(proc.stdout.strip().splitlines()[-1]) == ["Pref", "rest_position", "__Pref", "pref", "rest",
                                                                 "my_rest"]


# ------------------------------------------------------------------ the installed tree, as a studio's stock tools see it
STOCK_CHECK = r"""
import json, sys
from pxr import Sdr, UsdUtils
nodes = {i: Sdr.Registry().GetShaderNodeByIdentifier(i) for i in ("ruga_wrinkles", "ruga_microstructure")}
out = {"impl": {i: n.GetResolvedImplementationURI() if n and n.IsValid() else None for i, n in nodes.items()},
       "failed": {}}
for path in sys.argv[1:]:
    c = UsdUtils.ComplianceChecker()
    c.CheckCompliance(path)
    out["failed"][path] = c.GetFailedChecks() + c.GetErrors()
print(json.dumps(out))
"""


def _stock(prefix, source_env: bool) -> dict:
    """usdchecker's ComplianceChecker and Sdr in bash with bpy's USD and, if asked, nothing but ruga-env.sh."""
    import json

    from rugakit.site.bpyenv import bpy_site_packages

    mats = sorted(str(p) for p in (prefix / "usd" / "materials").glob("*.usda") if "_prman" not in p.name)
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PXR_SDR", "PXR_NDR"))}
    env["PYTHONPATH"] = bpy_site_packages()
    script = (f". '{prefix}/ruga-env.sh' && " if source_env else "") + 'exec "$0" -c "$1" "${@:2}"'
    proc = subprocess.run(["bash", "-c", script, sys.executable, STOCK_CHECK, *mats], capture_output=True,
                          text=True, env=env)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout.strip().splitlines()[-1])


def test_installed_materials_pass_a_stock_usdchecker(tmp_path):
    """`cmake --install` lays out shaders/, usd/shaders/ (definitions), usd/materials/; after sourcing the
    installed ruga-env.sh, stock Sdr resolves both shaders to the installed .oso and usdchecker's rules pass on
    every material with no registration by the project; without it they fail; a moved tree still works."""
    prefix = tmp_path / "opt" / "ruga"
    proc = subprocess.run(["cmake", "--install", build_dir(), "--prefix", str(prefix)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    for rel in ("shaders/ruga_wrinkles.oso", "shaders/presets.json", "usd/shaders/ruga_wrinkles.usda",
                "usd/materials/ruga_skin.usda", "usd/materials/ruga_skin_prman.usda", "materialx/ruga/ruga_defs.mtlx",
                "blender/ruga_blender.zip", "include/ruga/body/wrinkles.h", "ruga-env.sh"):
        assert (prefix / rel).is_file(), rel
    got = _stock(prefix, True)
    for name, impl in got["impl"].items():
        assert impl == str(prefix / "shaders" / f"{name}.oso"), (name, impl)
    assert len(got["failed"]) == len(load_presets()) + 1  # the materials and the bound elbow
    assert all(not f for f in got["failed"].values()), got["failed"]
    bare = _stock(prefix, False)
    assert any("has invalid shader node" in f for fs in bare["failed"].values() for f in fs), "a check that cannot fail"
    moved = tmp_path / "elsewhere"
    os.rename(prefix, moved)
    got = _stock(moved, True)
    assert got["impl"]["ruga_wrinkles"] == str(moved / "shaders" / "ruga_wrinkles.oso")
    assert all(not f for f in got["failed"].values()), got["failed"]
