# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""The shading harness (Ruga's testshade): Cycles, headless, CPU, OSL, driven through ``bpy``.

It wires a compiled shader the way a renderer would (the binding contract, for any shader):

- ``P`` is the deformed pose: the mesh is built from ``points`` at the requested frame;
- the rest pose is stored as a mesh attribute under the name the USD file gave it (``Pref``, ``__Pref``,
  ``pref`` or ``rest_position``) and reaches the shader one of three ways (``bind``): ``param``, an Attribute
  node into the ``Pref`` parameter (Cycles' equivalent of binding a primvar to a parameter); ``lookup``, the
  parameter left unbound and the shader finding the attribute with ``getattribute`` (Cycles only exports
  attributes some node requests, so a second, unused material slot holds an Attribute node of that name:
  what RenderMan and Arnold do without asking); ``none``, no rest pose at all;
- the mesh keeps its object-space points and the USD prim's transform becomes the object's transform, so
  ``P`` is world space and the attribute object space, as in a production scene;
- a parameter named ``st`` (point or vector; components 0 and 1) receives the UV map through a UV Map node.

Both arrive with derivatives, so ``Dx``/``Dy``/``filterwidth`` work. Each requested output is routed through an
Emission shader and baked (``bake``) or rendered (``render``) separately, because Cycles does not evaluate AOV
outputs under OSL. Everything here runs inside one process, so many bakes share one ``import bpy``.
"""

from __future__ import annotations

import os
import sys
from typing import Any

import numpy as np

from ..contract.interface import COVERAGE, ShaderInterface
from ..contract.wiring import PRIMVAR_INPUTS
from ..io.udim import udim_offset
from ..site.errors import RugaError
from ..site.fdio import silenced
from .blendmesh import blender_matrix, finite, set_strain, set_vectors, vectors_of, verts_of
from .process import check_interrupt, python_sigint
from .scriptnode import BINDINGS, script_node
from .views import ViewMixin, neutral_view

class Session(ViewMixin):
    """One Blender/Cycles session: build a scene from USD once, then bake or render any number of outputs.

    Blender has one global data state: creating a Session resets it, so one process uses one Session at a time
    (an older one's objects are gone)."""

    def __init__(self, threads: int = 0, quiet: bool = True) -> None:
        self.quiet = quiet
        with silenced(quiet):
            import bpy  # noqa: F401

        import bpy  # Blender: loaded when a session starts

        self.bpy = bpy
        with silenced(quiet):
            bpy.ops.wm.read_factory_settings(use_empty=True)
        self.scene = bpy.context.scene
        sc = self.scene
        sc.render.engine = "CYCLES"
        sc.cycles.device = "CPU"
        sc.cycles.shading_system = True  # OSL
        sc.cycles.use_denoising = False
        sc.cycles.use_adaptive_sampling = False
        sc.cycles.seed = 0
        if not threads:  # RUGA_THREADS: a default thread count for every session (0: all cores)
            try:
                threads = max(0, int(os.environ.get("RUGA_THREADS", "0") or 0))
            except ValueError:
                raise RugaError(f"RUGA_THREADS={os.environ['RUGA_THREADS']!r}: expected a number of threads") from None
        sc.render.threads_mode = "FIXED" if threads else "AUTO"
        if threads:
            sc.render.threads = threads
        neutral_view(sc)
        self.objects: list[Any] = []
        self.material = None
        self.bind = "param"
        self.rest_attribute = "Pref"
        self.primvars: tuple[str, ...] = ()  # primvar inputs every mesh stores (wiring.PRIMVAR_INPUTS)
        self._iface: ShaderInterface | None = None
        python_sigint()

    # ----------------------------------------------------------------------------------------- scene
    def load_stage(self, stage: Any, subdivision: str = "auto", subdiv_levels: int = 2, bind: str = "param",
                   rest_attribute: str | None = None) -> None:
        """Build Blender meshes from a :class:`rugakit.io.usdmesh.StageData` (``points`` = deformed pose, object
        space; each mesh's ``transform`` becomes its object's transform).

        The rest pose is stored as the attribute `rest_attribute` (default: the name of the USD primvar it
        came from) and reaches the shaders as `bind` says (:data:`BINDINGS`, module docstring).

        ``subdivision``: ``"auto"`` follows each mesh's ``subdivisionScheme`` (``catmullClark`` becomes a
        Catmull-Clark limit-approximating surface of ``subdiv_levels`` levels), ``"none"`` renders every mesh
        as its polygon cage. A subdivided mesh has its rest pose subdivided by the *same* scheme (a second,
        hidden cage carrying the rest points), so at the rest frame P and Pref agree exactly; interpolating
        Pref as a plain attribute would not follow Catmull-Clark smoothing and would read as false strain.
        """
        bpy = self.bpy
        if bind not in BINDINGS:
            raise RugaError(f"--bind {bind}: expected one of {', '.join(BINDINGS)}")
        names = {rest_attribute or md.rest_name for md in stage.meshes}
        if len(names) > 1:
            raise RugaError(f"the meshes store their rest pose under different names ({', '.join(sorted(names))}); "
                            "pass one rest attribute name")
        self.bind = bind
        self.rest_attribute = names.pop() if names else "Pref"

        self.primvars = tuple(n for n in PRIMVAR_INPUTS
                              if stage.meshes and all(n in md.masks or n in md.strain for md in stage.meshes))
        for ob in list(self.objects) + [c for pair in getattr(self, "_cages", []) for c in pair if c]:
            bpy.data.objects.remove(ob, do_unlink=True)
        self.objects, self._cages, self._levels = [], [], subdiv_levels
        for i, md in enumerate(stage.meshes):
            scheme = md.subdivision if subdivision == "auto" else "none"
            if scheme not in ("none", "bilinear", "catmullClark"):
                print(f"ruga: note: mesh {md.path}: subdivisionScheme '{scheme}' rendered as its cage", file=sys.stderr)
            if scheme != "catmullClark":
                me = self._cage_mesh(f"mesh{i}", md, md.points)
                set_vectors(me.attributes.new(self.rest_attribute, "FLOAT_VECTOR", "POINT"), md.rest)
                self._cages.append((None, None))
            else:
                cage_def = self._subdiv_cage(f"cage_def{i}", md, md.points)
                cage_rest = self._subdiv_cage(f"cage_rest{i}", md, md.rest)
                me = self._evaluated(cage_def)
                rest_me = self._evaluated(cage_rest)
                rest = verts_of(rest_me)
                bpy.data.meshes.remove(rest_me)
                set_vectors(me.attributes.new(self.rest_attribute, "FLOAT_VECTOR", "POINT"), rest)
                self._cages.append((cage_def, cage_rest))
            ob = bpy.data.objects.new(f"ruga_mesh{i}", me)
            ob.matrix_world = blender_matrix(md.transform)
            self.scene.collection.objects.link(ob)
            self.objects.append(ob)

    def _cage_mesh(self, name: str, md: Any, points: np.ndarray) -> Any:
        """A Blender mesh of the USD topology with ``points`` and the st UV map."""
        me = self.bpy.data.meshes.new(name)
        counts = np.asarray(md.face_counts, dtype=np.int64)
        indices = np.asarray(md.face_indices, dtype=np.int64)
        me.vertices.add(len(points))
        me.vertices.foreach_set("co", finite(points).astype(np.float32).ravel())
        me.loops.add(len(indices))
        me.loops.foreach_set("vertex_index", indices.astype(np.int32))
        me.polygons.add(len(counts))
        starts = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int32)
        me.polygons.foreach_set("loop_start", starts)
        me.polygons.foreach_set("loop_total", counts.astype(np.int32))
        uv = me.uv_layers.new(name="st")
        st = np.asarray(md.st, dtype=np.float64)[np.asarray(md.st_indices, dtype=np.int64)]
        uv.data.foreach_set("uv", np.nan_to_num(st).astype(np.float32).ravel())
        for mname, values in md.masks.items():  # painted masks: point attributes, subdivided like P
            me.attributes.new(mname, "FLOAT", "POINT").data.foreach_set("value", finite(values).astype(np.float32))
        set_strain(me, md)
        me.update(calc_edges=True)
        me.validate(verbose=False, clean_customdata=False)
        return me

    def _subdiv_cage(self, name: str, md: Any, points: np.ndarray) -> Any:
        """A hidden cage object with a Catmull-Clark modifier (evaluated, never rendered)."""
        ob = self.bpy.data.objects.new(name, self._cage_mesh(name, md, points))
        self.scene.collection.objects.link(ob)
        ob.hide_render = True
        mod = ob.modifiers.new("subdivision", "SUBSURF")
        mod.subdivision_type = "CATMULL_CLARK"
        mod.levels = mod.render_levels = self._levels
        mod.uv_smooth = "PRESERVE_BOUNDARIES"
        mod.boundary_smooth = "ALL"
        mod.use_limit_surface = True
        return ob

    def _evaluated(self, ob: Any) -> Any:
        """The subdivided mesh of a cage object (a new mesh datablock)."""
        dg = self.bpy.context.evaluated_depsgraph_get()
        dg.update()
        return self.bpy.data.meshes.new_from_object(ob.evaluated_get(dg), preserve_all_data_layers=True,
                                                    depsgraph=dg)

    def set_points(self, stage: Any) -> None:
        """Move the vertices to another frame's deformed pose (same topology; the rest pose stays)."""
        for ob, (cage_def, _), md in zip(self.objects, self._cages, stage.meshes):
            ob.matrix_world = blender_matrix(md.transform)
            target = cage_def if cage_def is not None else ob
            if len(md.points) != len(target.data.vertices):
                raise RugaError(f"mesh {md.path}: point count changes over time "
                                f"({len(target.data.vertices)} -> {len(md.points)})")
            target.data.vertices.foreach_set("co", finite(md.points).astype(np.float32).ravel())
            set_strain(target.data, md)
            target.data.update()
            if cage_def is not None:
                sub = self._evaluated(cage_def)
                ob.data.vertices.foreach_set("co", verts_of(sub).astype(np.float32).ravel())
                for name in md.strain:  # the subdivided strain, as P
                    set_vectors(ob.data.attributes[name], vectors_of(sub.attributes[name]))
                ob.data.update()
                self.bpy.data.meshes.remove(sub)

    # -------------------------------------------------------------------------------------- material
    def _fresh_material(self, name: str) -> tuple[Any, Any]:
        """Replace the session's material by an empty node-based one; returns (material, node tree)."""
        if self.material is not None:
            self.bpy.data.materials.remove(self.material)
        mat = self.bpy.data.materials.new(name)
        mat.use_nodes = True
        mat.node_tree.nodes.clear()
        return mat, mat.node_tree

    def set_shader(self, iface: ShaderInterface, params: dict[str, Any]) -> None:
        """(Re)build the material: Script node with Pref/st bound, parameters set, Emission output."""
        mat, nt = self._fresh_material("ruga_material")
        script = script_node(nt, iface.path, params, self.quiet, rest_attribute=self.rest_attribute, bind=self.bind,
                             primvars=self.primvars)
        self._finish_material(mat, nt, script, iface)

    def _finish_material(self, mat: Any, nt: Any, node: Any, iface: ShaderInterface) -> None:
        """Complete a bake material around `node` (whose outputs bake routes): an Emission into the Cycles
        output, the image node bake writes to as the active node; assign it and record what bake reads."""
        emission = nt.nodes.new("ShaderNodeEmission")
        emission.inputs["Strength"].default_value = 1.0
        out = nt.nodes.new("ShaderNodeOutputMaterial")
        out.target = "CYCLES"
        nt.links.new(emission.outputs["Emission"], out.inputs["Surface"])
        tex = nt.nodes.new("ShaderNodeTexImage")
        nt.nodes.active = tex  # the bake target
        self._assign(mat)
        self.material, self._script, self._emission, self._tex = mat, node, emission, tex
        self._iface = iface

    def _assign(self, mat: Any) -> None:
        """Give every mesh `mat`; with bind "lookup" add a second slot (no face uses it) whose Attribute node
        makes Cycles export the rest attribute, so the shader's getattribute finds it."""
        request = None
        if self.bind == "lookup":
            request = (self.bpy.data.materials.get(f"ruga_request_{self.rest_attribute}")
                       or self._request_material())
        for ob in self.objects:
            ob.data.materials.clear()
            ob.data.materials.append(mat)
            if request is not None:
                ob.data.materials.append(request)

    def _request_material(self) -> Any:
        mat = self.bpy.data.materials.new(f"ruga_request_{self.rest_attribute}")
        mat.use_nodes = True
        nt = mat.node_tree
        nt.nodes.clear()
        attr = nt.nodes.new("ShaderNodeAttribute")
        attr.attribute_type = "GEOMETRY"
        attr.attribute_name = self.rest_attribute
        emission = nt.nodes.new("ShaderNodeEmission")
        out = nt.nodes.new("ShaderNodeOutputMaterial")
        nt.links.new(attr.outputs["Color"], emission.inputs["Color"])
        nt.links.new(emission.outputs["Emission"], out.inputs["Surface"])
        return mat

    def _route(self, output: str | tuple[str, ...]) -> None:
        """Feed the Emission the bake reads: one output, or up to three float outputs as its x, y and z
        (a Combine XYZ node: each value passes unchanged)."""
        nt = self.material.node_tree
        for link in list(self._emission.inputs["Color"].links):
            nt.links.remove(link)
        if output == COVERAGE:
            self._emission.inputs["Color"].default_value = (1.0, 1.0, 1.0, 1.0)
        elif isinstance(output, tuple):
            combine = nt.nodes.get("ruga_pack") or nt.nodes.new("ShaderNodeCombineXYZ")
            combine.name = "ruga_pack"
            for sock, name in zip(combine.inputs, output):
                for link in list(sock.links):
                    nt.links.remove(link)
                nt.links.new(self._script.outputs[name], sock)
            for sock in list(combine.inputs)[len(output):]:
                for link in list(sock.links):
                    nt.links.remove(link)
            nt.links.new(combine.outputs["Vector"], self._emission.inputs["Color"])
        else:
            nt.links.new(self._script.outputs[output], self._emission.inputs["Color"])

    # ------------------------------------------------------------------------------------------ bake
    def _bake_uv(self, tile: int) -> None:
        """Make the UV map the bake rasterises the active one: st itself for tile 1001, else a copy of st shifted
        so the tile lands on [0, 1]^2 (the shaders keep reading the unshifted st through their UV Map node)."""
        du, dv = udim_offset(tile)
        for ob in self.objects:
            layers = ob.data.uv_layers
            if (du, dv) == (0, 0):
                layers.active = layers["st"]
                continue
            name = "ruga_bake_tile"
            lay = layers.get(name) or layers.new(name=name)
            n = len(ob.data.loops)
            uv = np.empty(n * 2, np.float32)
            layers["st"].data.foreach_get("uv", uv)
            uv = uv.reshape(-1, 2) - np.array([du, dv], np.float32)
            lay.data.foreach_set("uv", uv.ravel())
            layers.active = lay
            ob.data.uv_layers["st"].active_render = True

    def bake(self, output: str, width: int, height: int, tile: int = 1001) -> np.ndarray:
        """Bake one output over UV space (UDIM `tile`: 1001 is st in [0, 1]^2, 1002 the tile to its right,
        1011 the one above); return (H, W, C) float32, row 0 at the top (st.t = 1 - (r+.5)/H within the tile)."""
        self._iface.check_output(output)
        self._route(output)
        rgba = self._bake_rgba(output, width, height, tile)
        if output == COVERAGE:
            return np.ascontiguousarray(rgba[..., :1])
        covered = rgba[..., 3:4] > 0
        chans = 1 if self._iface.channels(output) == 1 else 3
        return np.ascontiguousarray(np.where(covered, rgba[..., :chans], 0.0))

    def bake_outputs(self, outputs: list[str], width: int, height: int, tile: int = 1001) -> dict[str, np.ndarray]:
        """Bake several outputs, the float ones three to a bake (as one vector's x, y, z: the values unchanged),
        the others one a bake: ``{output: (H, W, C) float32}``, what :meth:`bake` gives for each."""
        for output in outputs:
            self._iface.check_output(output)
        floats = [o for o in dict.fromkeys(outputs) if o != COVERAGE and self._iface.channels(o) == 1]
        baked = {o: self.bake(o, width, height, tile) for o in dict.fromkeys(outputs) if o not in floats}
        for k in range(0, len(floats), 3):
            group = tuple(floats[k:k + 3])
            self._route(group)
            rgba = self._bake_rgba(", ".join(group), width, height, tile)
            covered = rgba[..., 3:4] > 0
            for c, name in enumerate(group):
                baked[name] = np.ascontiguousarray(np.where(covered, rgba[..., c:c + 1], 0.0))
        return {o: baked[o] for o in outputs}

    def _bake_rgba(self, label: str, width: int, height: int, tile: int) -> np.ndarray:
        """Bake what the Emission is fed over UV space: (H, W, 4) float32, row 0 at the top."""
        bpy = self.bpy
        self._bake_uv(tile)
        sc = self.scene
        sc.cycles.samples = 1
        sc.render.bake.margin = 0
        sc.render.bake.use_clear = False
        sc.render.bake.target = "IMAGE_TEXTURES"
        img = bpy.data.images.new("ruga_bake", width, height, float_buffer=True, alpha=True)
        img.colorspace_settings.name = "Non-Color"
        img.pixels.foreach_set(np.zeros(width * height * 4, np.float32))
        self._tex.image = img
        bpy.context.view_layer.update()  # objects removed by an earlier load_stage leave stale entries
        for ob in bpy.context.view_layer.objects:
            if ob is not None:
                ob.select_set(False)
        for ob in self.objects:
            ob.select_set(True)
        bpy.context.view_layer.objects.active = self.objects[0]
        try:
            with silenced(self.quiet):
                bpy.ops.object.bake(type="EMIT", margin=0, use_clear=False)
            check_interrupt()
        except RuntimeError as exc:
            raise RugaError(f"bake of '{label}' failed: {str(exc).strip()}") from None
        buf = np.empty(width * height * 4, np.float32)
        img.pixels.foreach_get(buf)
        bpy.data.images.remove(img)
        return buf.reshape(height, width, 4)[::-1]  # Blender stores the bottom row first

    # ---------------------------------------------------------------------------------------- render
