# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""Ruga for Blender: the Ruga OSL shaders as Script nodes wired to the rest pose and the UV map.

Operators (Shader Editor sidebar, tab "Ruga"; Object menu > Ruga in the 3D viewport):

- ``ruga.store_rest_pose``: store the rest pose as the point attribute ``Pref`` (from the Basis shape key /
  undeformed mesh, or from the current deformed pose);
- ``ruga.add_network``: add the Ruga Script nodes to the active material, bound to the rest pose (Attribute
  node) and the active UV map (UV Map node), later shaders fed by earlier ones, the bump normal and
  bump-to-roughness into the Principled BSDF if there is one;
- ``ruga.preset_material``: a one-click material for a preset of presets.json, wired exactly as
  ``tools/ruga render --beauty`` wires it (both use ``wiring.py``): bump normal into Normal, roughness,
  anisotropy / 0.9 and its direction into Roughness, Anisotropic and Tangent;
- ``ruga.relink_shaders``: point Ruga Script nodes at this installation's shaders (also done on file load).

The rest pose is read from the mesh attribute ``Pref`` when the mesh has it, else ``__Pref``/``pref``, else
Blender's ``rest_position`` (Object properties > Add Rest Position), else the name given in the operator.

Script nodes run in Cycles with Open Shading Language; the material operators switch the scene to it and leave
the device to you: Cycles runs OSL on the CPU and on OptiX (NVIDIA RTX) GPUs (a warning says so when the scene
renders on another GPU backend).
"""

bl_info = {  # legacy add-on installs (Blender < 4.2); Blender 4.2+ reads blender_manifest.toml
    "name": "Ruga Wrinkles",
    "author": "Ruga contributors",
    "version": (0, 1, 0),
    "blender": (4, 2, 0),
    "location": "Shader Editor > Sidebar > Ruga; 3D Viewport > Object > Ruga",
    "description": "OSL wrinkles and skin microstructure driven by mesh deformation (Cycles OSL)",
    "category": "Material",
}

import bpy
from bpy.app.handlers import persistent
from bpy.props import BoolProperty, EnumProperty, StringProperty

from . import core


REST_HELP = ("Mesh attribute holding the rest pose (empty: Pref if the mesh has it, else __Pref or pref, else "
             "Blender's rest_position when Add Rest Position is on)")
OSL_HELP = ("Switch the scene to Cycles with Open Shading Language; the device stays yours (OSL runs on the CPU "
            "and on OptiX GPUs)")


def _preset_items(self, context):
    try:
        items = [(k, k.capitalize(), v.get("description", "")) for k, v in sorted(core.presets().items())]
    except OSError:
        items = []
    _preset_items.cache = items or [("NONE", "No presets", "presets.json is missing")]
    return _preset_items.cache


class RUGA_OT_store_rest_pose(bpy.types.Operator):
    """Store the rest pose as a point attribute (Pref) that the Ruga shaders compare the deformed mesh with"""

    bl_idname = "ruga.store_rest_pose"
    bl_label = "Store Rest Pose"
    bl_options = {"REGISTER", "UNDO"}

    source: EnumProperty(
        name="Source",
        items=[("BASIS", "Basis / Undeformed", "The Basis shape key, or the mesh without its modifiers"),
               ("EVALUATED", "Current Pose", "The deformed positions at the current frame (same vertex count)")],
        default="BASIS")
    attribute: StringProperty(name="Attribute", default=core.REST_ATTRIBUTE)
    follow_subdivision: BoolProperty(
        name="Follow Subdivision", default=True,
        description="With a Subdivision Surface modifier, subdivide the rest pose the same way (a hidden rest "
                    "copy and a Geometry Nodes modifier), so the surface reads as unstrained at rest")

    @classmethod
    def poll(cls, context):
        return context.active_object is not None and context.active_object.type == "MESH"

    def execute(self, context):
        ob = context.active_object
        try:
            warnings = core.store_rest_pose(ob, self.source, self.attribute, context.evaluated_depsgraph_get(),
                                            self.follow_subdivision)
        except RuntimeError as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        for w in warnings:
            self.report({"WARNING"}, w)
        self.report({"INFO"}, f"{ob.name}: rest pose stored in '{self.attribute}' ({len(ob.data.vertices)} points)")
        return {"FINISHED"}


class RUGA_OT_add_network(bpy.types.Operator):
    """Add the Ruga Script nodes to the active material, bound to the rest pose and the active UV map"""

    bl_idname = "ruga.add_network"
    bl_label = "Add Ruga Nodes"
    bl_options = {"REGISTER", "UNDO"}

    connect_bsdf: BoolProperty(name="Connect to BSDF", default=True,
                               description="Link the bump normal into the Normal of the material's Principled BSDF")
    b2r: BoolProperty(name="Bump to Roughness", default=True,
                      description="Also link roughness, anisotropy and its direction into the Principled BSDF")
    rest_attribute: StringProperty(name="Rest Attribute", default="",
                                   description=REST_HELP)
    setup_render: BoolProperty(name="Use Cycles OSL", default=True, description=OSL_HELP)

    @classmethod
    def poll(cls, context):
        return context.active_object is not None and context.active_object.type == "MESH"

    def execute(self, context):
        ob = context.active_object
        mat = ob.active_material
        if mat is None:
            mat = bpy.data.materials.new("Ruga")
            ob.data.materials.append(mat)
        mat.use_nodes = True
        nt = mat.node_tree
        rest, warnings = core.resolve_rest(ob, self.rest_attribute, fallback="NONE")
        try:
            made = core.build_network(nt, core.active_uv_map(ob), rest_attribute=rest,
                                      primvars=core.wiring.primvar_attributes(ob))
        except (RuntimeError, OSError) as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        bsdf = next((n for n in nt.nodes if n.bl_idname == "ShaderNodeBsdfPrincipled"), None)
        last = core.last_layer(made)
        if self.connect_bsdf and bsdf is not None and last is not None:
            core.wiring.connect_principled(nt, last, bsdf, self.b2r)
        if self.setup_render:
            warnings += core.setup_cycles_osl(context.scene, context)
        for w in warnings:
            self.report({"WARNING"}, w)
        return {"FINISHED"}


class RUGA_OT_preset_material(bpy.types.Operator):
    """Create a Ruga material from a preset (wrinkles and microstructure into a Principled BSDF)"""

    bl_idname = "ruga.preset_material"
    bl_label = "Ruga Preset Material"
    bl_options = {"REGISTER", "UNDO"}

    preset: EnumProperty(name="Preset", items=_preset_items)
    setup_render: BoolProperty(name="Use Cycles OSL", default=True, description=OSL_HELP)
    rest_attribute: StringProperty(name="Rest Attribute", default="", description=REST_HELP)
    rest_fallback: EnumProperty(
        name="Without Rest Pose",
        items=[("STORE", "Store Pref", "Store the Basis shape key / undeformed mesh as the attribute Pref"),
               ("BLENDER", "Blender Rest Position", "Turn on the object's Add Rest Position (attribute "
                                                    "rest_position: the positions before shape keys and modifiers)"),
               ("NONE", "Nothing", "Bind Pref anyway (no strain until a rest pose is stored)")],
        default="STORE", description="What to do when the mesh has no rest-pose attribute")
    b2r: BoolProperty(name="Bump to Roughness", default=True,
                      description="Link roughness, anisotropy and its direction into the BSDF (as render --beauty)")
    maps: BoolProperty(name="Authored Wrinkle Maps", default=False,
                       description="Put ruga_wrinklemaps under the preset's layers: set its Map 1-4 files on the "
                                   "node; each map answers to the compression along its own direction")

    @classmethod
    def poll(cls, context):
        return context.active_object is not None and context.active_object.type == "MESH"

    def execute(self, context):
        ob = context.active_object
        try:
            rest, warnings = core.resolve_rest(ob, self.rest_attribute, self.rest_fallback)
            mat = core.preset_material(self.preset, ob, rest_attribute=rest, b2r=self.b2r, maps=self.maps)
        except (KeyError, RuntimeError, OSError) as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        if self.setup_render:
            warnings += core.setup_cycles_osl(context.scene, context)
        for w in warnings:
            self.report({"WARNING"}, w)
        self.report({"INFO"}, f"{ob.name}: material '{mat.name}', rest pose from '{rest}'")
        return {"FINISHED"}


class RUGA_OT_relink_shaders(bpy.types.Operator):
    """Point Ruga Script nodes at the shaders of this installation"""

    bl_idname = "ruga.relink_shaders"
    bl_label = "Relink Ruga Shaders"

    def execute(self, context):
        n = core.relink_shaders()
        self.report({"INFO"}, f"{n} Script node(s) relinked")
        return {"FINISHED"}


class RUGA_PT_shader_editor(bpy.types.Panel):
    bl_label = "Ruga"
    bl_space_type = "NODE_EDITOR"
    bl_region_type = "UI"
    bl_category = "Ruga"

    @classmethod
    def poll(cls, context):
        return context.space_data.tree_type == "ShaderNodeTree"

    def draw(self, context):
        col = self.layout.column(align=True)
        col.operator(RUGA_OT_store_rest_pose.bl_idname)
        col.operator(RUGA_OT_add_network.bl_idname)
        col.operator_menu_enum(RUGA_OT_preset_material.bl_idname, "preset", text="Preset Material")
        col.operator(RUGA_OT_relink_shaders.bl_idname)


class RUGA_MT_object(bpy.types.Menu):
    bl_label = "Ruga"
    bl_idname = "RUGA_MT_object"

    def draw(self, context):
        layout = self.layout
        layout.operator(RUGA_OT_store_rest_pose.bl_idname)
        layout.operator_menu_enum(RUGA_OT_preset_material.bl_idname, "preset", text="Preset Material")


def _object_menu(self, context):
    self.layout.menu(RUGA_MT_object.bl_idname)


@persistent
def _relink_on_load(*_args):
    core.relink_shaders()


CLASSES = (RUGA_OT_store_rest_pose, RUGA_OT_add_network, RUGA_OT_preset_material, RUGA_OT_relink_shaders,
           RUGA_PT_shader_editor, RUGA_MT_object)


def register():
    for cls in CLASSES:
        bpy.utils.register_class(cls)
    bpy.types.VIEW3D_MT_object.append(_object_menu)
    bpy.app.handlers.load_post.append(_relink_on_load)


def unregister():
    if _relink_on_load in bpy.app.handlers.load_post:
        bpy.app.handlers.load_post.remove(_relink_on_load)
    bpy.types.VIEW3D_MT_object.remove(_object_menu)
    for cls in reversed(CLASSES):
        bpy.utils.unregister_class(cls)
