# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""What the operators do, without any UI: the rest pose, the Script-node network, preset materials.

The add-on ships the compiled shaders (``shaders/*.oso``), ``presets.json`` and ``network.json`` (the layering
order of the shaders), written by ``tools/ruga addon``, and two of rugakit's own modules as they are:
``network.py``, the network rules (``tools/rugakit/contract/network.py``: which input of a later shader takes
which output of an earlier one, ``layer_connections``, and the Principled BSDF socket of each preset
``material`` key), and ``wiring.py``, the module the harness's ``render --beauty`` wires with
(``tools/rugakit/contract/wiring.py``): so a preset material is
wired exactly as the beauty render (bump normal and bump-to-roughness). Nothing here names a shader
parameter: sockets come from the .oso files (Cycles' ``update_script_node``), values from presets.json.

The rest pose: Cycles hands a mesh attribute to a shader only when a node of the material requests it (the
shaders' own ``getattribute`` fallback sees nothing otherwise), so an Attribute node names it: ``Pref`` when the
mesh has it, else ``__Pref``/``pref``, else Blender's ``rest_position`` (Object > Add Rest Position), else
whatever name the user gives.
"""

from __future__ import annotations

import json
import os

import bpy

from . import network as rules
from . import wiring

ADDON_DIR = os.path.dirname(os.path.abspath(__file__))
SHADER_DIR = os.path.join(ADDON_DIR, "shaders")
REST_ATTRIBUTE = "Pref"


def _json(name: str) -> dict:
    with open(os.path.join(ADDON_DIR, name), encoding="utf-8") as fh:
        return json.load(fh)


def network() -> dict:
    """``{"order": [...]}``: the shipped shaders in layering order."""
    return _json("network.json")


def presets() -> dict:
    return _json("presets.json")["presets"]


#: shipped layers a network gets only on request: the authored wrinkle maps need maps to blend
OPT_IN = ("ruga_wrinklemaps",)


def shader_names() -> list[str]:
    """The shipped shaders, in layering order (then any others by name)."""
    found = sorted(f[:-4] for f in os.listdir(SHADER_DIR) if f.endswith(".oso"))
    order = [n for n in network().get("order", []) if n in found]
    return order + [n for n in found if n not in order]


def shader_path(name: str) -> str:
    return os.path.join(SHADER_DIR, name + ".oso")


# ------------------------------------------------------------------------------------------ rest pose
def rest_positions(ob: bpy.types.Object, source: str, depsgraph=None) -> list[float]:
    """Flat xyz list of the rest pose. ``BASIS``: the reference shape key, or the mesh's own vertices (the
    undeformed mesh under armature/lattice modifiers). ``EVALUATED``: the current deformed positions (shape
    keys and modifiers at the current frame), for meshes whose rest is a frame of a cache."""
    me = ob.data
    n = len(me.vertices)
    co = [0.0] * (3 * n)
    if source == "BASIS":
        keys = me.shape_keys
        if keys is not None and keys.reference_key is not None:
            keys.reference_key.data.foreach_get("co", co)
        else:
            me.vertices.foreach_get("co", co)
        return co
    if source != "EVALUATED":
        raise ValueError(f"unknown rest source {source!r}")
    dg = depsgraph or bpy.context.evaluated_depsgraph_get()
    ev = ob.evaluated_get(dg)
    tmp = ev.to_mesh()
    try:
        if len(tmp.vertices) != n:
            raise RuntimeError(f"the evaluated mesh has {len(tmp.vertices)} vertices, the mesh {n}: a modifier "
                               "changes the topology; use the Basis source or disable it while storing")
        tmp.vertices.foreach_get("co", co)
    finally:
        ev.to_mesh_clear()
    return co


def _subsurf_modifiers(ob: bpy.types.Object) -> list:
    return [m for m in ob.modifiers if m.type == "SUBSURF"]


def store_rest_pose(ob: bpy.types.Object, source: str = "BASIS", name: str = REST_ATTRIBUTE,
                    depsgraph=None, follow_subdivision: bool = True) -> list[str]:
    """Write the rest pose into a point attribute ``name`` (float vector); returns warnings.

    A Subdivision Surface modifier smooths the positions but interpolates other point attributes linearly, so a
    plain rest attribute would disagree with the subdivided surface even at rest (false strain). With
    ``follow_subdivision`` (and such a modifier), the rest pose is subdivided the same way instead: see
    :func:`subdivided_rest_pose`."""
    co = rest_positions(ob, source, depsgraph)
    me = ob.data
    old = me.attributes.get(name)
    if old is not None:
        me.attributes.remove(old)
    attr = me.attributes.new(name, "FLOAT_VECTOR", "POINT")
    attr.data.foreach_set("vector", co)
    me.update()
    warnings = []
    if _subsurf_modifiers(ob):
        if follow_subdivision:
            subdivided_rest_pose(ob, co, name)
        else:
            warnings.append("a Subdivision Surface modifier interpolates the rest attribute linearly while it "
                            "smooths the deformed surface: expect some strain (and wrinkles) at rest")
    else:
        remove_subdivided_rest_pose(ob)
    return warnings


def _rest_names(ob: bpy.types.Object) -> tuple[str, str, str]:
    return f"{ob.name}.ruga_rest", f"Ruga Rest Pose ({ob.name})", "Ruga Rest Pose"


def remove_subdivided_rest_pose(ob: bpy.types.Object) -> None:
    obj_name, group_name, mod_name = _rest_names(ob)
    mod = ob.modifiers.get(mod_name)
    if mod is not None:
        ob.modifiers.remove(mod)
    rest = bpy.data.objects.get(obj_name)
    if rest is not None:
        me = rest.data
        bpy.data.objects.remove(rest, do_unlink=True)
        if me is not None and me.users == 0:
            bpy.data.meshes.remove(me)
    ng = bpy.data.node_groups.get(group_name)
    if ng is not None and ng.users == 0:
        bpy.data.node_groups.remove(ng)


def subdivided_rest_pose(ob: bpy.types.Object, co: list[float], name: str = REST_ATTRIBUTE) -> bpy.types.Object:
    """Subdivide the rest pose with the object's own Subdivision Surface settings: a hidden copy of the mesh
    at rest (``<object>.ruga_rest``) carries copies of those modifiers, and a Geometry Nodes modifier at the end
    of the object's stack stores its subdivided points, vertex for vertex, as the attribute ``name``. At the
    rest pose, P and Pref then agree exactly (the harness does the same with a second cage)."""
    remove_subdivided_rest_pose(ob)
    obj_name, group_name, mod_name = _rest_names(ob)
    me = ob.data.copy()
    me.name = obj_name
    rest = bpy.data.objects.new(obj_name, me)
    for coll in ob.users_collection:
        coll.objects.link(rest)
    if rest.data.shape_keys is not None:
        rest.shape_key_clear()
    rest.data.vertices.foreach_set("co", co)
    rest.data.update()
    for m in _subsurf_modifiers(ob):
        c = rest.modifiers.new(m.name, "SUBSURF")
        for prop in ("subdivision_type", "levels", "render_levels", "quality", "uv_smooth", "boundary_smooth",
                     "use_creases", "use_custom_normals", "use_limit_surface", "show_viewport", "show_render"):
            if hasattr(m, prop):
                setattr(c, prop, getattr(m, prop))
    rest.hide_render = True
    rest.display_type = "WIRE"
    rest.hide_select = True
    ng = bpy.data.node_groups.new(group_name, "GeometryNodeTree")
    ng.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    ng.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    n_in = ng.nodes.new("NodeGroupInput")
    n_out = ng.nodes.new("NodeGroupOutput")
    info = ng.nodes.new("GeometryNodeObjectInfo")
    info.transform_space = "ORIGINAL"
    info.inputs["Object"].default_value = rest
    pos = ng.nodes.new("GeometryNodeInputPosition")
    idx = ng.nodes.new("GeometryNodeInputIndex")
    sample = ng.nodes.new("GeometryNodeSampleIndex")
    sample.data_type = "FLOAT_VECTOR"
    sample.domain = "POINT"
    store = ng.nodes.new("GeometryNodeStoreNamedAttribute")
    store.data_type = "FLOAT_VECTOR"
    store.domain = "POINT"
    store.inputs["Name"].default_value = name
    ng.links.new(info.outputs["Geometry"], sample.inputs["Geometry"])
    ng.links.new(pos.outputs["Position"], sample.inputs["Value"])
    ng.links.new(idx.outputs["Index"], sample.inputs["Index"])
    ng.links.new(n_in.outputs[0], store.inputs["Geometry"])
    ng.links.new(sample.outputs["Value"], store.inputs["Value"])
    ng.links.new(store.outputs["Geometry"], n_out.inputs[0])
    mod = ob.modifiers.new(mod_name, "NODES")
    mod.node_group = ng
    try:
        rest.hide_set(True)
    except RuntimeError:  # not in the current view layer
        pass
    return rest


# ------------------------------------------------------------------------------------------- network
def _update_script(node: bpy.types.Node) -> None:
    import cycles.osl  # Cycles' own helper: creates the sockets from the .oso

    errors = []
    cycles.osl.update_script_node(node, lambda kind, msg: errors.append(msg) if "ERROR" in kind else None)
    if not node.outputs:
        raise RuntimeError(f"Cycles could not load {node.filepath}: {'; '.join(errors) or 'no outputs'}")


def _set_socket(sock, value) -> None:
    if sock.type == "BOOLEAN":
        value = bool(value)
    elif isinstance(value, list):
        value = tuple(float(x) for x in value)
    sock.default_value = value


def active_uv_map(ob: bpy.types.Object | None) -> str:
    if ob is not None and ob.type == "MESH" and ob.data.uv_layers.active is not None:
        return ob.data.uv_layers.active.name
    return ""


def build_network(nt: bpy.types.NodeTree, uv_map: str, shaders: list[str] | None = None,
                  params: dict | None = None, rest_attribute: str = REST_ATTRIBUTE,
                  location: tuple[float, float] = (-900.0, 300.0), primvars: list[str] | tuple[str, ...] = ()) -> dict:
    """Add the Ruga Script nodes to ``nt``: each bound to the rest pose (one Attribute node reading
    ``rest_attribute``) and the UV map (one UV Map node), the ``primvars`` the mesh stores (wiring.primvar_attributes:
    the painted regions ``region``, ``region2``, the per-vertex strain ``strain_diag``, ``strain_offdiag``,
    ``strain_curvature``) into the
    inputs of their names (wiring.bind_primvars), later
    shaders fed by earlier ones (wiring.link_layers). Returns ``{shader name: node}`` (plus ``"_attribute"``,
    ``"_uv"``)."""
    x, y = location
    attr = uvn = None
    made = {}
    previous = None
    for i, name in enumerate(shaders or [n for n in shader_names() if n not in OPT_IN]):
        node = nt.nodes.new("ShaderNodeScript")
        node.mode = "EXTERNAL"
        node.filepath = shader_path(name)
        node.name = node.label = name
        node.location = (x + 300 * i, y)
        _update_script(node)
        attr, uvn = wiring.bind_geometry(nt, node, rest_attribute, uv_map, attr, uvn)
        for i_mask, linked in enumerate(wiring.bind_primvars(nt, node, primvars)):
            node.inputs[linked].links[0].from_node.location = (x - 250, y - 400 - 150 * i_mask)
        for key, value in ((params or {}).get(name) or {}).items():
            sock = node.inputs.get(key)
            if sock is None:
                raise KeyError(f"{name} has no input '{key}'")
            _set_socket(sock, value)
        if previous is not None:
            wiring.link_layers(nt, previous, node)
        made[name] = node
        previous = node
    if attr is not None:
        attr.label, attr.location = "Ruga Rest Pose", (x - 250, y)
        made["_attribute"] = attr
    if uvn is not None:
        uvn.label, uvn.location = "Ruga UV", (x - 250, y - 200)
        made["_uv"] = uvn
    return made


def last_layer(made: dict):
    """The last Script node of a :func:`build_network` result (the one the BSDF takes), or None."""
    nodes = [n for k, n in made.items() if not k.startswith("_")]
    return nodes[-1] if nodes else None


def last_bump(made: dict):
    nodes = [n for k, n in made.items() if not k.startswith("_")]
    for node in reversed(nodes):
        if "bump_normal" in node.outputs:
            return node.outputs["bump_normal"]
    return None


def setup_cycles_osl(scene: bpy.types.Scene, context=None) -> list[str]:
    """Cycles with Open Shading Language. The device is left as the user set it: Cycles runs OSL on the CPU and
    on OptiX (NVIDIA RTX) GPUs, not on CUDA, HIP, Metal or oneAPI. Returns a warning when the scene renders on
    a GPU whose backend cannot run OSL."""
    scene.render.engine = "CYCLES"
    scene.cycles.shading_system = True
    warnings = []
    if scene.cycles.device == "GPU":
        try:
            prefs = (context or bpy.context).preferences.addons["cycles"].preferences
            backend = prefs.compute_device_type
        except (KeyError, AttributeError):
            backend = "?"
        if backend != "OPTIX":
            warnings.append(f"the scene renders on the GPU with {backend}: Cycles runs OSL only on the CPU or on "
                            "OptiX (Preferences > System > Cycles Render Devices)")
    return warnings


def resolve_rest(ob: bpy.types.Object | None, requested: str = "", fallback: str = "STORE") -> tuple[str, list[str]]:
    """The rest attribute to bind for ``ob`` (see wiring.rest_attribute) and warnings. When the mesh has none:
    ``STORE`` stores ``Pref`` from the Basis shape key / undeformed mesh, ``BLENDER`` turns on Blender's
    Add Rest Position (``rest_position``), ``NONE`` binds ``Pref`` anyway (no strain until one is stored)."""
    warnings = []
    if ob is None or ob.type != "MESH":
        return requested or REST_ATTRIBUTE, warnings
    name = wiring.rest_attribute(ob, requested)
    if requested:
        if ob.data.attributes.get(requested) is None and not (requested == wiring.BLENDER_REST
                                                               and ob.add_rest_position_attribute):
            warnings.append(f"{ob.name} has no attribute '{requested}' yet: the shaders see no strain until it is "
                            "stored")
        return requested, warnings
    if name:
        return name, warnings
    if fallback == "STORE":
        warnings += store_rest_pose(ob, "BASIS")
        return REST_ATTRIBUTE, warnings
    if fallback == "BLENDER":
        ob.add_rest_position_attribute = True
        return wiring.BLENDER_REST, warnings
    warnings.append(f"{ob.name} has no rest pose attribute: run Store Rest Pose (without it the shaders see no "
                    "strain)")
    return REST_ATTRIBUTE, warnings


def preset_material(preset: str, ob: bpy.types.Object | None = None, uv_map: str | None = None,
                    rest_attribute: str | None = None, b2r: bool = True, maps: bool = False) -> bpy.types.Material:
    """A new material wired like ``tools/ruga render --beauty``: the Ruga network with the preset's parameters,
    into a Principled BSDF set from the preset's ``material`` block, bump normal and (``b2r``)
    bump-to-roughness connected (wiring.connect_principled). With ``maps``, ruga_wrinklemaps goes under the
    preset's layers (its height into the wrinkles' base height, as ``render --beauty --maps``): the authored maps
    are set on its node. The rest pose comes from ``rest_attribute`` (default: wiring.rest_attribute(ob), else
    ``Pref``). Assigned to ``ob`` (first slot) when given."""
    all_presets = presets()
    if preset not in all_presets:
        raise KeyError(f"unknown preset '{preset}' (presets: {', '.join(sorted(all_presets))})")
    spec = all_presets[preset]
    sockets = rules.MATERIAL_SOCKETS
    rest = rest_attribute or (wiring.rest_attribute(ob) if ob is not None else "") or REST_ATTRIBUTE
    mat = bpy.data.materials.new(f"Ruga {preset}")
    mat.use_nodes = True
    nt = mat.node_tree
    nt.nodes.clear()
    layers = [n for n in shader_names() if n in spec or (maps and n in OPT_IN)] or None  # the preset's, in order
    made = build_network(nt, uv_map if uv_map is not None else active_uv_map(ob), layers, params=spec,
                         rest_attribute=rest, primvars=wiring.primvar_attributes(ob))
    bsdf = nt.nodes.new("ShaderNodeBsdfPrincipled")
    n_layers = len([k for k in made if not k.startswith("_")])
    bsdf.location = (-900 + 300 * n_layers, 300)
    try:
        wiring.set_principled(bsdf, spec.get("material") or {}, sockets)
    except KeyError as exc:
        raise KeyError(f"preset '{preset}': {exc.args[0]}") from None
    last = last_layer(made)
    if last is not None:
        wiring.connect_principled(nt, last, bsdf, b2r)
    out = nt.nodes.new("ShaderNodeOutputMaterial")
    out.target = "CYCLES"
    out.location = (bsdf.location[0] + 350, 300)
    nt.links.new(bsdf.outputs["BSDF"], out.inputs["Surface"])
    mat["ruga_preset"] = preset
    mat["ruga_rest_attribute"] = rest
    if ob is not None and ob.type == "MESH":
        if ob.data.materials:
            ob.data.materials[0] = mat
        else:
            ob.data.materials.append(mat)
    return mat


def relink_shaders() -> int:
    """Point Script nodes whose .oso is one the add-on ships (by file name) at the add-on's copy: a .blend
    made on another machine keeps working where the add-on is installed. Returns the number fixed."""
    shipped = {os.path.basename(shader_path(n)): shader_path(n) for n in shader_names()}
    fixed = 0
    trees = [m.node_tree for m in bpy.data.materials if m.node_tree] + list(bpy.data.node_groups)
    for nt in trees:
        for node in nt.nodes:
            if node.bl_idname != "ShaderNodeScript" or node.mode != "EXTERNAL":
                continue
            base = os.path.basename(bpy.path.abspath(node.filepath))
            if base in shipped and os.path.normpath(bpy.path.abspath(node.filepath)) != os.path.normpath(shipped[base]):
                node.filepath = shipped[base]
                fixed += 1
    return fixed
