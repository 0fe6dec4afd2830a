# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""ruga strain: author per-vertex strain primvars on a USD scene (the wrinkles' strain continuous across faces).

A linear mesh's Jacobians are constant per triangle, so the strain ruga_wrinkles derives from P and the rest pose
steps at every triangle edge, and long fold kernels show the triangles where the compression turns
(docs/folds.md). A host that knows the mesh can hand the shader the strain per vertex instead: the
Green-Lagrange tensor E = (F^T F - I) / 2 of the rest pose (3 x 3, in the rest pose's object space, E n = 0 on
the rest normal n), as two vector primvars interpolated across the faces and bound to the shader's parameters of
their names (as RenderMan and Arnold bind a primvar to a ``lockgeom = 0`` parameter; in Blender an Attribute
node, which the harness and the add-on wire; ``strain_source`` auto or vertex):

- ``primvars:strain_diag``: (E_xx, E_yy, E_zz)
- ``primvars:strain_offdiag``: (E_xy, E_xz, E_yz)
- ``primvars:strain_curvature``: kappa d, the compression direction d times the curvature kappa of the curves
  across it (the crest lines), so the folds' crests bend with the field (include/ruga/noise/gabor.h, "Curved
  crests"); sign-free as d is (d and -d give the same vector)

Per triangle F maps the rest edges and unit normal onto the deformed ones, F [e1 e2 n] = [e1' e2' n'], so
F^T F has the rest normal as an eigenvector of eigenvalue 1 and E restricted to the triangle's plane is its
exact membrane strain. Each vertex takes the rest-area-weighted mean of its triangles' E (Houdini's and
Maya's per-point tension attributes average the same way); on a uniformly deformed flat region every vertex
gets the exact E. The written layer sublayers the scene (a relative path) and adds ``over`` specs with one
time sample per time sample of each mesh's points (a static mesh: the default value), so it composes with
the scene's own materials and masks; it is written to a temporary file and renamed.

The rest pose is read as the harness reads it (rugakit.io.usdmesh: the first rest primvar, else the points at the start
time) and taken to be in object space, as USD primvars are (``pref_space`` object): a rest pose authored in world
space would give the strain of the transform too.
"""

from __future__ import annotations

import argparse
import os
import sys
from typing import Any

import numpy as np

# STRAIN_*: ruga_wrinkles' parameters of those names (binding.h)
from ..io.usdmesh import (STRAIN_CURVATURE, STRAIN_PRIMVARS, export_layer, overlay_layer, pxr_modules,
                          read_stage)
from ..site.errors import RugaError

#: A rest triangle whose area is below this fraction of the mesh's mean is skipped (no defined strain).
MIN_AREA_FRACTION = 1e-9


def _unit_normals(e1: np.ndarray, e2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit normals of triangles with edges e1, e2 (T,3), and twice their areas."""
    n = np.cross(e1, e2)
    a = np.linalg.norm(n, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return n / np.where(a > 0, a, 1.0)[:, None], a


def _usable(area2: np.ndarray) -> np.ndarray:
    """Triangles (twice their rest areas given) with a defined strain: above MIN_AREA_FRACTION of the mean."""
    return area2 > MIN_AREA_FRACTION * max(float(np.mean(area2)) if area2.size else 0.0, 1e-300)


def triangle_green(rest_tri: np.ndarray, def_tri: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Green-Lagrange strain of each triangle, (T,3,3), from (T,3,3) corner positions (rest, deformed), and the
    rest areas (T,). Degenerate rest triangles get E = 0 and area 0; a collapsed deformed triangle keeps the rest
    normal as its deformed one (its in-plane strain is still exact)."""
    r = np.asarray(rest_tri, dtype=np.float64)
    d = np.asarray(def_tri, dtype=np.float64)
    e1, e2 = r[:, 1] - r[:, 0], r[:, 2] - r[:, 0]
    f1, f2 = d[:, 1] - d[:, 0], d[:, 2] - d[:, 0]
    n, area2 = _unit_normals(e1, e2)
    m, darea2 = _unit_normals(f1, f2)
    m = np.where((darea2 > 0)[:, None], m, n)
    ok = _usable(area2) & np.isfinite(area2) & np.all(np.isfinite(d), axis=(1, 2))
    R = np.stack([e1, e2, n], axis=2)  # columns
    D = np.stack([f1, f2, m], axis=2)
    R = np.where(ok[:, None, None], R, np.eye(3))
    D = np.where(ok[:, None, None], D, np.eye(3))
    F = D @ np.linalg.inv(R)
    E = 0.5 * (np.swapaxes(F, 1, 2) @ F - np.eye(3))
    E[~ok] = 0.0
    return E, np.where(ok, 0.5 * area2, 0.0)


def vertex_green(rest: np.ndarray, points: np.ndarray, triangles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-vertex Green-Lagrange strain: the rest-area-weighted mean of the incident triangles' E. Returns
    (N,3) diagonals (xx, yy, zz) and (N,3) off-diagonals (xy, xz, yz); a vertex on no usable triangle gets 0."""
    rest = np.asarray(rest, dtype=np.float64)
    tri = np.asarray(triangles, dtype=np.int64)
    E, area = triangle_green(rest[tri], np.asarray(points, dtype=np.float64)[tri])
    n = len(rest)
    wsum = np.zeros(n)
    acc = np.zeros((n, 3, 3))
    for k in range(3):
        np.add.at(wsum, tri[:, k], area)
        np.add.at(acc, tri[:, k], area[:, None, None] * E)
    with np.errstate(invalid="ignore", divide="ignore"):
        Ev = np.where((wsum > 0)[:, None, None], acc / np.where(wsum > 0, wsum, 1.0)[:, None, None], 0.0)
    diag = np.stack([Ev[:, 0, 0], Ev[:, 1, 1], Ev[:, 2, 2]], axis=1)
    off = np.stack([Ev[:, 0, 1], Ev[:, 0, 2], Ev[:, 1, 2]], axis=1)
    return diag, off


def green_tensor(diag: np.ndarray, off: np.ndarray) -> np.ndarray:
    """(N,3,3) symmetric tensors from their (N,3) diagonals (xx, yy, zz) and off-diagonals (xy, xz, yz)."""
    E = np.zeros((len(diag), 3, 3))
    E[:, [0, 1, 2], [0, 1, 2]] = diag
    for k, (i, j) in enumerate(((0, 1), (0, 2), (1, 2))):
        E[:, i, j] = E[:, j, i] = off[:, k]
    return E


def _tangent_basis(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Orthonormal tangents (u1, u2) perpendicular to unit normals n (N,3)."""
    ref = np.where((np.abs(n[:, 0]) < 0.9)[:, None], np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0]))
    u1 = np.cross(n, ref)
    u1 /= np.maximum(np.linalg.norm(u1, axis=1), 1e-300)[:, None]
    return u1, np.cross(n, u1)


def compression_directions(rest: np.ndarray, triangles: np.ndarray, diag: np.ndarray,
                           off: np.ndarray) -> np.ndarray:
    """Per-vertex unit compression direction (the smaller principal stretch's, as the shader's compression_dir) of
    the tensors (diag, off) in the tangent plane of the rest vertex normal (rest-area-weighted); sign arbitrary.
    A vertex on no usable triangle gets 0."""
    rest = np.asarray(rest, dtype=np.float64)
    tri = np.asarray(triangles, dtype=np.int64)
    e1, e2 = rest[tri[:, 1]] - rest[tri[:, 0]], rest[tri[:, 2]] - rest[tri[:, 0]]
    nt = np.cross(e1, e2)  # |nt| = twice the area: an area-weighted sum
    nv = np.zeros_like(rest)
    for k in range(3):
        np.add.at(nv, tri[:, k], nt)
    ln = np.linalg.norm(nv, axis=1)
    ok = ln > 0
    nv = np.where(ok[:, None], nv / np.where(ok, ln, 1.0)[:, None], np.array([0.0, 0.0, 1.0]))
    u1, u2 = _tangent_basis(nv)
    E = green_tensor(diag, off)
    U = np.stack([u1, u2], axis=2)  # (N,3,2)
    M = np.swapaxes(U, 1, 2) @ E @ U  # the tensor in the tangent plane
    _, vec = np.linalg.eigh(M)  # ascending: column 0 is the compression (smaller stretch) direction
    d = np.einsum("nij,nj->ni", U, vec[:, :, 0])
    return np.where(ok[:, None], d, 0.0)


def vertex_curvature(rest: np.ndarray, triangles: np.ndarray, dirs: np.ndarray) -> np.ndarray:
    """Per-vertex kappa d of a compression direction field given at the vertices (sign arbitrary): per triangle the
    field interpolated linearly (its corners' signs aligned), kappa = t.(dd/dt) / |d| at the centroid along the crest
    tangent t = n x d (the curvature of the curves orthogonal to d: div d on the surface), kappa d sign-free; each
    vertex the rest-area-weighted mean of its triangles'."""
    rest = np.asarray(rest, dtype=np.float64)
    tri = np.asarray(triangles, dtype=np.int64)
    d0, d1, d2 = (np.asarray(dirs, dtype=np.float64)[tri[:, k]] for k in range(3))
    d1 = np.where((np.einsum("ti,ti->t", d1, d0) < 0)[:, None], -d1, d1)
    d2 = np.where((np.einsum("ti,ti->t", d2, d0) < 0)[:, None], -d2, d2)
    e1, e2 = rest[tri[:, 1]] - rest[tri[:, 0]], rest[tri[:, 2]] - rest[tri[:, 0]]
    n, area2 = _unit_normals(e1, e2)
    dc = (d0 + d1 + d2) / 3.0
    lc = np.linalg.norm(dc, axis=1)
    t = np.cross(n, dc)
    lt = np.linalg.norm(t, axis=1)
    ok = _usable(area2) & (lt > 1e-6) & (lc > 1e-6)
    t = t / np.where(ok, lt, 1.0)[:, None]
    g11, g12, g22 = (np.einsum("ti,ti->t", a, b) for a, b in ((e1, e1), (e1, e2), (e2, e2)))
    det = np.where(ok, g11 * g22 - g12 * g12, 1.0)
    r1, r2 = np.einsum("ti,ti->t", e1, t), np.einsum("ti,ti->t", e2, t)
    b1, b2 = (g22 * r1 - g12 * r2) / det, (g11 * r2 - g12 * r1) / det  # barycentric rates along t
    ddt = (d1 - d0) * b1[:, None] + (d2 - d0) * b2[:, None]
    kappa = np.where(ok, np.einsum("ti,ti->t", t, ddt) / np.where(ok, lc, 1.0), 0.0)
    bt = kappa[:, None] * dc / np.where(ok, lc, 1.0)[:, None]
    w = np.where(ok, 0.5 * area2, 0.0)
    acc, wsum = np.zeros_like(rest), np.zeros(len(rest))
    for k in range(3):
        np.add.at(acc, tri[:, k], w[:, None] * bt)
        np.add.at(wsum, tri[:, k], w)
    return np.where((wsum > 0)[:, None], acc / np.where(wsum > 0, wsum, 1.0)[:, None], 0.0)


def mesh_strain(md: Any) -> dict[str, np.ndarray]:
    """The strain primvars of a :class:`rugakit.io.usdmesh.MeshData` (its fan triangulation): name -> (N,3)."""
    tri, _ = md.triangles()
    diag, off = vertex_green(md.rest, md.points, tri)
    curv = vertex_curvature(md.rest, tri, compression_directions(md.rest, tri, diag, off))
    return {STRAIN_PRIMVARS[0]: diag, STRAIN_PRIMVARS[1]: off, STRAIN_CURVATURE: curv}


def _sample_times(path: str) -> dict[str, list[float | None]]:
    """Each mesh prim's time samples of points ([None]: not animated, the default value)."""
    Usd, UsdGeom, _ = pxr_modules()
    stage = Usd.Stage.Open(path)
    if stage is None:
        raise RugaError(f"{path}: USD could not open the file")
    out: dict[str, list[float | None]] = {}
    for prim in stage.Traverse():
        if prim.IsA(UsdGeom.Mesh):
            samples = UsdGeom.Mesh(prim).GetPointsAttr().GetTimeSamples()
            out[str(prim.GetPath())] = [float(t) for t in samples] if len(samples) > 1 else [None]
    return out


def write_layer(path: str, scene: str, strains: dict[str, list[tuple[float | None, dict[str, np.ndarray]]]],
                record: dict[str, Any]) -> None:
    """A USD layer sublayering ``scene`` (relative path) with ``over`` specs carrying each mesh's strain
    primvars (name -> (N,3) values; vector3f[], vertex) per time sample, written atomically."""
    layer = overlay_layer(path, scene, "ruga:strain", record,
                          "Per-vertex Green-Lagrange strain for ruga_wrinkles (tools/ruga strain): E = (F^T F - I)/2 in "
                          "the rest pose's object space, diag (xx, yy, zz), offdiag (xy, xz, yz); curvature kappa d")
    from pxr import Sdf, Vt  # bpy's own library: on the path once site.bpyenv puts bpy's site first

    for prim, samples in strains.items():
        spec = Sdf.CreatePrimInLayer(layer, prim)
        attrs = {}
        for t, values_of in samples:
            for name, values in values_of.items():
                if name not in attrs:
                    attrs[name] = Sdf.AttributeSpec(spec, f"primvars:{name}", Sdf.ValueTypeNames.Vector3fArray)
                    attrs[name].SetInfo("interpolation", "vertex")
                attr = attrs[name]
                arr = Vt.Vec3fArray.FromNumpy(np.ascontiguousarray(values, dtype=np.float32))
                if t is None:
                    attr.default = arr
                else:
                    layer.SetTimeSample(attr.path, t, arr)
    export_layer(layer, path)


def build_parser(p: argparse.ArgumentParser) -> argparse.ArgumentParser:
    p.description = __doc__.splitlines()[0].split(": ", 1)[1]
    p.add_argument("scene", help="USD scene: meshes with a rest pose (the harness's contract, rugakit.io.usdmesh)")
    p.add_argument("-o", "--output", required=True,
                   help="USD layer to write (sublayers the scene, adds primvars strain_diag, strain_offdiag, "
                   "strain_curvature)")
    return p


def run(args: argparse.Namespace) -> int:
    if os.path.abspath(args.output) == os.path.abspath(args.scene):
        raise RugaError(f"-o {args.output}: the layer sublayers the scene; write it to another file")
    if not os.path.isfile(args.scene):
        raise RugaError(f"{args.scene}: no such file")
    times = _sample_times(args.scene)
    if not times:
        raise RugaError(f"{args.scene}: no UsdGeomMesh prims")
    frames = sorted({t for ts in times.values() for t in ts if t is not None})
    strains: dict[str, list[tuple[float | None, dict[str, np.ndarray]]]] = {p: [] for p in times}
    peak = 0.0
    for frame in (frames or [None]):
        stage = read_stage(args.scene, frame)
        for md in stage.meshes:
            if frame is not None and times.get(md.path) == [None]:
                if strains[md.path]:
                    continue  # static mesh: one default value
                t: float | None = None
            else:
                t = frame
            if not (np.all(np.isfinite(md.points)) and np.all(np.isfinite(md.rest))):
                raise RugaError(f"{args.scene}: mesh {md.path} at time {frame}: non-finite points or rest pose "
                                "(no strain can be computed there)")
            values = mesh_strain(md)
            strains[md.path].append((t, values))
            peak = max(peak, float(np.max(np.abs(np.concatenate([values[n] for n in STRAIN_PRIMVARS], axis=1)))))
    record = {"scene": os.path.basename(args.scene), "meshes": sorted(strains), "time_samples": len(frames)}
    write_layer(args.output, args.scene, strains, record)
    print(f"ruga strain: {len(strains)} mesh(es), {max(len(frames), 1)} time sample(s), largest |E| component "
          f"{peak:.3g}", file=sys.stderr)
    print(args.output)
    return 0
