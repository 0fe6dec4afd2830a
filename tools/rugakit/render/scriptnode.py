# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""A compiled shader as a Cycles Script node, bound by the binding contract (rugakit.render.harness's docstring):
the rest pose, the UV map and the mesh's primvars into the inputs of their names."""

from __future__ import annotations

from typing import Any

from ..contract.wiring import bind_geometry, bind_primvars
from ..site.errors import RugaError
from ..site.fdio import silenced

#: How the rest pose reaches the shaders (see the module docstring).
BINDINGS = ("param", "lookup", "none")


def script_node(nt: Any, path: str, params: dict[str, Any] | None = None, quiet: bool = True,
                strict: bool = True, rest_attribute: str = "Pref", bind: str = "param",
                primvars: tuple[str, ...] = ()) -> Any:
    """A Script node for the compiled shader at `path` in node tree `nt`, its `Pref` input bound to the mesh
    attribute `rest_attribute` (Attribute node; only when `bind` is "param") and its `st` input to the UV map
    st (UV Map node) — the binding contract —, the mesh's `primvars` (wiring.PRIMVAR_INPUTS it stores) into the
    inputs of their names, and `params` set as socket values (unknown names are an error when `strict`)."""
    with silenced(quiet):
        import cycles.osl  # the add-on module that creates sockets from the .oso

    node = nt.nodes.new("ShaderNodeScript")
    node.mode = "EXTERNAL"
    node.filepath = path
    reports: list[str] = []
    with silenced(quiet):
        cycles.osl.update_script_node(node, lambda kind, msg: reports.append(f"{msg}"))
    if not node.outputs:
        raise RugaError(f"{path}: Cycles could not load the shader: {'; '.join(reports) or 'no outputs'}")
    if bind not in BINDINGS:
        raise RugaError(f"binding '{bind}' is not one of {', '.join(BINDINGS)}")
    bind_geometry(nt, node, rest_attribute if bind == "param" else None, "st")
    bind_primvars(nt, node, primvars)
    for name, value in (params or {}).items():
        sock = node.inputs.get(name)
        if sock is None:
            if strict:
                raise RugaError(f"{path}: parameter '{name}' has no socket in Cycles")
            continue
        sock.default_value = bool(value) if sock.type == "BOOLEAN" else value
    return node
