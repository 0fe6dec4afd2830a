# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""Render ruga_wrinkles' public node through a camera, as a real-time viewer would: its genglsl nodegraph, whose
shading point and normal come from MaterialX's own position and normal nodes, with screen derivatives (no bake
footprint). The mesh's rest pose rides in its colour set, bound to Pref through geomcolor.

``python glsl_camera_probe.py LIBRARY MESH.npz OUT.json`` (MESH: triangle corners ``uv``, ``p``, ``n``, ``rest``;
PYTHONPATH=tools, the PyPI MaterialX): OUT gets, per output, the values of the pixels the mesh covers."""

from __future__ import annotations

import json
import os
import sys
import tempfile

import numpy as np

from rugakit.render.glsluv import write_gltf
from rugakit.site.display import ruga_display
from rugakit.site.glsl import GlslTarget, image_array

OUTPUTS = ("rest_binding", "compression", "height")


def main(lib: str, mesh_path: str, out_path: str) -> None:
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
        node = doc.addNodeInstance(target.libs.getNodeDef("ND_ruga_wrinkles"), "ruga_wrinkles")
        node.addInput("Pref", "vector3").setConnectedNode(conv)
        result = {}
        for name in OUTPUTS:
            out = doc.addOutput(f"out_{name}", "float")
            out.setNodeName("ruga_wrinkles")
            out.setOutputString(name)
            target.compile(out, f"camera_{name}")
            target.renderer.render()
            result[name] = image_array(target.renderer.captureImage(None))[..., 0]
        covered = result["rest_binding"] == 1.0
        with open(out_path, "w", encoding="utf-8") as fh:
            json.dump({k: v[covered].tolist() for k, v in result.items()}, fh)


if __name__ == "__main__":
    main(*sys.argv[1:])
