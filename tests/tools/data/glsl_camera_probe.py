# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""Render a shader's public node through a camera, as a real-time viewer would: its genglsl nodegraph, whose
shading point and normal come from MaterialX's own position and normal nodes, with screen derivatives (no bake
footprint). The mesh's rest pose rides in its colour set, bound to Pref through geomcolor.

``python glsl_camera_probe.py LIBRARY MESH.npz OUT.json [SETUP.json]`` (MESH: triangle corners ``uv``, ``p``,
``n``, ``rest``; PYTHONPATH=tools, the PyPI MaterialX): OUT gets, per output, the values of the pixels the mesh
covers. SETUP (default: ruga_wrinkles' rest_binding, compression and height) names the ``shader``, its float
``outputs`` (``st.0`` and ``st.1``: the texture coordinate), ``inputs`` to set and ``textures`` to bind ({input:
an .npy of (H, W, 3) pixels}, as float textures)."""

from __future__ import annotations

import json
import os
import sys
import tempfile

import numpy as np

from rugakit.render.glsluv import write_gltf
from rugakit.site.display import ruga_display
from rugakit.site.glsl import GlslTarget, image_array

SETUP = {"shader": "ruga_wrinkles", "outputs": ["rest_binding", "compression", "height"], "inputs": {}, "textures": {}}


def _output(doc, node, name: str):
    """An output of the document: the node's float output ``name``, or the texture coordinate's component
    (``st.0``, ``st.1``)."""
    out = doc.addOutput(f"out_{name.replace('.', '_')}", "float")
    if name.startswith("st."):
        uv = doc.getNode("probe_st") or doc.addNode("texcoord", "probe_st", "vector2")
        part = doc.addNode("extract", f"probe_st_{name[3:]}", "float")
        part.addInput("in", "vector2").setConnectedNode(uv)
        part.setInputValue("index", int(name[3:]))
        out.setNodeName(part.getName())
        return out
    out.setNodeName(node.getName())
    out.setOutputString(name)
    return out


def main(lib: str, mesh_path: str, out_path: str, setup_path: str | None = None) -> None:
    setup = SETUP
    if setup_path:
        with open(setup_path, encoding="utf-8") as fh:
            setup = json.load(fh)
    shader = setup["shader"]
    mesh = np.load(mesh_path)
    p = mesh["p"] - mesh["p"].mean(axis=0)  # centred on the camera; a translation is no strain
    with tempfile.TemporaryDirectory() as work, ruga_display():
        gltf = os.path.join(work, "mesh.gltf")
        write_gltf(gltf, {"POSITION": p, "NORMAL": mesh["n"], "TEXCOORD_0": mesh["uv"], "COLOR_0": mesh["rest"]})
        target = GlslTarget(96, 96, [os.path.join(lib, "ruga_defs.mtlx"),
                                     os.path.join(lib, "genglsl", "ruga_genglsl_impl.mtlx")])
        target.add_source_path(os.path.join(lib, "genglsl"))
        mx, render = target.m["mx"], target.m["render"]
        handler = target.renderer.getGeometryHandler()
        handler.addLoader(render.CgltfLoader.create())
        assert handler.loadGeometry(mx.FilePath(gltf), True)
        half = 0.6 * float(np.abs(p[:, :2]).max())
        camera = target.renderer.getCamera()
        camera.setWorldMatrix(mx.Matrix44.IDENTITY)
        camera.setViewMatrix(mx.Matrix44.IDENTITY)
        camera.setProjectionMatrix(render.Camera.createOrthographicMatrix(-half, half, -half, half, -1.0, 1.0))
        doc = mx.createDocument()
        doc.importLibrary(target.libs)
        rest = doc.addNode("geomcolor", "rest", "color3")
        conv = doc.addNode("convert", "rest_vector", "vector3")
        conv.addInput("in", "color3").setConnectedNode(rest)
        nodedef = target.libs.getNodeDef(f"ND_{shader}")
        node = doc.addNodeInstance(nodedef, shader)
        node.addInput("Pref", "vector3").setConnectedNode(conv)
        for name, value in setup["inputs"].items():
            node.setInputValue(name, value, nodedef.getInput(name).getType())
        for name, pixels in setup["textures"].items():
            path = os.path.join(work, f"{name}.hdr")
            target.float_texture(path, np.load(pixels))
            node.setInputValue(name, path, "filename")
        result = {}
        for name in ["rest_binding"] + [o for o in setup["outputs"] if o != "rest_binding"]:
            out = _output(doc, node, name)
            target.compile(out, f"camera_{name.replace('.', '_')}")
            target.renderer.render()
            result[name] = image_array(target.renderer.captureImage(None))[..., 0]
        covered = result["rest_binding"] == 1.0
        with open(out_path, "w", encoding="utf-8") as fh:
            json.dump({k: v[covered].tolist() for k, v in result.items()}, fh)


if __name__ == "__main__":
    main(*sys.argv[1:])
