# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""The drawing half of ``ruga bake --backend glsl``: a shader's genglsl node drawn over UV space by MaterialX's
GLSL renderer, one output a draw, read back as float arrays.

``python -m rugakit.render.glsluv JOB.json`` runs in a process of its own (the PyPI MaterialX wheel, which has
the GLSL renderer, not bpy's): ``rugakit.render.glslbake`` writes the job (the shader, its values, the outputs,
the resolution, the MaterialX library and an .npz of the mesh's triangle corners) and reads back the .npz of
the outputs it names.

The mesh reaches MaterialX's GLSL renderer as a glTF file (its Python binding cannot fill a mesh's streams), the
one format it reads with enough streams; each triangle corner is its own vertex, so UV seams cost nothing. What
each stream carries:

    POSITION    (2u - 1, 2v - 1, Pref.y)   the UV layout, drawn by an identity camera whose projection zeroes z
    TEXCOORD_0  (u, v, Pref.z)             loaded without MaterialX's v flip
    COLOR_0     (P.x, P.y, P.z, Pref.x)    the deformed position (world space, as OSL's P)
    NORMAL      N                          the shading normal (world space, unit)
    COLOR_0_<name> (m, 0, 0) or (x, y, z)  one per primvar the harness binds (a region mask m, a strain
                                           vector: glslbake.corner_arrays), written in PRIMVAR_INPUTS' order

A primvar would reach a MaterialX node through a ``geompropvalue`` of its name (``ruga mtlx --check`` compiles
the nodes bound so), which reads the mesh stream ``i_geomprop_<name>``; MaterialX's glTF loader makes no such
stream, and reads one attribute of each semantic but COLOR: it takes every attribute whose name parses as colour
set 0 (cgltf reads the set's number with atoi, so ``COLOR_0_region`` is set 0) as the next colour stream,
``i_color_1``, ``i_color_2``, ... So each primvar rides in a colour stream of its own, read by ``geomcolor`` with
that index: the same values, interpolated across each triangle as a geomprop stream would be.

The bake document instances the internal node ND_<shader>_genglsl (emit.glsl), whose ``position`` and ``normal``
inputs take P and N from those streams, ``Pref`` reassembled from its three places and ``st`` from the texture
coordinate; every other input is bound to its value as a uniform (MaterialX writes uniform defaults into the
source with six decimals, so values are set exactly after linking); the job's textures (an .npz of pixels by input
name: ruga_wrinklemaps' maps, glslbake.map_textures) are bound to the filename inputs of their names as float
textures (site.glsl.GlslTarget.float_texture). Framebuffer row 0 is v = 0; the arrays are
flipped to the bake contract's row 0 at the top. Pixels no triangle covers are 0: the renderer clears to its
screen colour (which its Python binding cannot set), so a first draw of the constant 1 marks the pixels the mesh
covers, and the others are zeroed in every output. Blender's bake samples each
pixel 0.001 and 0.002 pixels past its centre (BLENDER_BAKE_OFFSET); the layout is shifted to sample the same UVs.
"""

from __future__ import annotations

import base64
import json
import os
import sys
from typing import Any

import numpy as np

from ..contract.wiring import PRIMVAR_INPUTS
from ..site.display import ruga_display
from ..site.errors import RugaError
from ..site.glsl import GlslTarget, image_array

#: MaterialX output type -> channels the bake keeps
CHANNELS = {"float": 1, "integer": 1, "vector3": 3, "color3": 3}
#: where Blender's bake samples a pixel, in pixels beyond its centre (u, v): it maps UVs to pixels as
#: uv * size - (0.5 + 0.001) and uv * size - (0.5 + 0.002), so the OSL backend's pixel holds the shader there
BLENDER_BAKE_OFFSET = (0.001, 0.002)
#: the key prefix of a primvar's corner array in the job's mesh (glslbake.corner_arrays)
PRIMVAR_KEY = "primvar:"


def primvar_streams(names: list[str] | tuple[str, ...]) -> dict[str, int]:
    """The colour set index each primvar is read from (module doc): 1, 2, ... in the order of PRIMVAR_INPUTS."""
    order = [n for n in PRIMVAR_INPUTS if n in names] + sorted(n for n in names if n not in PRIMVAR_INPUTS)
    return {name: i for i, name in enumerate(order, 1)}


def bake_streams(uv: np.ndarray, p: np.ndarray, n: np.ndarray, rest: np.ndarray, res: tuple[int, int],
                 primvars: dict[str, np.ndarray] | None = None) -> dict[str, np.ndarray]:
    """The glTF streams of a bake (module doc) for unshared triangle corners, with ``primvars`` (name -> (n, 1)
    or (n, 3) values) each in a colour stream of its own (primvar_streams' order); the layout is shifted by
    BLENDER_BAKE_OFFSET so that each pixel centre of a ``res`` image samples the UVs Blender's bake samples."""
    du, dv = BLENDER_BAKE_OFFSET[0] / res[0], BLENDER_BAKE_OFFSET[1] / res[1]
    streams = {
        "POSITION": np.column_stack([2.0 * (uv[:, 0] - du) - 1.0, 2.0 * (uv[:, 1] - dv) - 1.0, rest[:, 1]]),
        "TEXCOORD_0": np.column_stack([uv[:, 0], uv[:, 1], rest[:, 2]]),
        "COLOR_0": np.column_stack([p, rest[:, 0]]),
        "NORMAL": n,
    }
    primvars = primvars or {}
    for name in primvar_streams(list(primvars)):
        values = np.asarray(primvars[name], dtype=np.float64).reshape(len(uv), -1)
        if values.shape[1] not in (1, 3):
            raise RugaError(f"primvar {name}: {values.shape[1]} components per vertex (a float or a vector)")
        streams[f"COLOR_0_{name}"] = np.pad(values, ((0, 0), (0, 3 - values.shape[1])))
    return streams


def write_gltf(path: str, streams: dict[str, np.ndarray]) -> None:
    """One glTF 2.0 file (buffer inline) of one triangle list: each row of the streams (glTF attribute name ->
    (n, 2..4) array) one vertex, every three vertices a triangle."""
    count = len(next(iter(streams.values())))
    blob, views, accessors, attributes = b"", [], [], {}
    for i, (name, data) in enumerate(streams.items()):
        raw = np.ascontiguousarray(data, dtype=np.float32)
        views.append({"buffer": 0, "byteOffset": len(blob), "byteLength": raw.nbytes})
        acc = {"bufferView": i, "componentType": 5126, "count": count, "type": f"VEC{raw.shape[1]}"}
        if name == "POSITION":
            acc["min"], acc["max"] = raw.min(axis=0).tolist(), raw.max(axis=0).tolist()
        accessors.append(acc)
        attributes[name] = i
        blob += raw.tobytes()
    index = np.arange(count, dtype=np.uint32)
    views.append({"buffer": 0, "byteOffset": len(blob), "byteLength": index.nbytes})
    accessors.append({"bufferView": len(views) - 1, "componentType": 5125, "count": count, "type": "SCALAR"})
    blob += index.tobytes()
    gltf = {"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
            "meshes": [{"primitives": [{"attributes": attributes, "indices": len(accessors) - 1}]}],
            "buffers": [{"byteLength": len(blob),
                         "uri": "data:application/octet-stream;base64," + base64.b64encode(blob).decode()}],
            "bufferViews": views, "accessors": accessors}
    with open(path, "w", encoding="utf-8") as fh:
        json.dump(gltf, fh)


def _add_node(doc: Any, category: str, name: str, kind: str, **inputs: Any) -> Any:
    """A node of the bake document, each input a value or (a string naming one) an upstream node."""
    n = doc.addNode(category, name, kind)
    for k, v in inputs.items():
        if isinstance(v, str) and doc.getNode(v) is not None:
            n.addInput(k, doc.getNode(v).getType()).setConnectedNode(doc.getNode(v))
        else:
            n.setInputValue(k, v)
    return n


def _primvars(doc: Any, node: Any, nodedef: Any, names: list[str]) -> list[str]:
    """Connect each primvar that is an input of the node to its colour stream (module doc): a float input to the
    stream's first component, a vector input to its three. Returns the inputs connected."""
    bound = []
    for name, index in primvar_streams(names).items():
        port = nodedef.getInput(name)
        if port is None:
            continue
        _add_node(doc, "geomcolor", f"stream_{name}", "color3", index=index)
        if port.getType() == "float":
            _add_node(doc, "extract", f"primvar_{name}", "float", **{"in": f"stream_{name}", "index": 0})
        else:
            _add_node(doc, "convert", f"primvar_{name}", port.getType(), **{"in": f"stream_{name}"})
        node.addInput(name, port.getType()).setConnectedNode(doc.getNode(f"primvar_{name}"))
        bound.append(name)
    return bound


def _geometry(doc: Any, node: Any) -> None:
    """Connect the node's position, normal, Pref and st to the mesh streams (module doc)."""
    def add(category: str, name: str, kind: str, **inputs: Any) -> Any:  # a node of this document
        return _add_node(doc, category, name, kind, **inputs)

    add("geomcolor", "stream_color", "color4", index=0)
    add("position", "stream_position", "vector3", space="object")
    add("texcoord", "stream_uvw", "vector3", index=0)
    add("normal", "stream_normal", "vector3", space="object")
    for i, name in enumerate(("x", "y", "z")):
        add("extract", f"p_{name}", "float", **{"in": "stream_color", "index": i})
    add("extract", "rest_x", "float", **{"in": "stream_color", "index": 3})
    add("extract", "rest_y", "float", **{"in": "stream_position", "index": 2})
    add("extract", "rest_z", "float", **{"in": "stream_uvw", "index": 2})
    add("combine3", "p_def", "vector3", in1="p_x", in2="p_y", in3="p_z")
    add("combine3", "p_rest", "vector3", in1="rest_x", in2="rest_y", in3="rest_z")
    add("extract", "st_u", "float", **{"in": "stream_uvw", "index": 0})  # one texcoord node: a second of another
    add("extract", "st_v", "float", **{"in": "stream_uvw", "index": 1})  # type would redeclare the stream
    add("combine2", "stream_st", "vector2", in1="st_u", in2="st_v")
    for inp, src in (("position", "p_def"), ("normal", "stream_normal"), ("Pref", "p_rest"), ("st", "stream_st")):
        node.addInput(inp, doc.getNode(src).getType()).setConnectedNode(doc.getNode(src))


def _uniform_value(mx: Any, port: Any, value: Any) -> Any:
    """A MaterialX Value for an input's uniform, written with all of a float's digits: an enum string as its
    option index (as the generator makes it), an empty file name as 0 (a non-empty one is refused), numbers and
    vectors as their own type."""
    kind = port.getType()
    if kind == "string" and not port.getAttribute("enum"):
        if value:
            raise RugaError(f"{port.getName()} = {value!r}: a file name is read by the OSL backend only (the GLSL "
                            "implementation has no texture lookup by name); leave it empty with --backend glsl")
        return mx.Value.createValueFromStrings("0", "integer")
    if kind == "string":
        options = port.getAttribute("enum").split(",")
        if value not in options:
            raise RugaError(f"{port.getName()} = {value!r} is not one of {', '.join(options)}")
        return mx.Value.createValueFromStrings(str(options.index(value)), "integer")
    if kind == "integer":
        return mx.Value.createValueFromStrings(str(int(value)), "integer")
    if kind == "float":
        return mx.Value.createValueFromStrings(f"{float(value):.9g}", "float")
    if kind in ("vector3", "color3"):
        if hasattr(value, "asTuple"):  # a nodedef default: a MaterialX Vector3 / Color3
            value = value.asTuple()
        vals = list(value) if isinstance(value, (list, tuple)) else [float(value)] * 3
        return mx.Value.createValueFromStrings(", ".join(f"{float(x):.9g}" for x in vals), kind)
    raise RugaError(f"{port.getName()}: inputs of type {kind} cannot be set in the GLSL bake")


class UvBaker:
    """One shader's node drawn over UV space: a GLSL target, the mesh, and the document that instances it."""

    def __init__(self, job: dict[str, Any], gltf: str, primvars: list[str],
                 textures: dict[str, np.ndarray] | None = None) -> None:
        lib = job["library"]
        name = job["shader"]
        self.width, self.height = job["res"]
        self.target = GlslTarget(self.width, self.height, [os.path.join(lib, "ruga_defs.mtlx"),
                                                           os.path.join(lib, "genglsl", "ruga_genglsl_impl.mtlx")])
        self.target.add_source_path(os.path.join(lib, "genglsl"))
        m = self.target.m
        self.mx = m["mx"]
        renderer = self.target.renderer
        handler = renderer.getGeometryHandler()
        handler.addLoader(m["render"].CgltfLoader.create())
        if not handler.loadGeometry(self.mx.FilePath(gltf), True):  # True: MaterialX keeps v as written
            raise RugaError(f"MaterialX could not load the bake mesh {gltf}")
        camera = renderer.getCamera()
        flat = self.mx.Matrix44(1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1)  # z_clip = 0: Pref.y rides in z
        camera.setWorldMatrix(self.mx.Matrix44.IDENTITY)
        camera.setViewMatrix(self.mx.Matrix44.IDENTITY)
        camera.setProjectionMatrix(flat)
        self.nodedef = self.target.libs.getNodeDef(f"ND_{name}_genglsl")
        if self.nodedef is None:
            raise RugaError(f"{lib}: no ND_{name}_genglsl (the genglsl library of {name}): run the build")
        self.doc = self.mx.createDocument()
        self.doc.importLibrary(self.target.libs)
        self.node = self.doc.addNodeInstance(self.nodedef, name)
        _geometry(self.doc, self.node)
        for k in job["params"]:
            if self.nodedef.getInput(k) is None:
                raise RugaError(f"{name} has no input '{k}' in its genglsl nodedef")
        bound = {"Pref", "st", "position", "normal"}  # from the mesh streams (_geometry, _primvars)
        bound.update(_primvars(self.doc, self.node, self.nodedef, primvars))
        self._textures(textures, os.path.dirname(gltf))
        self.values = {i.getName(): job["params"].get(i.getName(), i.getValue()) for i in self.nodedef.getInputs()
                       if i.getName() not in bound and i.getType() != "filename"}
        self.values["bake_footprint"] = 1  # filter to the footprint a Cycles bake gives the OSL shader
        self.name = name

    def _textures(self, textures: dict[str, np.ndarray] | None, work: str) -> None:
        """Bind each texture (input name -> (H, W, 3) pixels, row 0 the top row) to its filename input as a float
        texture (site.glsl.GlslTarget.float_texture) written in ``work``; the others keep their empty names."""
        for name, pixels in (textures or {}).items():
            port = self.nodedef.getInput(name)
            if port is None or port.getType() != "filename":
                raise RugaError(f"{self.nodedef.getName()} has no texture input '{name}'")
            path = os.path.join(work, f"{name}.hdr")
            self.target.float_texture(path, pixels)
            self.node.setInputValue(name, path, "filename")

    def _draw(self, element: Any, label: str, channels: int) -> np.ndarray:
        """Compile ``element`` (an output of the bake document), set the uniforms, draw and read back (H, W,
        channels) float32, row 0 at the top."""
        self.target.compile(element, label)
        for k, v in self.values.items():
            self.target.renderer.updateUniform(f"{self.name}_{k}", _uniform_value(self.mx, self.nodedef.getInput(k), v))
        self.target.renderer.render()
        img = image_array(self.target.renderer.captureImage(None))
        return np.ascontiguousarray(img[::-1, :, :channels])

    def coverage(self) -> np.ndarray:
        """The pixels a triangle covers, (H, W) bool: a draw of the constant 1 against the screen colour."""
        one = self.doc.addNode("constant", "bake_coverage_one", "float")
        one.setInputValue("value", 1.0)
        out = self.doc.addOutput("bake_coverage", "float")
        out.setNodeName(one.getName())
        return np.abs(self._draw(out, "bake_coverage", 1)[..., 0] - 1.0) < 0.5

    def bake(self, output: str) -> np.ndarray:
        """One output as (H, W, C) float32, row 0 at the top (v = 1)."""
        port = self.nodedef.getOutput(output)
        if port is None or port.getType() not in CHANNELS:
            raise RugaError(f"{self.name} has no float or vector output '{output}' in GLSL")
        out = self.doc.getOutput(f"bake_{output}") or self.doc.addOutput(f"bake_{output}", port.getType())
        out.setNodeName(self.name)
        out.setOutputString(output)
        return self._draw(out, f"bake_{self.name}_{output}", CHANNELS[port.getType()])


def run_job(job_path: str) -> None:
    """Bake every output the job names into its result .npz (module doc)."""
    with open(job_path, encoding="utf-8") as fh:
        job = json.load(fh)
    mesh = np.load(job["mesh"])
    primvars = {k[len(PRIMVAR_KEY):]: mesh[k] for k in mesh.files if k.startswith(PRIMVAR_KEY)}
    gltf = os.path.join(os.path.dirname(job_path), "mesh.gltf")
    write_gltf(gltf, bake_streams(mesh["uv"], mesh["p"], mesh["n"], mesh["rest"], tuple(job["res"]), primvars))
    with np.load(job["textures"]) as maps:
        textures = {k: maps[k] for k in maps.files}
    with ruga_display():
        baker = UvBaker(job, gltf, list(primvars), textures)
        covered = baker.coverage()
        baked = {name: np.where(covered[..., None], baker.bake(name), np.float32(0)) for name in job["outputs"]}
    np.savez(job["result"], **baked)


def main(argv: list[str] | None = None) -> int:
    """``python -m rugakit.render.glsluv JOB.json``."""
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 1:
        print("usage: python -m rugakit.render.glsluv JOB.json", file=sys.stderr)
        return 2
    try:
        run_job(args[0])
    except RugaError as exc:
        print(f"rugakit.render.glsluv: error: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
