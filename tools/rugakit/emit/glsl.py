# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""The genglsl half of ``ruga mtlx``: GLSL implementations of the Ruga nodedefs, compiled from the same OSL
headers as the shaders.

Written beside genosl (``<out>/ruga/genglsl/``)::

    ruga_genglsl_impl.mtlx   per shader in GLSL_SHADERS: the nodegraph NG_<name>_genglsl that implements
                             ND_<name> for target genglsl, the internal nodedef ND_<name>_genglsl it instances
                             and that nodedef's <implementation target="genglsl" file=... function=...>
    mx_<name>.glsl           the function, self-contained GLSL 4.00 (no #include)

The source is the genosl wrapper (``mtlx.function_source(info, glsl=True)``, passed in as ``wrapper``: OSL text over
the body's ``<NAME>_SHADE()`` macro) run through the C preprocessor (``cpp``) with ``ruga/glsl/prelude.h``
included first and ``RUGA_GLSL`` defined: the prelude maps OSL's types and builtins onto GLSL, so the headers in
include/ruga are the one source of both languages. Each header's expansion keeps an include guard (``#ifndef
RUGA_GLSL_ONCE_<path>``), so the function files of several nodes share one program (a network). The string
literals that survive are the shader names the bodies pass along for their warnings (dropped in GLSL); they become
0, the int a string parameter is in GLSL (MaterialX's generator turns an enum string into its index). A string
literal in a comparison would lose its meaning that way, and is refused; so is a header whose ruga_enum lists a
popup's options in another order than its metadata. An array's braced initializer (``float w[3] = { a, b, c };``,
which GLSL 4.00 lacks) becomes the array constructor (``float w[3] = float[3](a, b, c);``).

Why a nodegraph: GLSL has no P and N; MaterialX hands a GLSL function only its arguments. ND_<name> keeps the
shader's interface, and its genglsl nodegraph feeds the internal node, whose nodedef adds ``position``, ``normal``
and ``bake_footprint`` after ND_<name>'s inputs (this one left 0 by the nodegraph: screen derivatives), from
MaterialX's standard position and normal nodes in object space (the space the OSL binding compares P and the rest
pose in). The internal node's inputs all pass through from the graph's interface (``interfacename``).

GLSL has no texture lookup by file name either: a shader that reads files by name (ruga_wrinklemaps' maps and masks,
ruga_microstructure's baked height) takes its textures as ``filename`` inputs of their own, which GLSL samples, with
what OSL asks its texture system about each file as plain inputs beside them (contract.realtime.HOST_INPUTS: the
channel count, the direction the file records, whether a mask is bound). They are inputs of ND_<name> (after the
shader's, so a real-time host binds them on the public node; OSL reads the files by name and ignores them) and pass
through the nodegraph like the others.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from typing import Any, Callable

from ..contract.wiring import PRIMVAR_INPUTS
from ..site.display import ruga_display, ruga_gl_missing
from ..site.errors import RugaError
from ..site.glsl import GlslTarget
from ..site.paths import INCLUDE_DIR

#: the shaders whose bodies compile as GLSL (their headers keep to what ruga/glsl/prelude.h maps)
GLSL_SHADERS = ("ruga_wrinkles", "ruga_microstructure", "ruga_wrinklemaps")
PRELUDE = "ruga/glsl/prelude.h"
#: the internal node's inputs the nodegraph adds: name -> (MaterialX node, the space it is read in)
GEOMETRY_INPUTS = {"position": ("position", "object"), "normal": ("normal", "object")}
#: a string literal beside a comparison operator (refused: see the module doc)
_COMPARED_STRING = re.compile(r'(==|!=)\s*"|"\s*(==|!=)')
_STRING = re.compile(r'"(?:[^"\\\n]|\\.)*"')
#: an array declared with a braced initializer (``float w[3] = { ... };``), which GLSL 4.00 writes as a constructor
_ARRAY_INIT = re.compile(r"\b(\w+)\s+(\w+)\s*\[\s*(\d+)\s*\]\s*=\s*\{([^{};]*)\}\s*;")
#: a line marker of cpp's output: the file and the flags (1: entering it, 2: returning to it)
_LINE_MARKER = re.compile(r'^# \d+ "([^"]*)"((?: \d)*)\s*$')
#: a ruga_enum call (core/enum.h) in a header: its shader (a literal, or a variable for any shader), its
#: parameter and its five options
_ENUM_CALL = re.compile(r'ruga_enum\(\s*(\w+|"\w+")\s*,\s*"(\w+)"\s*,\s*[^,]+,\s*'
                        r'"([^"]*)"\s*,\s*"([^"]*)"\s*,\s*"([^"]*)"\s*,\s*"([^"]*)"\s*,\s*"([^"]*)"\s*\)')


def ruga_cpp() -> str:
    """The C preprocessor, with a clear error where there is none."""
    path = shutil.which("cpp")
    if path is None:
        raise RugaError("the GLSL implementations need the C preprocessor 'cpp' (Debian package cpp; "
                        "tools/install-gl-deps installs it)")
    return path


def _guard(path: str) -> str:
    """The GLSL include guard of a header's expansion: RUGA_GLSL_ONCE_ and its path under include/."""
    rel = os.path.relpath(path, INCLUDE_DIR)
    return "RUGA_GLSL_ONCE_" + re.sub(r"\W", "_", rel).upper()


def _guarded(expanded: str) -> str:
    """cpp's output with line markers -> the text with each header's expansion inside a GLSL include guard, so
    that two function files (each self-contained) can share one program: MaterialX pastes every node's file into
    the shader, and the second copy of a shared header is then skipped."""
    out, stack = [], []
    for line in expanded.splitlines():
        m = _LINE_MARKER.match(line)
        if m is None:
            out.append(line)
            continue
        path, flags = m[1], m[2].split()
        if "1" in flags and not path.startswith("<"):
            out += [f"#ifndef {_guard(path)}", f"#define {_guard(path)}"]
            stack.append(path)
        elif "2" in flags:
            while stack and stack[-1] != path:
                stack.pop()
                out.append("#endif")
    out += ["#endif"] * len(stack)
    return "\n".join(out) + "\n"


def preprocess(source: str, label: str) -> str:
    """OSL text over the Ruga headers -> GLSL: expand it with the prelude first (see the module doc), each header's
    expansion inside an include guard, check it and turn the surviving string literals into 0."""
    proc = subprocess.run([ruga_cpp(), "-undef", "-nostdinc", "-DRUGA_GLSL=1", "-I", INCLUDE_DIR,
                           "-include", PRELUDE, "-"], input=source, capture_output=True, text=True)
    if proc.returncode != 0:
        raise RugaError(f"{label}: the C preprocessor failed: {proc.stderr.strip()}")
    text = _guarded(proc.stdout)
    compared = _COMPARED_STRING.search(text)
    if compared:
        line = text[:compared.start()].count("\n") + 1
        raise RugaError(f"{label}: a string literal is compared on line {line} of the expanded GLSL "
                        f"('{text.splitlines()[line - 1].strip()}'): GLSL has no strings; parse it with ruga_enum")
    text = _STRING.sub("0", text)
    text = _ARRAY_INIT.sub(lambda m: f"{m[1]} {m[2]}[{m[3]}] = {m[1]}[{m[3]}]({m[4].strip()});", text)
    return "\n".join(line for line in text.splitlines() if line.strip()) + "\n"


def check_enum_orders(info: dict[str, Any]) -> None:
    """Every ruga_enum call in the headers that parses one of the shader's popup parameters lists its options in
    the order of the parameter's ``options`` metadata (core/enum.h's rule): in GLSL the parse is the option's
    index in that metadata, so another order would silently pick another option."""
    options = {p["name"]: [o.rsplit(":", 1)[0] for o in str(p["metadata"]["options"]).split("|") if o]
               for p in info["parameters"] if p["metadata"].get("widget") == "popup" and p["metadata"].get("options")}
    for root, _, files in os.walk(os.path.join(INCLUDE_DIR, "ruga")):
        for f in sorted(files):
            path = os.path.join(root, f)
            with open(path, encoding="utf-8") as fh:
                text = fh.read()
            for m in _ENUM_CALL.finditer(text):
                shader, param, listed = m[1].strip('"'), m[2], [o for o in m.groups()[2:] if o]
                if (not m[1].startswith('"') or shader == info["name"]) and param in options \
                        and listed != options[param]:
                    line = text[:m.start()].count("\n") + 1
                    raise RugaError(f"{os.path.relpath(path, INCLUDE_DIR)}:{line}: ruga_enum lists {param}'s options "
                                    f"as {'|'.join(listed)}, its metadata as {'|'.join(options[param])}: GLSL "
                                    "passes the metadata's index, so the two orders must agree")


def glsl_function(info: dict[str, Any], wrapper: Callable[[dict[str, Any]], str]) -> str:
    """The genglsl function file for one shader: its wrapper (OSL text), preprocessed into plain GLSL."""
    params = info["parameters"]
    flags = [p["output"] for p in params]
    if flags != sorted(flags):
        raise RugaError(f"{info['name']}: outputs are interleaved with inputs; the GLSL wrapper adds position "
                        "and normal after the last input")
    check_enum_orders(info)
    name = info["name"]
    head = (f"// Generated by tools/ruga mtlx from {name}.oso and include/ruga (cpp with {PRELUDE}): do not edit.\n"
            f"// MaterialX genglsl implementation of ND_{name}_genglsl, the node NG_{name}_genglsl instances.\n")
    return head + preprocess(wrapper(info), f"mx_{name}.glsl")


def add_implementation(doc: Any, name: str, nodedef: str, target: str, extension: str) -> Any:
    """<implementation name="IM_<name>_<target>" nodedef=... file="mx_<name>.<extension>" function="mx_<name>">,
    the form of every Ruga implementation (genosl and genglsl alike)."""
    im = doc.addImplementation(f"IM_{name}_{target}")
    im.setAttribute("nodedef", nodedef)
    im.setAttribute("file", f"mx_{name}.{extension}")
    im.setAttribute("function", f"mx_{name}")
    im.setAttribute("target", target)
    return im


def _internal_nodedef(doc: Any, nd: Any, name: str) -> Any:
    """ND_<name>_genglsl: ND_<name>'s inputs (with their values, enums and uniform flags), position, normal and
    bake_footprint, and its outputs."""
    internal = doc.addNodeDef(f"ND_{name}_genglsl", "", f"{name}_genglsl")
    for o in list(internal.getOutputs()):
        internal.removeOutput(o.getName())
    internal.setNodeGroup("procedural3d")
    internal.setDocString(f"Internal: the GLSL function of ND_{name}, with the shading point and normal as inputs.")
    for src in nd.getInputs():
        port = internal.addInput(src.getName(), src.getType())
        for attr in ("value", "enum", "enumvalues", "uniform", "defaultgeomprop"):
            if src.hasAttribute(attr):
                port.setAttribute(attr, src.getAttribute(attr))
    for g in GEOMETRY_INPUTS:
        internal.addInput(g, "vector3")
    internal.addInput("bake_footprint", "integer").setValue(0)  # 1: filter as a Cycles bake (glsl/prelude.h)
    for out in nd.getOutputs():
        internal.addOutput(out.getName(), out.getType())
    return internal


def _nodegraph(doc: Any, nd: Any, name: str) -> None:
    """NG_<name>_genglsl: ND_<name> for target genglsl, through the internal node."""
    graph = doc.addNodeGraph(f"NG_{name}_genglsl")
    graph.setAttribute("nodedef", f"ND_{name}")
    graph.setAttribute("target", "genglsl")
    body = graph.addNode(f"{name}_genglsl", "body", "multioutput")
    for src in nd.getInputs():
        inp = body.addInput(src.getName(), src.getType())
        inp.setInterfaceName(src.getName())
    for g, (category, space) in GEOMETRY_INPUTS.items():
        geo = graph.addNode(category, g, "vector3")
        geo.setInputValue("space", space)
        body.addInput(g, "vector3").setConnectedNode(geo)
    for out in nd.getOutputs():
        port = graph.addOutput(out.getName(), out.getType())
        port.setNodeName("body")
        port.setOutputString(out.getName())


def build_glsl(mx: Any, defs: Any, shaders: list[dict[str, Any]], lib: str,
               wrapper: Callable[[dict[str, Any]], str]) -> dict[str, Any]:
    """The genglsl documents and function files for the shaders in GLSL_SHADERS: ``{path: text or Document}``
    for the caller to write (``defs``: the document holding the ND_<name> nodedefs; ``wrapper``: a shader's
    wrapper source)."""
    gen = os.path.join(lib, "genglsl")
    impls = mx.createDocument()
    files: dict[str, Any] = {}
    if shutil.which("cpp") is None:
        print("ruga mtlx: note: no C preprocessor 'cpp' (Debian package cpp): the genglsl implementations are not "
              "written", file=sys.stderr)
        return files
    for info in shaders:
        name = info["name"]
        if name not in GLSL_SHADERS:
            continue
        nd = defs.getNodeDef(f"ND_{name}")
        _internal_nodedef(impls, nd, name)
        add_implementation(impls, name, f"ND_{name}_genglsl", "genglsl", "glsl")
        _nodegraph(impls, nd, name)
        files[os.path.join(gen, f"mx_{name}.glsl")] = glsl_function(info, wrapper)
    if files:
        files[os.path.join(gen, "ruga_genglsl_impl.mtlx")] = impls
    return files


def node_output(mx: Any, libs: Any, name: str) -> tuple[Any, Any, list[str]]:
    """A document instancing one GLSL node, its rest pose bound through a geompropvalue of the primvar Pref (as
    ``ruga mtlx --check`` binds it for genosl) and each per-vertex primvar input (the region masks, the per-vertex
    strain: contract.wiring.PRIMVAR_INPUTS) through a geompropvalue of its own name, as a viewer binds a mesh's
    primvars, and an <output> of its height, what the generator is given: (document, output, the primvars
    bound). The caller keeps the document: an element does not keep its document alive."""
    doc = mx.createDocument()
    doc.importLibrary(libs)
    nd = libs.getNodeDef(f"ND_{name}")
    node = doc.addNodeInstance(nd, name)
    bound = [p for p in ("Pref", *PRIMVAR_INPUTS) if nd.getInput(p) is not None]
    for primvar in bound:
        kind = nd.getInput(primvar).getType()
        prop = doc.addNode("geompropvalue", f"primvar_{primvar}", kind)
        prop.setInputValue("geomprop", primvar)
        node.addInput(primvar, kind).setConnectedNode(prop)
    ok, msg = doc.validate()
    if not ok:
        raise RugaError(f"a document using {name} does not validate: {msg.strip()}")
    out = doc.addOutput(f"{name}_height", "float")
    out.setNodeName(name)
    out.setOutputString("height")
    return doc, out, bound


def _check_network(target: Any, network: Callable[[Any, Any], tuple[Any, list[tuple[Any, Any]]]],
                   names: list[str]) -> str:
    """The GLSL nodes layered as a beauty network (``network(mx, libs)``: the document and its (node, interface)
    pairs, later nodes fed by earlier ones through contract.network's links), the last node's height generated,
    compiled and linked: the report line. Its GLSL must call every node's function."""
    doc, nodes = network(target.m["mx"], target.libs)
    ok, msg = doc.validate()
    if not ok:
        raise RugaError(f"the GLSL network document ({' -> '.join(names)}) does not validate: {msg.strip()}")
    last = nodes[-1][0]
    out = doc.addOutput("network_height", "float")
    out.setNodeName(last.getName())
    out.setOutputString("height")
    code = target.compile(out, "ruga_network_glsl").getSourceCode("pixel")
    missing = [n for n in names if f"mx_{n}(" not in code]
    if missing:
        raise RugaError(f"the GLSL of the network does not call {', '.join(missing)}: the links were not followed")
    return f"compiled: genglsl network {' -> '.join(names)} (GLSL 4.00, linked)"


def check_glsl(lib: str, names: list[str],
               network: Callable[[Any, Any], tuple[Any, list[tuple[Any, Any]]]] | None = None) -> list[str]:
    """Validate the genglsl document over the standard libraries and ND_<name>, generate GLSL for each GLSL
    node with MaterialX's GlslShaderGenerator and compile and link it (an OpenGL context: Mesa under Xvfb where no
    display is set), and, given ``network`` (see _check_network) and more than one GLSL node, the nodes layered;
    return report lines. Without OpenGL the compile is skipped, saying why."""
    glsl_names = [n for n in names if n in GLSL_SHADERS]
    if not glsl_names:
        return []
    impl = os.path.join(lib, "genglsl", "ruga_genglsl_impl.mtlx")
    if not os.path.isfile(impl):
        return [f"skipped: compiling the genglsl shaders (no {impl}: no C preprocessor wrote it)"]
    missing = ruga_gl_missing()
    report = []
    if missing:
        return [f"skipped: compiling the genglsl shaders (no OpenGL here: {missing})"]
    with ruga_display():
        target = GlslTarget(8, 8, [os.path.join(lib, "ruga_defs.mtlx"), impl])
        target.add_source_path(os.path.join(lib, "genglsl"))
        ok, msg = target.libs.validate()
        if not ok:
            raise RugaError(f"{impl}: MaterialX validation failed over the standard libraries: {msg.strip()}")
        report.append(f"valid: {impl}")
        for name in glsl_names:
            nd = target.libs.getNodeDef(f"ND_{name}")
            graph = nd.getImplementation("genglsl") if nd is not None else None
            if graph is None or not graph.isA(target.m["mx"].NodeGraph):
                raise RugaError(f"ND_{name} has no genglsl nodegraph after loading {impl}")
            doc, out, bound = node_output(target.m["mx"], target.libs, name)
            code = target.compile(out, f"mx_{name}_glsl").getSourceCode("vertex")
            unread = [p for p in bound if f"i_geomprop_{p}" not in code]
            if unread:
                raise RugaError(f"the GLSL of {name} reads no vertex stream for the primvars {', '.join(unread)}")
            report.append(f"compiled: genglsl shader for node {name} (GLSL 4.00, linked; primvars bound as "
                          f"geomprops: {', '.join(bound)})")
        if network is not None and len(glsl_names) > 1:
            report.append(_check_network(target, network, glsl_names))
    return report
