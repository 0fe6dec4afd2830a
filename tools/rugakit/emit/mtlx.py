# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""``ruga mtlx``: MaterialX node definitions for the compiled shaders, with OSL (genosl) implementations.

Writes a MaterialX data library (default ``build/materialx/``)::

    ruga/ruga_defs.mtlx                 one <nodedef> per shader, from its compiled interface (oslquery):
                                        inputs with uiname/doc/uifolder/uimin/uimax/uisoftmin/uisoftmax/enum,
                                        one <output> per shader output with its default (and defaultinput)
    ruga/genosl/ruga_genosl_impl.mtlx   <implementation target="genosl" file=... function=...> per nodedef
    ruga/genosl/mx_<shader>.osl         the OSL function each implementation calls
    ruga/genglsl/...                    GLSL implementations from the same headers (rugakit.emit.glsl)

MaterialX genosl implementations are OSL *functions* (inputs, then outputs as ``output`` arguments), thin
wrappers over shared functions as MaterialX's own are (``mx_fractal3d_float.osl`` over ``mx_funcs.h``). Each
shader's body is a function in a header, ``<name>_shade(inputs, outputs)`` in
``include/ruga/body/<name without ruga_>.h``, of two structs that group its parameters; beside it the macro
``<NAME>_SHADE()`` fills the inputs by name from the parameters in scope and one local ``int <input>_connected``
per ``CONNECTION_FLAGS`` input the shader has, calls the body and writes the outputs back by name.
``shaders/<name>.osl`` expands the same macro. So everything here comes from the compiled interface (oslquery:
names, types, order, defaults, metadata) and the header's path: no OSL is parsed, and no argument order is kept
here. ``mx_<shader>`` includes the header, declares a local of the shader's type for each input (converted from
MaterialX's types: vector3, vector2, color3) and each output (initialised to its .oso default; the body writes
every output), expands the macro and copies the outputs out. The genosl file needs ``include/`` on the OSL include
path, as the shaders do.

Binding, by MaterialX's standard mechanisms (MaterialX Specification, "Geometric Properties"): ``st`` is a
vector2 with ``defaultgeomprop="UV0"`` (a predefined geomprop: texcoord index 0). The rest pose is no standard
geometric property (those are position, normal, tangent, bitangent, texcoord, geomcolor), so ``Pref`` keeps the
shader's constant default and the user binds it: a ``<geompropvalue geomprop="NAME" type="vector3">`` of the
primvar the asset stores (``Pref``, ``rest_position``, ...), connected directly or through a nodegraph input.
Left unbound, the shader looks the rest pose up itself (``getattribute``). ``--check`` builds its document
that way.

Outputs carry MaterialX's fallbacks for applications without an implementation: ``defaultinput`` where an
output passes an input through when the node does nothing (``height`` <- ``base_height``, ``height_gradient``
<- ``base_gradient``, ``roughness`` <- ``base_roughness``), and ``default`` = the output's constant OSL default
(omitted only where the OSL default is not a constant, e.g. ``bump_normal = N``: no constant is right there).

``--check`` loads the library with MaterialX's standard libraries and validates every document, generates
OSL with MaterialX's OslShaderGenerator for a document that uses every node (layered as the beauty network
is), and compiles each generated shader with ``tools/ruga oslc``. Code generation needs the PyPI
``MaterialX`` wheel: bpy's embedded MaterialX has no genosl library. Interfaces are read in a subprocess, so
this process never puts bpy's MaterialX on ``sys.path`` first.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import re
import subprocess
import sys
import tempfile
from typing import Any

from ..contract.command import module_main
from ..contract.network import layer_connections, network_order
from ..contract.realtime import HOST_FOLDERS, HOST_INPUTS
from ..io.atomic import atomic_output
from ..site.bpyenv import ensure_bpy_site
from ..site.errors import RugaError
from ..site.glsl import ruga_materialx_libraries
from ..site.paths import INCLUDE_DIR, REPO_ROOT, RUGA_COMMAND, available_shaders, build_dir
from .glsl import GLSL_SHADERS, add_implementation, build_glsl, check_glsl
from .targets import check_targets

LIBRARY = "ruga"
#: OSL type -> MaterialX type
MX_TYPES = {"float": "float", "int": "integer", "string": "string", "color": "color3",
            "point": "vector3", "vector": "vector3", "normal": "vector3", "matrix": "matrix44"}
#: MaterialX type -> OSL type genosl declares for it
GENOSL_TYPES = {"float": "float", "integer": "int", "string": "string", "color3": "color", "vector3": "vector",
                "vector2": "vector2", "matrix44": "matrix"}
#: primvar-bound inputs (lockgeom=0): name -> (MaterialX type, defaultgeomprop or None for a value default)
GEOM_BINDINGS = {"Pref": ("vector3", None), "__Pref": ("vector3", None), "st": ("vector2", "UV0")}
#: the primvar the --check document binds to Pref through a geompropvalue node
REST_PRIMVAR = "Pref"
#: inputs the body is told are connected (the local int <input>_connected its macro reads): the .osl sets it to
#: isconnected(); genosl, which has none (a connected input is a local there), to this expression of it: an
#: unconnected base_gradient is the zero default, and a connected zero gradient means a flat layer below, where
#: differentiating base_height gives the same zero (a shading-time test: OSL cannot fold the other branch away)
CONNECTION_FLAGS = {"base_gradient": "dot({v}, {v}) > 0.0"}
#: output -> input it passes through when the node has no effect (MaterialX nodedef output defaultinput)
PASS_THROUGH = {"height": "base_height", "height_gradient": "base_gradient", "roughness": "base_roughness"}


# ------------------------------------------------------------------------------------------ interfaces
def load_interfaces(shaders: list[str]) -> dict[str, Any]:
    """Interfaces (``rugakit.contract.info.query``), read in a subprocess (oslquery needs bpy's site, which this
    process, MaterialX's, keeps off its path): ``{"shaders": [...]}``."""
    code = ("import json, sys\n"
            "from rugakit.contract.info import query\n"
            "print(json.dumps({'shaders': [query(n) for n in sys.argv[1:]]}))\n")
    env = dict(os.environ, PYTHONPATH=os.path.join(REPO_ROOT, "tools") + os.pathsep + os.environ.get("PYTHONPATH", ""))
    proc = subprocess.run([sys.executable, "-c", code, *shaders], capture_output=True, text=True, env=env)
    if proc.returncode != 0:
        last = (proc.stderr.strip().splitlines() or ["unknown error"])[-1]
        raise RugaError(f"cannot read the shader interfaces: {last}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def _mx_port(p: dict[str, Any]) -> str:
    md = p["metadata"]
    if not p["output"] and p["name"] in GEOM_BINDINGS and md.get("lockgeom", 1) == 0:
        return GEOM_BINDINGS[p["name"]][0]
    t = MX_TYPES.get(p["type"])
    if t is None:
        raise RugaError(f"parameter '{p['name']}' has type {p['type']}, which has no MaterialX equivalent")
    return t


def body_header(name: str) -> str:
    """The include path of a shader's body (``ruga_wrinkles`` -> ``ruga/body/wrinkles.h``), checked."""
    rel = f"ruga/body/{name[len('ruga_'):] if name.startswith('ruga_') else name}.h"
    if not os.path.isfile(os.path.join(INCLUDE_DIR, rel)):
        raise RugaError(f"{name}: its body {os.path.join('include', rel)} (function {name}_shade) does not exist")
    return rel


def body_macro(name: str) -> str:
    """The macro that calls a shader's body from the parameters in scope (``ruga_wrinkles`` ->
    ``RUGA_WRINKLES_SHADE``)."""
    return f"{name.upper()}_SHADE"


def _osl_literal(t: str, v: Any) -> str:
    """An OSL constant of type t for a default value as oslquery reports it."""
    if t == "string":
        return json.dumps(str(v if v is not None else ""))
    if t == "int":
        return str(int(v or 0))
    if t == "float":
        return f"{float(v or 0.0):.9g}"
    vals = list(v) if isinstance(v, (list, tuple)) else [v or 0.0] * 3
    return f"{t}(" + ", ".join(f"{float(x):.9g}" for x in vals) + ")"


def function_source(info: dict[str, Any], glsl: bool = False) -> str:
    """The genosl function file for one shader (see the module doc): a wrapper over its body function. With
    ``glsl``, the same wrapper for genglsl (``rugakit.emit.glsl`` preprocesses it): it also takes the shading
    point and its normal (``position_in``, ``normal_in``, object space), which it sets P and N from, and
    ``bake_footprint_in`` (non-zero: the derivatives of a Cycles bake, ruga/glsl/prelude.h), and writes the
    connection flags as explicit ints (GLSL has no bool-to-int conversion). The shader's real-time inputs
    (contract.realtime.HOST_INPUTS) follow its own: in GLSL the textures are samplers of their own names, which the body
    macro passes on; OSL takes and ignores them."""
    name = info["name"]
    header = body_header(name)
    params = info["parameters"]
    names = {p["name"] for p in params if not p["output"]}
    args, locals_, copies = [], [], []
    for p in params:
        n, t, mt = p["name"], p["type"], _mx_port(p)
        gt = GENOSL_TYPES[mt]
        if p["output"]:
            args.append(f"output {gt} {n}_out")
            locals_.append(f"    {t} {n} = {_osl_literal(t, p['default'])};")
            copies.append(f"    {n}_out = {gt}({n});" if gt != t else f"    {n}_out = {n};")
        else:
            args.append(f"{gt} {n}_in")
            if mt == "vector2":
                locals_.append(f"    {t} {n} = {t}({n}_in.x, {n}_in.y, 0);")
            elif gt != t:
                locals_.append(f"    {t} {n} = {t}({n}_in);")
            else:
                locals_.append(f"    {t} {n} = {n}_in;")
    host = HOST_INPUTS.get(name, {})  # after the shader's inputs: GLSL samples the textures, OSL ignores them
    last = max((i for i, p in enumerate(params) if not p["output"]), default=-1) + 1
    args[last:last] = [(f"sampler2D {n}" if glsl else f"textureresource {n}_in") if kind == "filename"
                       else f"{GENOSL_TYPES[kind]} {n}_in" for n, (kind, _, _) in host.items()]
    locals_ += [f"    {GENOSL_TYPES[kind]} {n} = {n}_in;" for n, (kind, _, _) in host.items()
                if glsl and kind != "filename"]
    flag = "    int {n}_connected = int({e});" if glsl else "    int {n}_connected = {e};"
    flags = [flag.format(n=n, e=CONNECTION_FLAGS[n].format(v=n)) for n in CONNECTION_FLAGS if n in names]
    if glsl:
        at = last + len(host)  # after the inputs
        args[at:at] = ["vector position_in", "vector normal_in", "int bake_footprint_in"]
        locals_[:0] = ["    P = position_in;", "    N = normalize(normal_in);",
                       "    if (bake_footprint_in != 0)", "        ruga_bake_footprint();"]
    target = "genglsl" if glsl else "genosl"
    return (f"// Generated by tools/ruga mtlx from {name}.oso: do not edit.\n"
            f"// MaterialX {target} implementation of ND_{name}: a wrapper over {name}_shade() ({header}).\n"
            f"#include \"{header}\"\n\n"
            f"// Called by MaterialX: inputs in nodedef order, then the outputs.\n"
            f"void mx_{name}(" + ",\n        ".join(args) + ")\n{\n" + "\n".join(locals_ + flags) + "\n"
            f"    {body_macro(name)}();\n" + "\n".join(copies) + "\n}\n")


# ------------------------------------------------------------------------------------------- MaterialX
def _materialx(need_gen: bool) -> Any:
    try:
        import MaterialX as mx  # the PyPI wheel (with genosl) where installed: this process keeps bpy's site off
    except ImportError:
        mx = None
    if mx is not None and need_gen:
        try:
            from MaterialX import PyMaterialXGenOsl  # noqa: F401
            from MaterialX import PyMaterialXGenShader  # noqa: F401
        except ImportError:
            mx = None
    if mx is None and not need_gen:
        ensure_bpy_site()
        import MaterialX as mx  # bpy's own library: on the path once site.bpyenv puts bpy's site first
    if mx is None:
        raise RugaError("MaterialX code generation needs the PyPI 'MaterialX' wheel with genosl (bpy's embedded "
                        "MaterialX has none): re-run 'cmake -S . -B build' to install requirements/render.txt")
    return mx


def _value_string(mt: str, v: Any) -> str | None:
    if v is None:
        return None
    if mt in ("vector3", "color3", "vector2"):
        vals = list(v) if isinstance(v, (list, tuple)) else [v] * 3
        return ", ".join(f"{float(x):.9g}" for x in vals[: (2 if mt == "vector2" else 3)])
    if mt == "float":
        return f"{float(v):.9g}"
    if mt == "integer":
        return str(int(v))
    return str(v)


def _set_ui(port: Any, p: dict[str, Any], mt: str) -> None:
    md = p["metadata"]
    if md.get("label"):
        port.setAttribute("uiname", str(md["label"]))
    if md.get("help"):
        port.setDocString(str(md["help"]))
    if p["output"]:
        return
    if md.get("page"):
        port.setAttribute("uifolder", str(md["page"]).replace(".", "/"))
    for key, attr in (("min", "uimin"), ("max", "uimax"), ("slidermin", "uisoftmin"), ("slidermax", "uisoftmax")):
        if key in md and mt in ("float", "integer", "vector3", "color3"):
            port.setAttribute(attr, _value_string(mt, md[key]))
    if md.get("widget") in ("popup", "mapper") and md.get("options"):
        items = [o for o in str(md["options"]).split("|") if o]
        if md["widget"] == "mapper":
            port.setAttribute("enum", ",".join(o.rsplit(":", 1)[0] for o in items))
            port.setAttribute("enumvalues", ",".join(o.rsplit(":", 1)[-1] for o in items))
        else:
            port.setAttribute("enum", ",".join(items))
        port.setIsUniform(True)
    if mt == "string":
        port.setIsUniform(True)


def _add_host_inputs(nd: Any, name: str) -> None:
    """The shader's real-time inputs (contract.realtime.HOST_INPUTS) on its nodedef, after its own inputs, each in the
    page of its file parameter (contract.realtime.HOST_FOLDERS: "Map N/Real time", "Layering/Baked/Real time")."""
    for host, (kind, default, doc) in HOST_INPUTS.get(name, {}).items():
        port = nd.addInput(host, kind)
        port.setValueString(str(default))
        port.setIsUniform(True)
        port.setDocString(doc)
        port.setAttribute("uifolder", HOST_FOLDERS[name][host])


def _escape_attributes(xml: str) -> str:
    """MaterialX's writer leaves '<' and '>' raw inside attribute values (help texts such as "(<= 0)"): not
    well-formed XML for strict parsers. Escape them; MaterialX reads the entities back as the characters."""
    return re.sub(r'="([^"]*)"', lambda m: '="' + m.group(1).replace("<", "&lt;").replace(">", "&gt;") + '"', xml)


def build_library(data: dict[str, Any], out_dir: str) -> list[str]:
    """Write the library for the shaders in ``data`` (from :func:`load_interfaces`); return the files."""
    mx = _materialx(need_gen=False)
    lib = os.path.join(out_dir, LIBRARY)
    gen = os.path.join(lib, "genosl")
    os.makedirs(gen, exist_ok=True)
    defs, impls = mx.createDocument(), mx.createDocument()
    written = []
    files: dict[str, Any] = {}
    for info in data["shaders"]:
        name = info["name"]
        files[os.path.join(gen, f"mx_{name}.osl")] = function_source(info)
        nd = defs.addNodeDef(f"ND_{name}", "", name)
        for o in list(nd.getOutputs()):
            nd.removeOutput(o.getName())
        nd.setNodeGroup("procedural3d")
        nd.setVersionString("1.0")
        nd.setDefaultVersion(True)
        help_ = info["shader_metadata"].get("help")
        if help_:
            nd.setDocString(str(help_))
        inputs = {p["name"]: _mx_port(p) for p in info["parameters"] if not p["output"]}
        for p in info["parameters"]:
            mt = _mx_port(p)
            if p["output"]:
                port = nd.addOutput(p["name"], mt)
                through = PASS_THROUGH.get(p["name"])
                if through is not None and inputs.get(through) == mt:
                    port.setAttribute("defaultinput", through)
                if p.get("default_known", True) and _value_string(mt, p["default"]) is not None:
                    port.setAttribute("default", _value_string(mt, p["default"]))
            else:
                port = nd.addInput(p["name"], mt)
                bound = p["name"] in GEOM_BINDINGS and p["metadata"].get("lockgeom", 1) == 0
                if bound and GEOM_BINDINGS[p["name"]][1]:
                    port.setAttribute("defaultgeomprop", GEOM_BINDINGS[p["name"]][1])
                elif p.get("default_known", True) and _value_string(mt, p["default"]) is not None:
                    port.setValueString(_value_string(mt, p["default"]))
            _set_ui(port, p, mt)
        _add_host_inputs(nd, name)
        add_implementation(impls, name, f"ND_{name}", "genosl", "osl")

    files[os.path.join(lib, "ruga_defs.mtlx")] = defs
    files[os.path.join(gen, "ruga_genosl_impl.mtlx")] = impls
    files.update(build_glsl(mx, defs, data["shaders"], lib, lambda info: function_source(info, glsl=True)))
    for path, content in files.items():
        text = content if isinstance(content, str) else _escape_attributes(mx.writeToXmlString(content))
        os.makedirs(os.path.dirname(path), exist_ok=True)
        with atomic_output(path) as tmp:
            with open(tmp, "w", encoding="utf-8") as fh:
                fh.write(text)
        written.append(path)
    return written


def _no_pragma_once(text: str) -> str:
    """Drop ``#pragma once`` lines. ``tools/ruga oslc`` inlines every header into one file (each once), where
    the embedded OSL 1.14 compiler crashes (SIGSEGV) on a ``#pragma once`` — MaterialX's genosl headers have
    them. Without them the headers still go in once: the front end inlines each file a single time."""
    return re.sub(r"^[ \t]*#[ \t]*pragma[ \t]+once[ \t]*$", "// (#pragma once removed for tools/ruga oslc)",
                  text, flags=re.M)


def _validate_files(mx: Any, lib: str, libs: Any) -> list[str]:
    """Read and validate the library's two documents over the standard libraries; return report lines."""
    report = []
    for rel in ("ruga_defs.mtlx", os.path.join("genosl", "ruga_genosl_impl.mtlx")):
        path = os.path.join(lib, rel)
        doc = mx.createDocument()
        doc.importLibrary(libs)  # the standard libraries (UV0 and the stdlib types live there)
        try:
            mx.readFromXmlFile(doc, path)
        except Exception as exc:  # MaterialX raises its own ExceptionParseError
            raise RugaError(f"{path}: not readable MaterialX: {exc}") from None
        ok, msg = doc.validate()
        if not ok:
            raise RugaError(f"{path}: MaterialX validation failed: {msg.strip()}")
        report.append(f"valid: {path}")
    return report


def _layered_document(mx: Any, libs: Any, shaders: list[dict[str, Any]]) -> tuple[Any, list[tuple[Any, Any]]]:
    """A document using every node, layered like the beauty network (later shaders fed by earlier ones, in
    ``shaders``' order), the rest pose bound through a geompropvalue; returns it and its (node, interface) pairs."""
    doc = mx.createDocument()
    doc.importLibrary(libs)
    nodes: list[tuple[Any, Any]] = []
    rest = doc.addNode("geompropvalue", "rest_pose", "vector3")  # the standard binding of a named primvar
    rest.setInputValue("geomprop", REST_PRIMVAR)
    for info in shaders:
        nd = libs.getNodeDef(f"ND_{info['name']}")
        node = doc.addNodeInstance(nd, info["name"])
        if nd.getInput("Pref") is not None:
            node.addInput("Pref", "vector3").setConnectedNode(rest)
        if nodes:
            prev, prev_info = nodes[-1]
            prev_outputs = {p["name"] for p in prev_info["parameters"] if p["output"]}
            for inp, out in layer_connections([i.getName() for i in nd.getActiveInputs()], prev_outputs):
                node.addInput(inp, nd.getInput(inp).getType()).setConnectedNode(prev)
                node.getInput(inp).setOutputString(out)
        nodes.append((node, info))
    return doc, nodes


def _staged_genosl_include(mx: Any, search: Any, work: str) -> str | None:
    """A copy of MaterialX's genosl include folder without ``#pragma once`` (see _no_pragma_once), in ``work``."""
    found = None
    for folder in search.asString().split(mx.PATH_LIST_SEPARATOR):
        cand = os.path.join(folder, "libraries", "stdlib", "genosl", "include")
        if os.path.isdir(cand):
            found = cand
    if found is None:
        return None
    staged = os.path.join(work, "genosl_include")
    os.makedirs(staged, exist_ok=True)
    for f in os.listdir(found):
        with open(os.path.join(found, f), encoding="utf-8") as fh:
            text = fh.read()
        with open(os.path.join(staged, f), "w", encoding="utf-8") as fh:
            fh.write(_no_pragma_once(text))
    return staged


def _compile_generated(gen: Any, ctx: Any, node: Any, work: str, lib: str, genosl_include: str | None) -> str:
    """Generate the OSL shader of one node (all its outputs) and compile it with ``tools/ruga oslc``; return the
    report line."""
    shader_name = f"mx_{node.getName()}"
    try:
        shader = gen.generate(shader_name, node, ctx)
    except Exception as exc:
        raise RugaError(f"MaterialX genosl failed for {node.getName()}: {exc}") from None
    osl = os.path.join(work, shader_name + ".osl")
    with open(osl, "w", encoding="utf-8") as fh:
        fh.write(_no_pragma_once(shader.getSourceCode("pixel")))
    oso = os.path.join(work, shader_name + ".oso")
    includes = ["-I", genosl_include] if genosl_include else []
    includes += ["-I", INCLUDE_DIR, "-I", os.path.join(lib, "genosl")]
    proc = subprocess.run([RUGA_COMMAND, "oslc", *includes, "-o", oso, osl],
                          capture_output=True, text=True, env=dict(os.environ, RUGA_BUILD_DIR=build_dir()))
    if proc.returncode != 0:
        raise RugaError(f"generated {osl} does not compile: {proc.stderr.strip()}")
    return f"compiled: genosl shader for node {node.getName()} -> {os.path.basename(oso)}"


def check_library(out_dir: str, data: dict[str, Any], keep: str | None = None) -> list[str]:
    """Validate the library and compile the OSL MaterialX generates from it, and the GLSL (emit.glsl.check_glsl);
    return report lines."""
    mx = _materialx(need_gen=True)
    # the PyPI wheel's code generators, imported here: _materialx has checked that this MaterialX has them
    from MaterialX import PyMaterialXGenOsl as mx_gen_osl
    from MaterialX import PyMaterialXGenShader as mx_gen_shader

    lib = os.path.join(out_dir, LIBRARY)
    libs, search = ruga_materialx_libraries(mx)
    report = _validate_files(mx, lib, libs)
    mx.loadLibrary(mx.FilePath(os.path.join(lib, "ruga_defs.mtlx")), libs)
    mx.loadLibrary(mx.FilePath(os.path.join(lib, "genosl", "ruga_genosl_impl.mtlx")), libs)
    shaders = network_order(data["shaders"])
    names = [s["name"] for s in shaders]
    for n in names:
        nd = libs.getNodeDef(f"ND_{n}")
        if nd is None or nd.getImplementation("genosl") is None:
            raise RugaError(f"ND_{n} has no genosl implementation after loading the library")
    doc, nodes = _layered_document(mx, libs, shaders)
    ok, msg = doc.validate()
    if not ok:
        raise RugaError(f"a document using the Ruga nodes does not validate: {msg.strip()}")
    report.append(f"valid: document instancing {', '.join(names)}")
    gen = mx_gen_osl.OslShaderGenerator.create()
    ctx = mx_gen_shader.GenContext(gen)
    for folder in (search, mx.FilePath(os.path.join(lib, "genosl")), mx.FilePath(INCLUDE_DIR)):
        ctx.registerSourceCodeSearchPath(folder)
    ctx.getOptions().shaderInterfaceType = mx_gen_shader.ShaderInterfaceType.SHADER_INTERFACE_COMPLETE
    with contextlib.ExitStack() as stack:
        if keep:
            os.makedirs(keep, exist_ok=True)
            work = keep
        else:
            work = stack.enter_context(tempfile.TemporaryDirectory(prefix="ruga-mtlx-"))
        genosl_include = _staged_genosl_include(mx, search, work)
        # one shader per node, all its outputs (the last node pulls the whole layered network)
        report += [_compile_generated(gen, ctx, node, work, lib, genosl_include) for node, _info in nodes]
    glsl_shaders = [i for i in shaders if i["name"] in GLSL_SHADERS]  # network order, as the genosl network
    return report + check_glsl(lib, names, lambda mx_, libs_: _layered_document(mx_, libs_, glsl_shaders)) \
        + check_targets(lib, names)


def build_parser(p: argparse.ArgumentParser) -> argparse.ArgumentParser:
    p.description = ("Write MaterialX nodedefs with genosl implementations for the compiled shaders, genglsl for "
                     "those whose headers compile as GLSL (and check them).")
    p.add_argument("shaders", nargs="*", help="shader names or .oso paths (default: every shader built)")
    p.add_argument("--out", default=None, help="output folder (default: <build>/materialx)")
    p.add_argument("--check", action="store_true",
                   help="validate the documents, generate OSL with MaterialX genosl and compile it")
    p.add_argument("--keep", metavar="DIR", help="with --check: keep the generated OSL shaders in DIR")
    return p


def run(args: argparse.Namespace) -> int:
    shaders = args.shaders or available_shaders()
    if not shaders:
        raise RugaError("no shaders built yet: run 'cmake --build build'")
    out = os.path.abspath(args.out or os.path.join(build_dir(), "materialx"))
    data = load_interfaces(shaders)
    if args.check:
        _materialx(need_gen=True)  # fail early, before writing anything, when genosl is missing
    for path in build_library(data, out):
        print(f"wrote {path}")
    if args.check:
        for line in check_library(out, data, args.keep):
            print(line)
    return 0


def main(argv: list[str] | None = None) -> int:
    """``python -m rugakit.emit.mtlx`` (what ``tools/ruga mtlx`` runs)."""
    return module_main("mtlx", build_parser, run, argv)


if __name__ == "__main__":
    sys.exit(main())
