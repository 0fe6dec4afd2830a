# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""What a harness session renders through a camera: the USD camera (or a framing of the meshes), an output as data
(``ruga render``), and lit renders of the Ruga network into a Principled BSDF under studio lighting (the beauty
images of ``ruga render --beauty`` and the demo)."""

from __future__ import annotations

import glob
import math
import os
import tempfile
from typing import Any

import numpy as np

from ..contract.interface import COVERAGE, ShaderInterface
from ..contract.network import MATERIAL_SOCKETS
from ..contract.wiring import connect_principled, link_layers, set_principled
from ..io.atomic import atomic_output
from ..io.exr import read_exr
from ..site.bpyenv import bpy_package_dir
from ..site.errors import RugaError
from ..site.fdio import silenced
from .blendmesh import world_verts
from .process import check_interrupt
from .scriptnode import script_node

class ViewMixin:
    """A session's renders through a camera: data renders of one output and lit renders of the Ruga network
    (wrinkles -> microstructure) into a Principled BSDF under studio lighting."""

    def set_beauty(self, layers: list[tuple[ShaderInterface, dict[str, Any]]], material: dict[str, Any],
                   environment: str = "studio.exr", env_strength: float = 0.6, sun_strength: float = 2.5,
                   sun_direction: tuple[float, float, float] = (-0.5, 0.4, -0.75), b2r: bool = True) -> None:
        """Build the material: each layer a Script node (Pref/st bound), later layers fed by earlier ones
        through the network rules (contract.network.layer_connections), the last layer's bump_normal into the BSDF's Normal and, with ``b2r``, its
        roughness / anisotropy / aniso_direction into Roughness / Anisotropic (A / 0.9, docs/b2r.md) / Tangent."""
        mat, nt = self._fresh_material("ruga_beauty")
        previous = None
        for iface, params in layers:
            node = script_node(nt, iface.path, params, self.quiet, strict=False, rest_attribute=self.rest_attribute,
                               bind=self.bind, primvars=self.primvars)
            if previous is not None:
                link_layers(nt, previous, node)
            previous = node
        bsdf = nt.nodes.new("ShaderNodeBsdfPrincipled")
        try:
            set_principled(bsdf, material, MATERIAL_SOCKETS)
        except KeyError as exc:
            raise RugaError(str(exc.args[0])) from None
        if previous is not None:
            connect_principled(nt, previous, bsdf, b2r)
        out = nt.nodes.new("ShaderNodeOutputMaterial")
        out.target = "CYCLES"
        nt.links.new(bsdf.outputs["BSDF"], out.inputs["Surface"])
        self._assign(mat)
        for ob in self.objects:
            for poly in ob.data.polygons:
                poly.use_smooth = True
        self.material = mat
        self._set_lights(environment, env_strength, sun_strength, sun_direction)

    def _set_lights(self, environment: str, env_strength: float, sun_strength: float,
                    sun_direction: tuple[float, float, float]) -> None:
        """A studio HDRI bundled with Blender as the environment, and a warm key sun."""
        bpy = self.bpy
        world = bpy.data.worlds.new("ruga_world")
        world.use_nodes = True
        nt = world.node_tree
        nt.nodes.clear()
        bg = nt.nodes.new("ShaderNodeBackground")
        bg.inputs["Strength"].default_value = env_strength
        hits = glob.glob(os.path.join(bpy_package_dir(), "*", "datafiles", "studiolights", "world", environment))
        if hits and env_strength > 0:  # no environment: no texture in memory either
            env = nt.nodes.new("ShaderNodeTexEnvironment")
            env.image = bpy.data.images.load(hits[0])
            nt.links.new(env.outputs["Color"], bg.inputs["Color"])
        out = nt.nodes.new("ShaderNodeOutputWorld")
        nt.links.new(bg.outputs["Background"], out.inputs["Surface"])
        self.scene.world = world
        from mathutils import Vector  # Blender: loaded when a session starts

        ob = self.scene.objects.get("ruga_key")
        if ob is None:
            sun = bpy.data.lights.new("ruga_key", "SUN")
            sun.angle = 0.05
            sun.color = (1.0, 0.96, 0.9)
            ob = bpy.data.objects.new("ruga_key", sun)
            self.scene.collection.objects.link(ob)
        ob.data.energy = sun_strength
        # a sun shines along its local -Z: point that axis along the light's travel direction
        ob.rotation_euler = Vector(sun_direction).to_track_quat("-Z", "Y").to_euler()

    def look_at(self, eye: tuple[float, float, float], target: tuple[float, float, float], width: int,
                height: int, lens: float = 50.0) -> None:
        """A camera at `eye` looking at `target` (Z up)."""
        from mathutils import Vector  # Blender: loaded when a session starts

        self.set_camera(None, width, height)
        cam = self.scene.camera
        cam.location = eye
        direction = Vector(target) - Vector(eye)
        cam.rotation_euler = direction.to_track_quat("-Z", "Y").to_euler()
        cam.data.lens = lens
        dist = direction.length
        cam.data.clip_start, cam.data.clip_end = dist * 1e-3, dist * 100

    def render_beauty(self, path_png: str, width: int, height: int, spp: int = 16,
                      view: str = "AgX", denoise: bool = True, display: str = "sRGB") -> np.ndarray:
        """Render the lit image: a PNG through the OpenColorIO ``display`` and ``view`` (of the config Blender
        read, ``$OCIO`` or its own) and the scene-linear RGBA, returned."""
        bpy = self.bpy
        sc = self.scene
        sc.render.resolution_x, sc.render.resolution_y = width, height
        sc.cycles.samples = spp
        sc.cycles.pixel_filter_type = "BLACKMAN_HARRIS"
        sc.cycles.filter_width = 1.5
        sc.render.film_transparent = False
        sc.cycles.use_denoising = denoise
        if denoise:
            with silenced(self.quiet):  # choosing a denoiser probes the GPU libraries, which complain
                sc.cycles.denoiser = "OPENIMAGEDENOISE"
        sc.display_settings.display_device = display
        sc.view_settings.view_transform = view
        with silenced(self.quiet):
            bpy.ops.render.render(write_still=False)
        check_interrupt()
        result = bpy.data.images["Render Result"]

        with atomic_output(path_png) as tmp:
            sc.render.image_settings.file_format = "PNG"
            sc.render.image_settings.color_mode = "RGB"
            sc.render.image_settings.color_depth = "8"
            result.save_render(tmp, scene=sc)
        with tempfile.TemporaryDirectory(prefix="ruga-render-") as tmpd:
            exr = os.path.join(tmpd, "beauty.exr")
            sc.render.image_settings.file_format = "OPEN_EXR"
            sc.render.image_settings.color_depth = "32"
            result.save_render(exr, scene=sc)
            data = read_exr(exr)
        neutral_view(sc)
        sc.cycles.use_denoising = False
        return data

    def set_camera(self, camera: dict | None, width: int, height: int) -> None:
        """Use the USD camera (or frame the meshes' bounding box from +Z when there is none)."""
        bpy = self.bpy
        sc = self.scene
        sc.render.resolution_x, sc.render.resolution_y = width, height
        sc.render.resolution_percentage = 100
        cam_data = bpy.data.cameras.new("ruga_camera")
        cam = bpy.data.objects.new("ruga_camera", cam_data)
        sc.collection.objects.link(cam)
        sc.camera = cam
        sc.render.use_border = sc.render.use_crop_to_border = False
        if camera:
            m = np.asarray(camera["transform"], dtype=np.float64).T  # USD row vectors -> column vectors
            from mathutils import Matrix  # Blender: loaded when a session starts

            cam.matrix_world = Matrix([list(r) for r in m])  # a plain nested list would be read column-major
            # USD authors focal length and aperture in the same (arbitrary) unit: only their ratio matters
            focal = float(camera.get("focal_length") or 50.0)
            aperture = float(camera.get("horizontal_aperture") or 36.0)
            cam_data.sensor_fit = "HORIZONTAL"
            cam_data.sensor_width = 36.0
            cam_data.lens = 36.0 * focal / aperture
            if camera.get("projection") == "orthographic":  # apertures in tenths of a scene unit (UsdGeomCamera)
                cam_data.type, cam_data.ortho_scale = "ORTHO", aperture / 10.0
            near, far = camera.get("clipping_range") or (0.001, 1000.0)
            cam_data.clip_start, cam_data.clip_end = float(near), float(far)
        else:
            pts = np.concatenate([world_verts(ob) for ob in self.objects])
            lo, hi = pts.min(0), pts.max(0)
            centre, size = (lo + hi) / 2, float(np.max(hi - lo)) or 1.0
            cam_data.lens, cam_data.sensor_width = 50.0, 36.0
            dist = size * 1.2 * 50.0 / 36.0 + (hi[2] - lo[2])
            cam.location = (centre[0], centre[1], hi[2] + dist)
            cam.rotation_euler = (0.0, 0.0, 0.0)
            cam_data.clip_start, cam_data.clip_end = dist * 1e-3, dist * 10 + size * 10

    def frame_camera(self, fov: float | None = None, ortho: float | None = None,
                     crop: tuple[float, float, float, float] | None = None) -> None:
        """Adjust the current camera: ``fov`` a horizontal field of view in degrees (perspective), ``ortho`` an
        orthographic view ``ortho`` scene units wide, ``crop`` the region (x0, y0, x1, y1) of the frame, in
        fractions from the top-left corner, rendered at the full frame's pixel scale (the image is that region)."""
        cam, r = self.scene.camera.data, self.scene.render
        if fov is not None:
            cam.type, cam.sensor_fit = "PERSP", "HORIZONTAL"
            cam.lens = 0.5 * cam.sensor_width / math.tan(math.radians(fov) / 2)
        if ortho is not None:
            cam.type, cam.ortho_scale = "ORTHO", ortho
        if crop is not None:
            x0, y0, x1, y1 = crop
            r.use_border = r.use_crop_to_border = True
            r.border_min_x, r.border_max_x = x0, x1
            r.border_min_y, r.border_max_y = 1.0 - y1, 1.0 - y0  # Blender's border counts from the bottom

    def render_output(self, output: str, width: int, height: int, spp: int = 1) -> np.ndarray:
        """Render one output through the camera as data; return (H, W, C) float32, row 0 at the top."""
        bpy = self.bpy
        self._iface.check_output(output)
        self._route(output)
        sc = self.scene
        sc.cycles.samples = spp
        # data renders use a one-pixel box filter: each pixel is the mean of the output over its own area
        sc.cycles.pixel_filter_type = "BOX"
        sc.cycles.filter_width = 1.0
        sc.render.film_transparent = True
        sc.render.image_settings.file_format = "OPEN_EXR"
        sc.render.image_settings.color_depth = "32"
        with silenced(self.quiet):
            bpy.ops.render.render(write_still=False)
        check_interrupt()
        result = bpy.data.images["Render Result"]
        # Reading Render Result pixels needs a viewer node; save to a temp EXR and read it back instead.
        with tempfile.TemporaryDirectory(prefix="ruga-render-") as tmp:
            path = os.path.join(tmp, "r.exr")
            result.save_render(path, scene=sc)
            data = read_exr(path)
        chans = 1 if output == COVERAGE or self._iface.channels(output) == 1 else 3
        return np.ascontiguousarray(data[..., :chans])


def neutral_view(sc: Any) -> None:
    """Blender's Standard view (no tone mapping) for what is not a beauty image, or the config's Raw; a studio
    config ($OCIO) with neither keeps its default view (the EXRs are scene-linear whatever the view)."""
    for view in ("Standard", "Raw"):
        try:
            sc.view_settings.view_transform = view
            sc.view_settings.look = "None"
            return
        except TypeError:  # not a view of this config's display
            continue
