# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""Lit renders of a harness session: the Ruga network into a Principled BSDF under studio lighting, through a
camera (the beauty images of ``ruga render --beauty`` and the demo)."""

from __future__ import annotations

import glob
import os
import tempfile
from typing import Any

import numpy as np

from ..contract.interface import ShaderInterface
from ..contract.network import MATERIAL_SOCKETS
from ..contract.wiring import connect_principled, link_layers, set_principled
from ..io.atomic import atomic_output
from ..io.exr import read_exr
from ..site.bpyenv import bpy_package_dir
from ..site.errors import RugaError
from ..site.fdio import silenced
from .process import check_interrupt
from .scriptnode import script_node

class BeautyMixin:
    """Lit renders: the Ruga network (wrinkles -> microstructure) into a Principled BSDF, studio lighting."""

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
