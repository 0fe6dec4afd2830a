# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""rugakit.author.strain (``ruga strain``): per-vertex Green-Lagrange strain against closed forms, and the layer it writes.

The references are independent of the code's triangle construction: for an affine map x -> A x + t the
Green-Lagrange tensor of a surface in a plane with orthonormal tangents Q = [q1 q2] is Q (Q^T A^T A Q - I) Q^T / 2
(its membrane strain, zero on the normal), the same at every vertex of any triangulation of that plane.
"""

from __future__ import annotations

import os
import subprocess

import numpy as np
import pytest

from rugakit.author import scenes as S
from rugakit.author.scene import scene_text
from rugakit.reference import motions as M
from rugakit.site.errors import RugaError
from rugakit.author.strain import (compression_directions, green_tensor, mesh_strain, triangle_green, vertex_curvature,
                            vertex_green)
from rugakit.io.usdmesh import STRAIN_CURVATURE, STRAIN_PRIMVARS, read_stage

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
RUGA = os.path.join(REPO, "tools", "ruga")


def _tilted_mesh(seed: int = 0, n: int = 9) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A jittered, irregularly triangulated grid in a tilted plane: points, triangles, tangent basis Q (3, 2)."""
    rng = np.random.default_rng(seed)
    u, v = np.meshgrid(np.linspace(0, 1, n), np.linspace(0, 1, n))
    uv = np.stack([u.ravel(), v.ravel()], axis=1)
    inner = (uv > 0) & (uv < 1)
    uv = uv + np.where(inner.all(axis=1, keepdims=True), rng.uniform(-0.3, 0.3, uv.shape) / n, 0.0)
    q1 = np.array([1.0, 2.0, 0.5]) / np.linalg.norm([1.0, 2.0, 0.5])
    q2 = np.cross(q1, [0.3, -0.2, 1.0])
    q2 /= np.linalg.norm(q2)
    Q = np.stack([q1, q2], axis=1)
    pts = uv @ Q.T * 0.05 + np.array([0.1, -0.2, 0.3])
    tris = []
    for j in range(n - 1):
        for i in range(n - 1):
            a, b, c, d = j * n + i, j * n + i + 1, (j + 1) * n + i + 1, (j + 1) * n + i
            tris += [(a, b, c), (a, c, d)] if (i + j) % 2 else [(a, b, d), (b, c, d)]
    return pts, np.array(tris), Q


def _membrane(A: np.ndarray, Q: np.ndarray) -> np.ndarray:
    return 0.5 * Q @ (Q.T @ A.T @ A @ Q - np.eye(2)) @ Q.T


@pytest.mark.parametrize("A", [
    np.diag([0.7, 1.0, 1.0]),                                   # uniaxial compression (in the plane's x part)
    np.array([[1.2, 0.3, 0.0], [-0.1, 0.8, 0.2], [0.1, 0.0, 1.1]]),  # a general affine map, out of plane too
    M.PLANE_MAPS["plane_rigid"][0],                             # a rotation: no strain
])
def test_uniform_map_gives_the_membrane_strain_at_every_vertex(A):
    pts, tris, Q = _tilted_mesh()
    diag, off = vertex_green(pts, pts @ A.T + np.array([1.0, 2.0, 3.0]), tris)
    ref = _membrane(A, Q)
    err = np.abs(green_tensor(diag, off) - ref).max()
    assert err < 1e-10, f"max |E - E_ref| {err:.2e}"
    n = np.cross(Q[:, 0], Q[:, 1])
    assert np.abs(green_tensor(diag, off) @ n).max() < 1e-10, "E has a component on the rest normal"


def test_triangle_strain_is_exact_for_each_triangle_of_a_bend():
    """Each triangle's E against its own edges: |F e|^2 = e^T (I + 2E) e for both rest edges and their difference."""
    rng = np.random.default_rng(3)
    rest = rng.normal(size=(50, 3, 3))
    deformed = rest + 0.3 * rng.normal(size=(50, 3, 3))
    E, area = triangle_green(rest, deformed)
    assert np.all(area > 0)
    for a, b in ((1, 0), (2, 0), (2, 1)):
        e, f = rest[:, a] - rest[:, b], deformed[:, a] - deformed[:, b]
        lhs = np.einsum("ti,tij,tj->t", e, np.eye(3) + 2 * E, e)
        assert np.allclose(lhs, np.einsum("ti,ti->t", f, f), rtol=1e-9, atol=1e-12)


def test_vertex_strain_is_the_area_weighted_mean():
    """Two triangles sharing an edge, one compressed, one not: the shared vertices get the rest-area-weighted mean,
    the others their own triangle's strain."""
    rest = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 2, 0]], dtype=float)  # areas 0.5 and 1.0... of (1,3,2)
    tris = np.array([[0, 1, 2], [1, 3, 2]])
    deformed = rest.copy()
    deformed[0, 0] = 0.5  # the first triangle only: vertex 0 moves in x
    E, area = triangle_green(rest[tris], deformed[tris])
    assert np.allclose(area, [0.5, 1.0])
    diag, off = vertex_green(rest, deformed, tris)
    Ev = green_tensor(diag, off)
    assert np.allclose(Ev[0], E[0]) and np.allclose(Ev[3], E[1])
    for v in (1, 2):
        assert np.allclose(Ev[v], (0.5 * E[0] + 1.0 * E[1]) / 1.5)


def test_degenerate_and_unused():
    """A zero-area rest triangle contributes nothing; a vertex on no triangle gets zero; NaN points stay local."""
    rest = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [2, 0, 0], [5, 5, 5]], dtype=float)
    tris = np.array([[0, 1, 2], [0, 1, 3]])  # the second is collinear
    deformed = rest * np.array([0.8, 1.0, 1.0])
    diag, off = vertex_green(rest, deformed, tris)
    assert np.allclose(diag[3], 0) and np.allclose(off[3], 0), "a degenerate triangle's vertex"
    assert np.allclose(diag[4], 0) and np.allclose(off[4], 0), "an unused vertex"
    assert np.isclose(diag[0, 0], 0.5 * (0.8 ** 2 - 1))
    deformed[2] = np.nan
    diag, off = vertex_green(rest, deformed, tris)
    assert np.all(np.isfinite(diag)) and np.allclose(diag[0], 0), "a NaN triangle is skipped, not spread"


def _ruga(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([RUGA, *args], capture_output=True, text=True)


def test_command_writes_a_layer_the_contract_reads(tmp_path):
    """``ruga strain`` on a static and an animated scene: the layer sublayers the scene, and read_stage finds
    the primvars at each frame equal to the strain of that frame's points."""
    for name, frames in (("plane_uniaxial_compress", [None]), ("elbow", [1.0, 25.0])):
        scene = tmp_path / f"{name}.usda"
        scene.write_text(scene_text(getattr(S, name)()))
        layer = tmp_path / f"{name}_strain.usda"
        proc = _ruga("strain", str(scene), "-o", str(layer))
        assert proc.returncode == 0, proc.stderr
        for frame in frames:
            md = read_stage(str(layer), frame).meshes[0]
            assert sorted(md.strain) == sorted(STRAIN_PRIMVARS + (STRAIN_CURVATURE,))
            tri, _ = md.triangles()
            diag, off = vertex_green(md.rest, md.points, tri)
            assert np.abs(md.strain["strain_diag"] - diag).max() < 1e-6
            assert np.abs(md.strain["strain_offdiag"] - off).max() < 1e-6
            if name == "plane_uniaxial_compress":  # F = diag(0.7, 1): E_xx = (0.49 - 1) / 2 everywhere
                assert np.allclose(md.strain["strain_diag"], [-0.255, 0, 0], atol=1e-6)
                assert np.allclose(md.strain["strain_offdiag"], 0, atol=1e-6)


def test_curvature_of_a_turning_field_is_the_rings():
    """bend_rings (compression along the radii about o): the crest lines are the rings, so kappa d is the radial unit
    vector over the radius, (p - o) / |p - o|^2, whichever sign d has; a uniform compression has none."""
    md = S.bend_rings().meshes[0].meshdata()
    tri, _ = md.triangles()
    diag, off = vertex_green(md.rest, md.points, tri)
    d = compression_directions(md.rest, tri, diag, off)
    rel = md.rest[:, :2] - np.array([0.0, -M.BEND_CENTRE])
    r = np.linalg.norm(rel, axis=1)
    side = M.BEND_SIDE / 2 - 1e-9
    inner = np.all(np.abs(md.rest[:, :2]) < side, axis=1)  # the boundary's one-sided averages are first order
    ang = np.degrees(np.arccos(np.clip(np.abs((d[:, :2] * rel).sum(1)) / r, 0, 1)))
    assert ang[inner].max() < 0.1 and ang.max() < 2.0, f"not radial: {ang[inner].max():.3f} deg inside"
    b = vertex_curvature(md.rest, tri, d)
    ref = np.zeros_like(b)
    ref[:, :2] = rel / (r * r)[:, None]
    err = np.linalg.norm(b - ref, axis=1) * r
    deep = np.all(np.abs(md.rest[:, :2]) < side - 2 * M.BEND_SIDE / S.BEND_N, axis=1)  # two rings of faces in
    assert err[deep].max() < 0.01, f"kappa d off the rings' 1/r by {err[deep].max():.3f} of it"
    assert err.max() < 0.6, f"kappa d at the border off by {err.max():.2f} of 1/r"
    u = mesh_strain(S.plane_uniaxial_compress().meshes[0].meshdata())
    assert np.abs(u[STRAIN_CURVATURE]).max() < 1e-9


def test_command_errors_leave_no_file(tmp_path):
    scene = tmp_path / "p.usda"
    scene.write_text(scene_text(S.plane_rest()))
    for args, needle in (([str(tmp_path / "missing.usda"), "-o", str(tmp_path / "o.usda")], "no such file"),
                         ([str(scene), "-o", str(scene)], "another file")):
        proc = _ruga("strain", *args)
        assert proc.returncode != 0 and needle in proc.stderr, proc.stderr
    assert sorted(os.listdir(tmp_path)) == ["p.usda"]


def test_contract_rejects_half_a_tensor(tmp_path):
    scene = tmp_path / "p.usda"
    scene.write_text(scene_text(S.plane_rest()))
    n = len(S.plane_rest().meshes[0].rest)
    prim = read_stage(str(scene)).meshes[0].path
    layer = tmp_path / "half.usda"
    layer.write_text(f"""#usda 1.0
(
    subLayers = [@./p.usda@]
)
over "{prim.strip('/').split('/')[0]}"
{{
""" + "".join(f'    over "{p}"\n    {{\n' for p in prim.strip("/").split("/")[1:]) + f"""
        vector3f[] primvars:strain_diag = [{', '.join(['(0, 0, 0)'] * n)}] (interpolation = "vertex")
""" + "    }\n" * (len(prim.strip("/").split("/")) - 1) + "}\n")
    with pytest.raises(RugaError, match="without primvars:strain_offdiag"):
        read_stage(str(layer))
