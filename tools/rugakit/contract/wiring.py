# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""How a Ruga network is wired into a Blender material: one module for the harness and the Blender add-on.

``tools/ruga addon`` packs this file into the add-on as ``ruga_blender/wiring.py``, beside ``network.py`` (the
network rules), so it imports nothing else (not rugakit, not even bpy: every function works on the node tree,
nodes and object it is given). What it wires:

- the binding contract of every Script node: its ``Pref`` input from an Attribute node (type Geometry) reading
  the rest-pose attribute, its ``st`` input from a UV Map node. Under Cycles a shader's own
  ``getattribute()`` sees a mesh attribute only when some node of the material requests it, so the
  attribute must be named here (see :func:`rest_attribute`);
- primvar inputs: a mesh attribute named as a Script node input of :data:`PRIMVAR_INPUTS` — the painted region
  masks (``region``, ``region2``; ruga_wrinklemaps' ``map1_region`` ... ``map4_region``) and the per-vertex strain
  (``strain_diag``, ``strain_offdiag``, ``strain_curvature``; ``tools/ruga strain``): the USD primvars of those
  names, or a user's attribute — feeds that input through an Attribute node (:func:`bind_primvars`), as a
  renderer binds a primvar to a ``lockgeom = 0`` parameter;
- layering: a later shader's inputs from an earlier one's outputs (the (input, output) pairs of the network rules' ``layer_connections``, network.py);
- the Principled BSDF: the preset's ``material`` values (``sockets``, network.MATERIAL_SOCKETS), the last
  layer's ``bump_normal`` into Normal and, with bump-to-roughness, its ``roughness`` into Roughness,
  ``anisotropy`` / 0.9 (clamped) into Anisotropic and ``aniso_direction`` into Tangent (docs/b2r.md: Cycles'
  alpha_v / alpha_u = 1 - 0.9 Anisotropic).
"""

from __future__ import annotations

from typing import Any

from .network import layer_connections

#: Attribute names the shaders look the rest pose up under, in their order.
REST_NAMES = ("Pref", "__Pref", "pref", "rest_position")
#: Blender's own rest attribute (Object.add_rest_position_attribute: positions before shape keys and modifiers).
BLENDER_REST = "rest_position"
#: Mesh attributes that feed the inputs of the same name: the painted skin regions of ruga_wrinkles and the
#: per-map regions of ruga_wrinklemaps (Map N Region).
MASK_NAMES = ("region", "region2", "map1_region", "map2_region", "map3_region", "map4_region")
#: Mesh attributes of the per-vertex Green-Lagrange strain (rugakit.author.strain) that feed the ruga_wrinkles inputs of
#: the same name (strain_source: continuous strain across triangles).
STRAIN_TENSOR = ("strain_diag", "strain_offdiag")  # the tensor's two (both or neither)
STRAIN_CURVATURE = "strain_curvature"  # optional with them
STRAIN_NAMES = STRAIN_TENSOR + (STRAIN_CURVATURE,)
#: Every attribute bound to the input of its name (Fac into a float input, Vector into a vector one).
PRIMVAR_INPUTS = MASK_NAMES + STRAIN_NAMES
#: The file metadata a wrinkle map's compression direction is recorded in (degrees; tools/ruga wrinklemap writes it,
#: ruga_wrinklemaps reads it with mapN_direction = map).
MAP_ANGLE_ATTRIBUTE = "ruga:compression_angle"
#: Cycles' Principled BSDF: alpha_v / alpha_u = 1 - ANISO_SCALE * Anisotropic (docs/b2r.md).
ANISO_SCALE = 0.9


def rest_attribute(ob: Any, requested: str = "") -> str:
    """The attribute holding ``ob``'s rest pose: ``requested`` if given; else the first of :data:`REST_NAMES`
    the mesh stores (``Pref`` first); else ``rest_position`` when the object has Blender's Add Rest Position
    on (that attribute exists only on the evaluated mesh); else ``""`` (none)."""
    if requested:
        return requested
    attrs = getattr(getattr(ob, "data", None), "attributes", None)
    if attrs is not None:
        for name in REST_NAMES:
            if attrs.get(name) is not None:
                return name
    if getattr(ob, "add_rest_position_attribute", False):
        return BLENDER_REST
    return ""


def bind_geometry(nt: Any, node: Any, rest: str | None, uv_map: str, attr: Any = None,
                  uvn: Any = None) -> tuple[Any, Any]:
    """Link ``node``'s ``Pref`` to an Attribute node reading ``rest`` (``None``: leave ``Pref`` unbound, for the
    shader's own lookup) and its ``st`` to a UV Map node of ``uv_map`` (``""``: the active map). Pass
    ``attr``/``uvn`` to share those nodes between Script nodes; returns them (``None`` where the node has no
    such input and none was given)."""
    if "Pref" in node.inputs and rest is not None:
        if attr is None:
            attr = nt.nodes.new("ShaderNodeAttribute")
            attr.attribute_type = "GEOMETRY"
            attr.attribute_name = rest
        nt.links.new(attr.outputs["Vector"], node.inputs["Pref"])
    if "st" in node.inputs:
        if uvn is None:
            uvn = nt.nodes.new("ShaderNodeUVMap")
            uvn.uv_map = uv_map
        nt.links.new(uvn.outputs["UV"], node.inputs["st"])
    return attr, uvn


def primvar_attributes(ob: Any) -> list[str]:
    """The :data:`PRIMVAR_INPUTS` that ``ob``'s mesh stores as attributes, in that order (the strain only when its
    two tensor attributes are there)."""
    attrs = getattr(getattr(ob, "data", None), "attributes", None)
    found = [name for name in PRIMVAR_INPUTS if attrs is not None and attrs.get(name) is not None]
    return found if all(n in found for n in STRAIN_TENSOR) else [n for n in found if n not in STRAIN_NAMES]


def bind_primvars(nt: Any, node: Any, names: list[str] | tuple[str, ...]) -> list[str]:
    """Link each of ``names`` that is an input of ``node`` to an Attribute node (type Geometry) reading the
    mesh attribute of that name (its Vector into a vector input, else its Fac). Returns the inputs linked."""
    linked = []
    for name in names:
        if name in node.inputs:
            attr = nt.nodes.new("ShaderNodeAttribute")
            attr.attribute_type = "GEOMETRY"
            attr.attribute_name = name
            out = "Vector" if node.inputs[name].type == "VECTOR" else "Fac"
            nt.links.new(attr.outputs[out], node.inputs[name])
            linked.append(name)
    return linked


def link_layers(nt: Any, previous: Any, node: Any) -> list[str]:
    """Feed the Script node ``node``'s inputs from the earlier layer ``previous``'s outputs, as the network rules
    say (network.layer_connections, on the sockets' identifiers: the shader parameters' names, where the socket
    names are their labels). Returns the inputs linked."""
    connections = layer_connections([s.identifier for s in node.inputs], [s.identifier for s in previous.outputs])
    for inp, out in connections:
        nt.links.new(previous.outputs[out], node.inputs[inp])
    return [inp for inp, _ in connections]


def set_principled(bsdf: Any, material: dict[str, Any], sockets: dict[str, str]) -> None:
    """Set the Principled BSDF from a preset's ``material`` block (key -> value, ``sockets``: key -> socket).
    Raises KeyError naming the valid keys for an unknown one."""
    for key, value in material.items():
        sock = sockets.get(key)
        if sock is None:
            raise KeyError(f"material key '{key}' is not one of {', '.join(sorted(sockets))}")
        if isinstance(value, (list, tuple)):
            value = tuple(float(x) for x in value)
            if key == "base_color" and len(value) == 3:
                value = value + (1.0,)
        bsdf.inputs[sock].default_value = value


def connect_principled(nt: Any, last: Any, bsdf: Any, b2r: bool = True) -> list[str]:
    """The last layer into the Principled BSDF: ``bump_normal`` -> Normal and, with ``b2r``, roughness ->
    Roughness, anisotropy / 0.9 -> Anisotropic, aniso_direction -> Tangent. Returns the BSDF inputs linked."""
    linked = []
    if "bump_normal" in last.outputs:
        nt.links.new(last.outputs["bump_normal"], bsdf.inputs["Normal"])
        linked.append("Normal")
    if b2r and "roughness" in last.outputs:
        nt.links.new(last.outputs["roughness"], bsdf.inputs["Roughness"])
        linked.append("Roughness")
        if "anisotropy" in last.outputs:
            scale = nt.nodes.new("ShaderNodeMath")
            scale.operation = "DIVIDE"
            scale.use_clamp = True
            scale.inputs[1].default_value = ANISO_SCALE
            nt.links.new(last.outputs["anisotropy"], scale.inputs[0])
            nt.links.new(scale.outputs[0], bsdf.inputs["Anisotropic"])
            linked.append("Anisotropic")
        if "aniso_direction" in last.outputs:
            nt.links.new(last.outputs["aniso_direction"], bsdf.inputs["Tangent"])
            linked.append("Tangent")
    return linked
