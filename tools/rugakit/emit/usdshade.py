# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""``ruga usdshade``: UsdShade networks for the compiled shaders, and their validation.

Writes:

- ``<definitions>/<id>.usda`` (default ``build/usd/shaders/``, the ``usd`` build target): one shader
  definition per compiled shader in UsdShade's own format (the format of usdShaders' ``shaderDefs.usda``), the
  prim ``/<id>`` named by its identifier, which is what USD's filesystem discovery plugin reads
  (``PXR_SDR_FS_PLUGIN_SEARCH_PATHS`` with ``usda`` in ``PXR_SDR_FS_PLUGIN_ALLOWED_EXTS``; see
  :func:`discovery_env`): ``info:id``, ``info:implementationSource = "sourceAsset"``, ``info:sourceAsset`` (what
  that discovery's universal source type reads) and ``info:osl:sourceAsset``, both the .oso relative to the
  layer, and every input and output with its Sdf type, default and ``sdrMetadata`` (label, page, help, widget,
  options, lockgeom) from the .oso; inputs marked ``int connectable = 0`` (settings) get ``connectability =
  "interfaceOnly"``, which the shader-definition parser reports as Sdr's ``connectable = 0``. Sdr's conventions
  (openusd.org/dev/api/_sdr__shader_property.html, openusd.org/release/api/shader_node_8h_source.html): nested
  pages are delimited by ``:`` (OSL's ``.`` becomes ``:``); the node declares the primvars it reads in
  ``primvars`` (``|``-separated): every ``lockgeom = 0`` input (bound from the primvar of its own name) and every
  name the shader looks up with a constant ``getattribute("name", ...)`` (read from the .oso's op stream;
  renderer attributes such as ``geom:...`` excluded). No node ``role``: Sdr's roles (primvar, texture, field,
  math) tag reader nodes, and ``pattern`` is a node *context*, not a role.
- ``<out>/ruga_<preset>.usda`` (default ``scenes/materials/``) for each preset in ``shaders/presets.json``: a
  ``Material`` whose Ruga shaders are referenced by ``info:id``, layered like the beauty network
  (``contract.network.layer_connections``), with a ``UsdPreviewSurface`` fallback on ``outputs:surface`` (no wrinkles): only
  nodes stock USD defines once the definitions are discovered. ``Pref`` and ``st`` are left unauthored:
  renderers bind them from the mesh's ``primvars:Pref`` / ``primvars:st`` by name (``lockgeom = 0``).
- ``<out>/ruga_<preset>_prman.usda``: that Material referenced, with ``PxrSurface`` on ``outputs:ri:surface``
  fed the bump normal and the bump-to-roughness (:data:`PXRSURFACE_LINKS`).
- ``<out>/elbow_skin.usda``: ``scenes/elbow.usda`` with ``ruga_skin`` referenced and bound (MaterialBindingAPI).

``--check`` runs, in a fresh interpreter whose only Ruga-specific input is the discovery environment, Sdr's
lookup of each shader (exactly the .oso's inputs and outputs with the Sdf types the mapping gives, its source
asset resolving to the built .oso) and usdchecker's ``UsdUtils.ComplianceChecker`` over the materials and the
bound scene; its shader-type conformance rule checks every authored Ruga input against the discovered
definition. The one failure it cannot avoid here is ``PxrSurface`` in the RenderMan layers, a node only
RenderMan's plugins define, reported as unverified (and nothing else is excused).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
from typing import Any

from ..contract.command import module_main
from ..contract.info import query
from ..contract.network import layer_connections, network_order
from ..contract.presets import load_presets
from ..site.bpyenv import bpy_site_packages, ensure_bpy_site
from ..site.errors import RugaError
from ..site.paths import SCENES_DIR, available_shaders, build_dir, shader_build_dir
from .lint import parse_oso

MATERIALS_DIR = os.path.join(SCENES_DIR, "materials")
#: preset material key -> (PxrSurface input, Sdf type name); keys of contract.network.MATERIAL_SOCKETS
PXRSURFACE_INPUTS = {"base_color": ("diffuseColor", "color3f"), "roughness": ("specularRoughness", "float"),
                     "subsurface_weight": ("subsurfaceGain", "float"), "sheen_weight": ("fuzzGain", "float")}
#: last layer's output -> (PxrSurface input, Sdf type name): the bump normal and the bump-to-roughness (docs/b2r.md)
PXRSURFACE_LINKS = {"bump_normal": ("bumpNormal", "normal"), "roughness": ("specularRoughness", "float"),
                    "anisotropy": ("specularAnisotropy", "float"),
                    "aniso_direction": ("specularAnisotropyDirection", "vector")}
#: the RenderMan layer of preset P is ruga_P<PRMAN_SUFFIX>.usda
PRMAN_SUFFIX = "_prman"
#: preset material key -> (UsdPreviewSurface input, Sdf type name)
PREVIEW_INPUTS = {"base_color": ("diffuseColor", "color3f"), "roughness": ("roughness", "float"),
                  "metallic": ("metallic", "float"), "ior": ("ior", "float"), "coat_weight": ("clearcoat", "float")}
#: nodes of other renderers the checker cannot know here: info:id -> why
EXTERNAL_NODES = {"PxrSurface": "a RenderMan Bxdf: its Sdr definition comes from RenderMan's own plugins (hdPrman)"}
_SDF = {"float": "Float", "int": "Int", "string": "String", "color": "Color3f", "point": "Point3f",
        "vector": "Vector3f", "normal": "Normal3f", "matrix": "Matrix4d",
        "color3f": "Color3f", "normal3f": "Normal3f"}
_META = ("label", "page", "help", "widget", "options")
#: Sdr delimits nested pages with ":"; OSL's metadata convention uses "."
SDR_PAGE_SEPARATOR = ":"


def primvars_read(info: dict[str, Any]) -> list[str]:
    """The primvars a compiled shader reads: its ``lockgeom = 0`` inputs (bound by name), then every constant
    name it passes to ``getattribute`` (op stream of the .oso), renderer attributes (``a:b``) excluded."""
    names = [p["name"] for p in info["parameters"] if not p["output"] and p["metadata"].get("lockgeom", 1) == 0]
    oso = parse_oso(info["path"])
    # string values a symbol can hold: constants, then what assign/aref copy from them (a name from a constant
    # array indexed in a loop counts every element)
    values: dict[str, list[str]] = {k: list(v) for k, v in oso.string_consts.items()}
    for op in oso.ops:
        if op.op in ("assign", "aref") and len(op.args) >= 2 and op.args[1] in values:
            values[op.args[0]] = values[op.args[1]]
        elif op.op == "getattribute" and len(op.args) in (3, 4):
            arg = op.args[1] if len(op.args) == 3 else op.args[2]  # (result, name, value) | (result, object, name, value)
            for name in values.get(arg, []):
                if name and ":" not in name and name not in names:
                    names.append(name)
    return names


def _pxr() -> Any:
    ensure_bpy_site()
    import pxr  # bpy's own library: on the path once site.bpyenv puts bpy's site first

    return pxr


def sdf_type(osl_type: str) -> Any:
    from pxr import Sdf  # bpy's own library: on the path once site.bpyenv puts bpy's site first

    name = _SDF.get(osl_type)
    if name is None:
        raise RugaError(f"OSL type {osl_type} has no Sdf value type")
    return getattr(Sdf.ValueTypeNames, name)


def _usd_value(osl_type: str, v: Any) -> Any:
    from pxr import Gf  # bpy's own library: on the path once site.bpyenv puts bpy's site first

    if osl_type in ("color", "point", "vector", "normal", "color3f", "normal3f"):
        vals = list(v) if isinstance(v, (list, tuple)) else [v] * 3
        return Gf.Vec3f(*[float(x) for x in vals])
    if osl_type == "float":
        return float(v)
    if osl_type == "int":
        return int(v)
    return str(v)


def _new_stage(path: str, doc: str, up: str = "Z") -> Any:
    """A new stage whose root layer sits beside ``path`` (so relative asset paths resolve while authoring)."""
    from pxr import Usd, UsdGeom  # bpy's own library: on the path once site.bpyenv puts bpy's site first

    fd, tmp = tempfile.mkstemp(prefix="." + os.path.basename(path) + ".", suffix=".usda",
                               dir=os.path.dirname(os.path.abspath(path)))
    os.close(fd)
    os.unlink(tmp)
    stage = Usd.Stage.CreateNew(tmp)
    UsdGeom.SetStageUpAxis(stage, up)
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    stage.GetRootLayer().documentation = doc
    stage.GetRootLayer().customLayerData = {"ruga:generator": "tools/ruga usdshade"}
    return stage


def _save(stage: Any, path: str) -> str:
    """Save the stage's root layer, then move it onto ``path`` (a failed run leaves ``path`` untouched)."""
    layer = stage.GetRootLayer()
    tmp = layer.realPath
    try:
        if not layer.Save():
            raise RugaError(f"{path}: cannot write")
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return path


def write_definition(info: dict[str, Any], path: str, oso: str) -> str:
    """One shader's definition layer ``<id>.usda`` (prim ``/<id>``): the file USD's filesystem discovery
    (``PXR_SDR_FS_PLUGIN_SEARCH_PATHS``, extension ``usda``) turns into the Sdr node ``<id>``, parsed by UsdShade's
    shader-definition parser. Both source assets (``info:sourceAsset``, which that discovery reads, and
    ``info:osl:sourceAsset``) point at ``oso`` relative to the layer, so a copied tree keeps resolving."""
    from pxr import Sdf, UsdShade  # bpy's own library: on the path once site.bpyenv puts bpy's site first

    name = info["name"]
    stage = _new_stage(path, f"Ruga shader definition of {name} (UsdShade shaderDefs format), generated from the "
                             "compiled shader's interface by tools/ruga usdshade: do not edit.")
    sh = UsdShade.Shader.Define(stage, f"/{name}")
    prim = sh.GetPrim()
    if info["shader_metadata"].get("help"):
        prim.SetDocumentation(str(info["shader_metadata"]["help"]))
    sh.SetShaderId(name)
    rel = os.path.relpath(oso, os.path.dirname(os.path.abspath(path))).replace(os.sep, "/")
    rel = rel if rel.startswith(".") else "./" + rel
    sh.SetSourceAsset(Sdf.AssetPath(rel), "osl")
    sh.SetSourceAsset(Sdf.AssetPath(rel))
    node_md = {"help": str(info["shader_metadata"].get("help", ""))}
    primvars = primvars_read(info)
    if primvars:
        node_md["primvars"] = "|".join(primvars)
    prim.SetMetadata("sdrMetadata", node_md)
    for p in info["parameters"]:
        _define_port(sh, p)
    stage.SetDefaultPrim(prim)
    return _save(stage, path)


def _define_port(sh: Any, p: dict[str, Any]) -> None:
    """An input or output of a definition: its Sdf type, default, doc and sdrMetadata."""
    from pxr import UsdShade  # bpy's own library: on the path once site.bpyenv puts bpy's site first

    t = sdf_type(p["type"])
    port = sh.CreateOutput(p["name"], t) if p["output"] else sh.CreateInput(p["name"], t)
    attr = port.GetAttr()
    if not p["output"] and p["default"] is not None:
        attr.Set(_usd_value(p["type"], p["default"]))
    md = {k: str(p["metadata"][k]) for k in _META if p["metadata"].get(k) not in (None, "")}
    if "page" in md:
        md["page"] = md["page"].replace(".", SDR_PAGE_SEPARATOR)
    if not p["output"] and p["metadata"].get("connectable", 1) == 0:
        # a setting: UsdShade's own encoding, which its shader-definition parser turns into Sdr's
        # connectable = 0 (an sdrMetadata "connectable" key is overridden by it)
        port.SetConnectability(UsdShade.Tokens.interfaceOnly)
    if p["metadata"].get("lockgeom") == 0:
        md["lockgeom"] = "0"  # bound from a primvar of the same name
    for k, v in md.items():
        port.SetSdrMetadataByKey(k, v)
    if p["metadata"].get("help"):
        attr.SetDocumentation(str(p["metadata"]["help"]))


def write_material(preset: str, spec: dict[str, Any], infos: list[dict[str, Any]], path: str) -> str:
    """The preset's Material: the Ruga layers by ``info:id`` with the preset's values, linked as the beauty
    network is, and a ``UsdPreviewSurface`` on ``outputs:surface`` (a viewer fallback, without wrinkles). Only
    nodes stock USD defines (with Ruga's definitions discovered), so a stock usdchecker passes it."""
    from pxr import Sdf, UsdShade  # bpy's own library: on the path once site.bpyenv puts bpy's site first

    mname = f"ruga_{preset}"
    material_block = dict(spec.get("material") or {})
    doc = (f"Ruga preset '{preset}': {spec.get('description', '')} Generated by tools/ruga usdshade from "
           "shaders/presets.json and the compiled shaders: do not edit. Pref and st are bound from the mesh's "
           f"primvars:Pref and primvars:st by name (lockgeom = 0). RenderMan: {mname}{PRMAN_SUFFIX}.usda adds "
           "the PxrSurface.")
    stage = _new_stage(path, doc)
    mat = UsdShade.Material.Define(stage, f"/{mname}")
    mat.GetPrim().SetDocumentation(doc)
    previous, prev_info = None, None
    for info in infos:
        name = info["name"]
        sh = UsdShade.Shader.Define(stage, f"/{mname}/{name}")
        sh.SetShaderId(name)
        params = {p["name"]: p for p in info["parameters"]}
        for k, v in (spec.get(name) or {}).items():
            if k not in params or params[k]["output"]:
                raise RugaError(f"preset '{preset}' sets {name}.{k}, which is not an input of {name}")
            sh.CreateInput(k, sdf_type(params[k]["type"])).Set(_usd_value(params[k]["type"], v))
        if previous is not None:
            prev_outputs = {p["name"]: p for p in prev_info["parameters"] if p["output"]}
            inputs = [n for n, p in params.items() if not p["output"]]
            for inp, out in layer_connections(inputs, prev_outputs):
                src = previous.CreateOutput(out, sdf_type(prev_outputs[out]["type"]))
                sh.CreateInput(inp, sdf_type(params[inp]["type"])).ConnectToSource(src)
        previous, prev_info = sh, info
    preview = UsdShade.Shader.Define(stage, f"/{mname}/PreviewSurface")
    preview.SetShaderId("UsdPreviewSurface")
    for key, value in material_block.items():
        if key in PREVIEW_INPUTS:
            n, t = PREVIEW_INPUTS[key]
            preview.CreateInput(n, sdf_type(t)).Set(_usd_value(t, value))
    mat.CreateSurfaceOutput().ConnectToSource(preview.CreateOutput("surface", Sdf.ValueTypeNames.Token))
    stage.SetDefaultPrim(mat.GetPrim())
    return _save(stage, path)


def write_prman_layer(preset: str, spec: dict[str, Any], last: dict[str, Any], material_file: str,
                      path: str) -> str:
    """RenderMan's look of the preset: the Material of ``material_file`` referenced, with a ``PxrSurface`` on
    ``outputs:ri:surface`` fed by the last layer: ``bump_normal`` -> bumpNormal and the bump-to-roughness,
    ``roughness`` -> specularRoughness, ``anisotropy`` -> specularAnisotropy, ``aniso_direction`` ->
    specularAnisotropyDirection (docs/b2r.md). PxrSurface is defined by RenderMan's plugins (hdPrman), so
    this layer passes a usdchecker only where they are installed."""
    from pxr import Sdf, UsdShade  # bpy's own library: on the path once site.bpyenv puts bpy's site first

    mname = f"ruga_{preset}"
    material_block = dict(spec.get("material") or {})
    unmapped = sorted(k for k in material_block if k not in PXRSURFACE_INPUTS)
    doc = (f"Ruga preset '{preset}' for RenderMan: {os.path.basename(material_file)} with a PxrSurface on "
           "outputs:ri:surface (bump normal and bump-to-roughness from the Ruga network). Generated by "
           "tools/ruga usdshade: do not edit." + (f" Not mapped to PxrSurface: {', '.join(unmapped)}." if unmapped else ""))
    stage = _new_stage(path, doc)
    mat = UsdShade.Material.Define(stage, f"/{mname}")
    mat.GetPrim().GetReferences().AddReference("./" + os.path.basename(material_file))
    last_shader = UsdShade.Shader(stage.GetPrimAtPath(f"/{mname}/{last['name']}"))
    outs = {p["name"]: p for p in last["parameters"] if p["output"]}
    surf = UsdShade.Shader.Define(stage, f"/{mname}/PxrSurface")
    surf.SetShaderId("PxrSurface")
    linked = set()
    for out, (inp, t) in PXRSURFACE_LINKS.items():
        if out in outs:
            src = last_shader.CreateOutput(out, sdf_type(outs[out]["type"]))
            surf.CreateInput(inp, sdf_type(t)).ConnectToSource(src)
            linked.add(inp)
    for key, value in material_block.items():
        if key in PXRSURFACE_INPUTS and PXRSURFACE_INPUTS[key][0] not in linked:
            n, t = PXRSURFACE_INPUTS[key]
            surf.CreateInput(n, sdf_type(t)).Set(_usd_value(t, value))
    mat.CreateSurfaceOutput("ri").ConnectToSource(surf.CreateOutput("out", Sdf.ValueTypeNames.Token))
    stage.SetDefaultPrim(mat.GetPrim())
    return _save(stage, path)


def write_binding_example(material_file: str, scene: str, path: str) -> str:
    """``scene`` (a USD file in scenes/) with the material referenced under /World/Looks and bound to its meshes."""
    # bpy's own library: on the path once site.bpyenv puts bpy's site first
    from pxr import Sdf, Usd, UsdGeom, UsdShade

    src = Usd.Stage.Open(scene)
    root = src.GetDefaultPrim()
    meshes = [p.GetPath() for p in Usd.PrimRange(root) if p.IsA(UsdGeom.Mesh)]
    mname = os.path.splitext(os.path.basename(material_file))[0]
    stage = _new_stage(path, f"{os.path.basename(scene)} with the Ruga material {mname} bound to its meshes: "
                             "generated by tools/ruga usdshade, do not edit.", up=UsdGeom.GetStageUpAxis(src))
    layer = stage.GetRootLayer()
    rel = os.path.relpath(scene, os.path.dirname(path))
    layer.subLayerPaths.append(rel if rel.startswith(".") else "./" + rel)
    stage.SetStartTimeCode(src.GetStartTimeCode())
    stage.SetEndTimeCode(src.GetEndTimeCode())
    stage.SetTimeCodesPerSecond(src.GetTimeCodesPerSecond())
    stage.SetFramesPerSecond(src.GetFramesPerSecond())
    looks = stage.DefinePrim(root.GetPath().AppendChild("Looks"), "Scope")
    mat_prim = stage.DefinePrim(looks.GetPath().AppendChild(mname), "Material")
    mat_prim.GetReferences().AddReference("./" + os.path.relpath(material_file, os.path.dirname(path)))
    for m in meshes:
        prim = stage.OverridePrim(m)
        UsdShade.MaterialBindingAPI.Apply(prim).Bind(UsdShade.Material(mat_prim))
    stage.SetDefaultPrim(stage.GetPrimAtPath(root.GetPath()))
    return _save(stage, path)


def _infos(shaders: list[str]) -> list[dict[str, Any]]:
    """The shaders' interfaces in network order (wrinkles before the layers they feed)."""
    return network_order([query(s) for s in shaders])


def generate_definitions(defs_dir: str, shaders: list[str]) -> list[str]:
    """``<defs_dir>/<id>.usda`` per shader, its source assets relative to the .oso it was read from."""
    _pxr()
    os.makedirs(defs_dir, exist_ok=True)
    return [write_definition(info, os.path.join(defs_dir, f"{info['name']}.usda"), info["path"])
            for info in _infos(shaders)]


def generate(out_dir: str, shaders: list[str]) -> list[str]:
    """The preset materials, their RenderMan layers and the bound elbow into ``out_dir``."""
    _pxr()

    infos = _infos(shaders)
    os.makedirs(out_dir, exist_ok=True)
    written = []
    for preset, spec in load_presets().items():
        layers = [i for i in infos if i["name"] in spec] or infos  # the shaders the preset sets, in network order
        mat = write_material(preset, spec, layers, os.path.join(out_dir, f"ruga_{preset}.usda"))
        written += [mat, write_prman_layer(preset, spec, layers[-1], mat,
                                           os.path.join(out_dir, f"ruga_{preset}{PRMAN_SUFFIX}.usda"))]
    skin = os.path.join(out_dir, "ruga_skin.usda")
    # the example binds the elbow next to the output folder (scenes/elbow.usda for scenes/materials)
    elbow = os.path.join(os.path.dirname(out_dir), "elbow.usda")
    if not os.path.isfile(elbow):
        elbow = os.path.join(SCENES_DIR, "elbow.usda")
    if os.path.isfile(skin):
        written.append(write_binding_example(skin, elbow, os.path.join(out_dir, "elbow_skin.usda")))
    return written


# ------------------------------------------------------------------------------------------------- check
def discovery_env(defs_dir: str) -> dict[str, str]:
    """The environment under which stock USD's filesystem discovery finds the definitions in ``defs_dir``
    (what ruga-env.sh sets): ``defs_dir`` appended to the search paths, ``usda`` to the extensions; USD before
    25.05 reads the ``PXR_NDR_`` names."""
    env = {}
    for kind in ("SDR", "NDR"):
        paths = [d for d in os.environ.get(f"PXR_{kind}_FS_PLUGIN_SEARCH_PATHS", "").split(os.pathsep) if d]
        exts = [e for e in os.environ.get(f"PXR_{kind}_FS_PLUGIN_ALLOWED_EXTS", "").split(":") if e]
        env[f"PXR_{kind}_FS_PLUGIN_SEARCH_PATHS"] = os.pathsep.join(paths + [os.path.abspath(defs_dir)])
        env[f"PXR_{kind}_FS_PLUGIN_ALLOWED_EXTS"] = ":".join(exts + ([] if "usda" in exts else ["usda"]))
    return env


#: run in a fresh interpreter with nothing of Ruga's imported: Sdr's own discovery, usdchecker's own rules
_STOCK_CHECK = r"""
import json, sys
from pxr import Sdr, UsdUtils
out = {"nodes": {}, "files": {}}
for ident in json.loads(sys.argv[1]):
    n = Sdr.Registry().GetShaderNodeByIdentifier(ident)
    if n is not None and n.IsValid():
        out["nodes"][ident] = {
            "impl": n.GetResolvedImplementationURI(),
            "inputs": {k: str(n.GetShaderInput(k).GetTypeAsSdfType().GetSdfType()) for k in n.GetShaderInputNames()},
            "outputs": {k: str(n.GetShaderOutput(k).GetTypeAsSdfType().GetSdfType()) for k in n.GetShaderOutputNames()}}
for path in sys.argv[2:]:
    c = UsdUtils.ComplianceChecker(verbose=False)
    c.CheckCompliance(path)
    out["files"][path] = {"failed": c.GetFailedChecks(), "errors": c.GetErrors(), "warnings": c.GetWarnings()}
print(json.dumps(out))
"""


def stock_check(paths: list[str], defs_dir: str, idents: list[str]) -> dict[str, Any]:
    """Sdr discovery and usdchecker's rules (``UsdUtils.ComplianceChecker``) in a fresh interpreter whose only
    Ruga-specific input is :func:`discovery_env`: what a studio's stock tools see."""
    env = dict(os.environ, PYTHONPATH=bpy_site_packages(), **discovery_env(defs_dir))
    proc = subprocess.run([sys.executable, "-c", _STOCK_CHECK, json.dumps(idents), *paths], capture_output=True,
                          text=True, env=env)
    if proc.returncode != 0:
        raise RugaError(f"the usdchecker run failed: {proc.stderr.strip().splitlines()[-1:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def check(paths: list[str], defs_dir: str, shaders: list[str]) -> tuple[list[str], list[str]]:
    """Validate the definitions against the .oso and the materials with usdchecker's rules; return (report
    lines, failures). Only ``PxrSurface`` in the RenderMan layers is excused (RenderMan defines it)."""
    infos = _infos(shaders)
    got = stock_check(paths, defs_dir, [i["name"] for i in infos])
    report, failures = [], []
    for info in infos:
        node = got["nodes"].get(info["name"])
        if node is None:
            failures.append(f"{defs_dir}: Sdr discovers no valid node {info['name']}")
            continue
        want_in = {p["name"]: str(sdf_type(p["type"])) for p in info["parameters"] if not p["output"]}
        want_out = {p["name"]: str(sdf_type(p["type"])) for p in info["parameters"] if p["output"]}
        if (node["inputs"], node["outputs"]) != (want_in, want_out):
            failures.append(f"{defs_dir}: the definition of {info['name']} differs from {info['path']} "
                            f"(inputs {sorted(set(node['inputs'].items()) ^ set(want_in.items()))}, "
                            f"outputs {sorted(set(node['outputs'].items()) ^ set(want_out.items()))})")
        elif os.path.realpath(node["impl"] or "") != os.path.realpath(info["path"]):
            failures.append(f"{defs_dir}: {info['name']}'s source asset resolves to {node['impl']!r}, not {info['path']}")
        else:
            report.append(f"definition {info['name']}: {len(want_in)} inputs, {len(want_out)} outputs match "
                          f"{os.path.basename(info['path'])}; its source asset resolves to it")
    for path in paths:
        res, excused = got["files"][path], []
        for f in res["failed"]:
            m = re.match(r"Shader <([^>]+)> has invalid shader node", f)
            if m and m.group(1).endswith("/PxrSurface") and path.endswith(PRMAN_SUFFIX + ".usda"):
                excused.append(f"{m.group(1)} ({EXTERNAL_NODES['PxrSurface']})")
            else:
                failures.append(f"{path}: {f}")
        failures += [f"{path}: {e}" for e in res["errors"]]
        report.append(f"usdchecker rules pass: {path}" + (f" (unverified here: {', '.join(excused)})" if excused else ""))
        report += [f"  warning: {w}" for w in res["warnings"]]
    return report, failures


def build_parser(p: argparse.ArgumentParser) -> argparse.ArgumentParser:
    p.description = ("Write UsdShade networks (one Material per preset, its RenderMan layer, one shader definition "
                     "per shader) and validate them with Sdr's discovery and usdchecker's rules.")
    p.add_argument("shaders", nargs="*", help="shader names or .oso paths (default: every shader built)")
    p.add_argument("--out", default=MATERIALS_DIR, help="materials folder (default: scenes/materials)")
    p.add_argument("--definitions", default=None,
                   help="shader definitions folder, <id>.usda each (default: <build>/usd/shaders)")
    p.add_argument("--definitions-only", action="store_true", help="write the definitions, not the materials")
    p.add_argument("--check", action="store_true", help="validate instead of writing (usdchecker rules)")
    p.add_argument("--write-and-check", action="store_true", help="write, then validate what was written")
    return p


def run(args: argparse.Namespace) -> int:
    shaders = args.shaders or available_shaders()
    if not shaders:
        raise RugaError("no shaders built yet: run 'cmake --build build'")
    shaders = [s if s.endswith(".oso") or os.sep in s else os.path.join(shader_build_dir(), s + ".oso")
               for s in shaders]
    out = os.path.abspath(args.out)
    defs = os.path.abspath(args.definitions or os.path.join(build_dir(), "usd", "shaders"))
    if not args.check:
        written = generate_definitions(defs, shaders)
        if not args.definitions_only:
            written += generate(out, shaders)
        for path in written:
            print(f"wrote {path}")
    if args.check or args.write_and_check:
        missing = [s for s in shaders if not os.path.isfile(os.path.join(defs, os.path.basename(s)[:-4] + ".usda"))]
        if missing:
            raise RugaError(f"{defs}: no shader definitions of {', '.join(missing)} (run 'tools/ruga usdshade' first)")
        paths = sorted(os.path.join(out, f) for f in os.listdir(out) if f.endswith(".usda"))
        report, failures = check(paths, defs, shaders)
        for line in report:
            print(line)
        for f in failures:
            print(f"FAIL: {f}", file=sys.stderr)
        return 1 if failures else 0
    return 0


def main(argv: list[str] | None = None) -> int:
    """``python -m rugakit.emit.usdshade`` (what ``tools/ruga usdshade`` runs)."""
    return module_main("usdshade", build_parser, run, argv)


if __name__ == "__main__":
    sys.exit(main())
