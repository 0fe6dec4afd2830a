# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""``ruga bake --backend glsl``: the same bake contract as the OSL backend (UV-space outputs, 32-bit float EXRs
of the same names, channels and layout), drawn by MaterialX's GLSL renderer from the shader's genglsl node.

The geometry is the OSL backend's: a harness session builds the meshes (the same subdivision, the same rest
pose) and this module reads back each triangle corner's UV, world-space position and shading normal, and its
rest position (object space times the object's mean scale, the OSL binding's analysis space). A process of its
own (``rugakit.render.glsluv``, the PyPI MaterialX wheel) draws every output over UV space; this one writes the
EXRs, with the OSL backend's metadata and ``ruga:backend = glsl``.

The per-vertex primvars the OSL backend binds to the inputs of their names (the region masks and the per-vertex
strain, contract.wiring.PRIMVAR_INPUTS: every mesh's point attributes of those names) ride with the corners, each
triangle corner holding its vertex's value, and reach the inputs as vertex streams (glsluv), interpolated across
each triangle as Cycles interpolates the attributes.

The maps and masks ruga_wrinklemaps names by file, and ruga_microstructure's baked height (height_map), reach
their GLSL nodes as textures (map_textures): this process reads each file's full-resolution level with OpenImageIO
(EXR, .tx, PNG, ... as the OSL backend reads them), puts its channels into the node's real-time inputs
(contract.realtime.HOST_INPUTS: a map's first three channels, a bump-slopes map's last three, the mask's channel
the shader reads) and passes what OSL asks the texture system (the channel count, the direction the file records)
as their values; the drawing process binds them as 32-bit float textures.

Refused, saying so: --frames, --udim, --scheduler and --png, the coverage output, a map, mask or baked height
holding <UDIM> (one texture per map here), a missing file, a baked height of fewer than six channels (GLSL reads it
as a bump-slopes map only) and a texture by file name that has no real-time input.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from typing import Any

import numpy as np

from ..contract.realtime import HOST_INPUTS
from ..contract.wiring import MAP_ANGLE_ATTRIBUTE
from ..io.exr import write_exr
from ..io.usdmesh import read_stage
from ..site.errors import RugaError
from ..site.paths import REPO_ROOT, UDIM_TOKEN, build_dir
from .blendmesh import vectors_of, verts_of
from .glsluv import PRIMVAR_KEY
from .harness import Session
from .mapcheck import read_texture

#: the shaders whose map GLSL reads only as a bump-slopes texture (ruga_moments_lookup: six channels, the count
#: whose moments the OSL lookup decodes; a file of fewer is refused rather than dropped)
BUMP_SLOPES_ONLY = ("ruga_microstructure",)


def library_dir() -> str:
    """The MaterialX library the build writes (build/materialx/ruga)."""
    return os.path.join(build_dir(), "materialx", "ruga")


def check_glsl_job(shader: str, outputs: list[tuple[str, str]], options: dict[str, Any]) -> None:
    """Refuse what the GLSL backend does not do, before anything loads."""
    for flag, value in options.items():
        if value:
            raise RugaError(f"--backend glsl bakes one frame into one tile: {flag} is not supported with it")
    gen = os.path.join(library_dir(), "genglsl")
    if not os.path.isfile(os.path.join(gen, f"mx_{shader}.glsl")):
        have = sorted(f[3:-5] for f in os.listdir(gen) if f.startswith("mx_") and f.endswith(".glsl")) \
            if os.path.isdir(gen) else []
        raise RugaError(f"--backend glsl: {shader} has no genglsl implementation in {library_dir()} (GLSL "
                        f"implementations there: {', '.join(have) or 'none'}; run 'cmake --build build' to write "
                        "them)")
    for name, _ in outputs:
        if name == "coverage":
            raise RugaError("--backend glsl: the coverage output is not supported (uncovered pixels are 0)")


def _texture_file(name: str, value: str) -> np.ndarray:
    """The pixels of the file parameter ``name`` names, refusing a UDIM name (module doc)."""
    if UDIM_TOKEN in value:
        raise RugaError(f"--param {name}={value}: --backend glsl binds one texture per map, and a {UDIM_TOKEN} "
                        "name stands for several (the OSL backend reads UDIM maps)")
    if not os.path.isfile(value):
        raise RugaError(f"--param {name}={value}: no such file {value}")
    return read_texture(value, MAP_ANGLE_ATTRIBUTE)


def map_textures(shader: str, params: dict[str, Any]) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """The shader's values with each map and mask file it names (ruga_wrinklemaps' mapN and mapN_mask,
    ruga_microstructure's height_map: each file parameter with an ``<name>_image`` real-time input) replaced by its
    real-time inputs (module doc), and the textures to bind to them: (values, {input: (height, width, 3) float32})."""
    host = HOST_INPUTS.get(shader, {})
    values, textures = dict(params), {}
    for name in (k[:-len("_image")] for k in host if k.endswith("_image") and not k.endswith("_mask_image")):
        if params.get(name):
            pixels, angle = _texture_file(name, str(params[name]))
            if shader in BUMP_SLOPES_ONLY and pixels.shape[2] < 6:
                raise RugaError(f"--param {name}={params[name]}: {pixels.shape[2]} channels; --backend glsl reads "
                                f"{name} as a bump-slopes map (6 channels: tools/ruga b2r)")
            pad = np.zeros(pixels.shape[:2] + (max(0, 6 - pixels.shape[2]),), np.float32)
            channels = np.concatenate([pixels, pad], axis=2)
            facts = {f"{name}_channels": pixels.shape[2], f"{name}_angle_recorded": int(angle is not None),
                     f"{name}_recorded_angle": angle or 0.0}
            values.update({name: "", **{k: v for k, v in facts.items() if k in host}})
            textures[f"{name}_image"] = channels[..., :3]
            textures[f"{name}_image2"] = channels[..., 3:6]
        mask = f"{name}_mask"
        if params.get(mask):
            pixels, _ = _texture_file(mask, str(params[mask]))
            channel = min(max(int(params.get(f"{mask}_channel", 0)), 0), 3)  # as OSL's firstchannel: 0 past the last
            chosen = pixels[..., channel] if channel < pixels.shape[2] else np.zeros(pixels.shape[:2], np.float32)
            values.update({mask: "", f"{mask}_channel": 0, f"{name}_mask_bound": 1})
            textures[f"{mask}_image"] = np.repeat(chosen[..., None], 3, axis=2)
    return values, textures


def _point_values(me: Any, name: str) -> np.ndarray:
    """A point attribute of the mesh as (n_vertices, k) float64: a float attribute (k = 1) or a vector one (k = 3)."""
    attr = me.attributes.get(name)
    if attr is None or attr.domain != "POINT":
        raise RugaError(f"mesh {me.name}: no point attribute '{name}' to carry into the GLSL bake")
    if attr.data_type == "FLOAT_VECTOR":
        return vectors_of(attr)
    values = np.empty(len(attr.data), np.float32)
    attr.data.foreach_get("value", values)
    return values.astype(np.float64)[:, None]


def corner_arrays(session: Any) -> dict[str, np.ndarray]:
    """Every triangle corner of the session's meshes: ``uv`` (n, 2), ``p`` world position, ``n`` unit world
    normal and ``rest`` (the rest pose in analysis space), each (n, 3) float64, and each primvar the session binds
    (``session.primvars``) as ``primvar:<name>``, (n, 1) for a mask and (n, 3) for a strain vector."""
    parts: dict[str, list[np.ndarray]] = {k: [] for k in ("uv", "p", "n", "rest",
                                                          *(PRIMVAR_KEY + n for n in session.primvars))}
    for ob in session.objects:
        me = ob.data
        tris = np.empty(len(me.loop_triangles) * 3, np.int32)
        me.loop_triangles.foreach_get("loops", tris)
        loop_vert = np.empty(len(me.loops), np.int32)
        me.loops.foreach_get("vertex_index", loop_vert)
        uv = np.empty(len(me.loops) * 2, np.float32)
        me.uv_layers["st"].data.foreach_get("uv", uv)
        nrm = np.empty(len(me.loops) * 3, np.float32)
        me.corner_normals.foreach_get("vector", nrm)
        m = np.array(ob.matrix_world, dtype=np.float64)  # column vectors
        lin = m[:3, :3]
        scale = abs(np.linalg.det(lin)) ** (1.0 / 3.0) or 1.0
        corner_vert = loop_vert[tris]
        normals = nrm.reshape(-1, 3).astype(np.float64)[tris] @ np.linalg.inv(lin)  # inverse transpose, as rows
        normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-30)
        parts["uv"].append(uv.reshape(-1, 2).astype(np.float64)[tris])
        parts["p"].append(verts_of(me)[corner_vert] @ lin.T + m[:3, 3])
        parts["n"].append(normals)
        parts["rest"].append(_point_values(me, session.rest_attribute)[corner_vert] * scale)
        for name in session.primvars:
            parts[PRIMVAR_KEY + name].append(_point_values(me, name)[corner_vert])
    if not parts["uv"]:
        raise RugaError("the scene has no mesh to bake")
    return {k: np.concatenate(v) for k, v in parts.items()}


def draw(corners: dict[str, np.ndarray], shader: str, params: dict[str, Any], outputs: list[str],
         res: tuple[int, int], textures: dict[str, np.ndarray] | None = None) -> dict[str, np.ndarray]:
    """Run the drawing process (rugakit.render.glsluv) on the corners, ``textures`` (input -> (H, W, 3) pixels)
    bound; the outputs as (H, W, C) float32."""
    with tempfile.TemporaryDirectory(prefix="ruga-glsl-") as work:
        mesh, result, job_path, maps = (os.path.join(work, f) for f in ("mesh.npz", "result.npz", "job.json",
                                                                          "textures.npz"))
        np.savez(mesh, **corners)
        np.savez(maps, **(textures or {}))
        job = {"library": library_dir(), "shader": shader, "params": params, "outputs": outputs,
               "res": list(res), "mesh": mesh, "result": result, "textures": maps}
        with open(job_path, "w", encoding="utf-8") as fh:
            json.dump(job, fh)
        env = dict(os.environ, PYTHONPATH=os.path.join(REPO_ROOT, "tools"))
        proc = subprocess.run([sys.executable, "-m", "rugakit.render.glsluv", job_path], capture_output=True,
                              text=True, env=env)
        if proc.returncode != 0:
            last = (proc.stderr.strip().splitlines() or [f"exit status {proc.returncode}"])[-1]
            raise RugaError(f"the GLSL bake failed: {last}")
        with np.load(result) as baked:
            return {k: baked[k] for k in baked.files}


def bake_glsl(job: dict[str, Any], frame: float | None, meta: Any) -> list[str]:
    """The OSL backend's bake ``job`` (render.bake) through GLSL: the session's meshes, drawn, written as EXRs;
    ``meta(name)`` gives an output's metadata. Returns the paths written."""
    frame_, subdivision, levels, bind, rest_attribute = job["stage"]
    params, textures = map_textures(job["iface"].name, job["params"])
    session = Session(threads=job["threads"], quiet=not job["verbose"])
    session.load_stage(read_stage(job["scene"], frame_), subdivision, levels, bind, rest_attribute)
    corners = corner_arrays(session)
    params = {k: (list(v) if isinstance(v, tuple) else v) for k, v in params.items()}
    baked = draw(corners, job["iface"].name, params, [name for name, _ in job["outputs"]], job["res"], textures)
    written = []
    for name, path in job["outputs"]:
        write_exr(path, baked[name], {**meta(name), "ruga:backend": "glsl"})
        written.append(path)
    return written
