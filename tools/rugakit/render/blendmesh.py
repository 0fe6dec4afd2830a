# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""NumPy arrays in and out of Blender meshes: vertices, vector attributes, the per-vertex strain primvars, and
USD transforms as Blender matrices (what a harness session builds its objects with)."""

from __future__ import annotations

from typing import Any

import numpy as np

def world_verts(ob: Any) -> np.ndarray:
    """The object's vertices in world space."""
    m = np.array(ob.matrix_world, dtype=np.float64)  # column vectors
    v = verts_of(ob.data)
    return v @ m[:3, :3].T + m[:3, 3]


def blender_matrix(m: np.ndarray) -> Any:
    """A USD row-vector 4x4 transform as a Blender (column-vector) Matrix."""
    from mathutils import Matrix  # Blender: loaded when a session starts

    t = np.asarray(m, dtype=np.float64).T
    return Matrix([list(map(float, r)) for r in t])


def verts_of(me: Any) -> np.ndarray:
    co = np.empty(len(me.vertices) * 3, np.float32)
    me.vertices.foreach_get("co", co)
    return co.reshape(-1, 3).astype(np.float64)


def finite(a: np.ndarray) -> np.ndarray:
    """Non-finite coordinates cannot enter Blender's mesh: NaN -> 0, inf -> +-1e30 (the shaders see them)."""
    return np.nan_to_num(np.asarray(a, dtype=np.float64), nan=0.0, posinf=1e30, neginf=-1e30)


def set_vectors(attribute: Any, values: np.ndarray) -> None:
    attribute.data.foreach_set("vector", finite(values).astype(np.float32).ravel())


def vectors_of(attribute: Any) -> np.ndarray:
    """(N,3) values of a FLOAT_VECTOR attribute."""
    out = np.empty(len(attribute.data) * 3, np.float32)
    attribute.data.foreach_get("vector", out)
    return out.reshape(-1, 3).astype(np.float64)


def set_strain(me: Any, md: Any) -> None:
    """The mesh's per-vertex strain primvars (MeshData.strain, when authored) as point attributes of the same names,
    created or updated; script_node binds them to the ruga_wrinkles inputs of those names."""
    for name, values in md.strain.items():
        attr = me.attributes.get(name) or me.attributes.new(name, "FLOAT_VECTOR", "POINT")
        set_vectors(attr, values)
