# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""A reference scene as data and as text USD: its meshes (rest and deformed pose, UVs, primvars), its named views,
its time range and analytic record (:class:`Scene`), the mesh builders the generators share (grid, cylinder,
sphere), and the deterministic text layer rugakit.author.scenes writes for each (:func:`scene_text`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..io.usdmesh import MeshData
from ..reference.motions import CYL_LENGTH, CYL_RADIUS, SPHERE_RADIUS
from ..site.bpyenv import ensure_bpy_site


FPS = 24.0
FOCAL = 0.5  # tenths of a metre: 50 mm
APERTURE = 0.36  # 36 mm, square
TAN_HALF_FOV = 0.5 * APERTURE / FOCAL
PLANE_N = 16


@dataclass
class SceneMesh:
    """A mesh as the generator builds it, in float64 (the files store float32)."""

    name: str  # prim name under /World
    rest: np.ndarray  # (N,3), authored as primvars:Pref
    face_counts: np.ndarray
    face_indices: np.ndarray
    st: np.ndarray  # (K,2) primvars:st values
    st_interpolation: str  # "vertex" or "faceVarying"
    st_indices: np.ndarray | None  # primvars:st indices, None when not indexed
    subdivision: str = "none"
    points: np.ndarray | None = None  # static deformed pose (default value)
    samples: dict[int, np.ndarray] | None = None  # frame -> points, for animated meshes

    def points_at(self, frame: float | None = None) -> np.ndarray:
        """Deformed pose at `frame`, resolved as USD does (held at the ends, linear in between)."""
        if self.samples is None:
            assert self.points is not None
            return self.points
        times = sorted(self.samples)
        f = times[0] if frame is None else min(max(float(frame), times[0]), times[-1])
        hi = next(t for t in times if t >= f)
        lo = max(t for t in times if t <= f)
        if hi == lo:
            return self.samples[hi]
        w = (f - lo) / (hi - lo)
        return (1.0 - w) * self.samples[lo] + w * self.samples[hi]

    def meshdata(self, frame: float | None = None) -> MeshData:
        """The float64 :class:`MeshData` that reading this mesh's file would give (up to float32 rounding)."""
        if self.st_interpolation == "vertex":
            st_idx = self.face_indices.copy() if self.st_indices is None else self.st_indices[self.face_indices]
        else:
            st_idx = np.arange(self.face_indices.size) if self.st_indices is None else self.st_indices.copy()
        return MeshData(
            path=f"/World/{self.name}",
            points=np.array(self.points_at(frame), dtype=np.float64),
            rest=np.array(self.rest, dtype=np.float64),
            rest_source="primvars:Pref",
            face_counts=self.face_counts.copy(),
            face_indices=self.face_indices.copy(),
            st=np.array(self.st, dtype=np.float64),
            st_indices=st_idx,
            subdivision=self.subdivision,
            animated=self.samples is not None and len(self.samples) > 1,
        )


@dataclass(frozen=True)
class View:
    """A named camera view kept with a scene (``/World/Cameras/<name>``; ``ruga render --camera NAME``)."""

    name: str
    eye: tuple[float, float, float]  # scene units, Z up
    target: tuple[float, float, float]
    lens: float  # mm on a 36 mm wide back (horizontal field of view 2 atan(18 / lens))
    frame: float  # the frame the view is meant for (customData ruga:frame)
    doc: str


@dataclass
class Scene:
    """One reference scene: meshes, time range, camera view and the analytic description."""

    name: str  # file stem
    doc: str  # analytic strain, human-readable
    meshes: list[SceneMesh]
    start: float = 1.0
    end: float = 1.0
    view: str = "top"  # "top" (from +Z) or "side" (from -Y)
    layer_data: dict[str, Any] = field(default_factory=dict)
    base: str | None = None  # sublayer this layer (a path relative to scenes/) and only override each mesh's
    #                          subdivisionScheme (``overrides``: prim path -> scheme; default: the meshes')
    overrides: dict[str, str] = field(default_factory=dict)
    views: tuple[View, ...] = ()  # named cameras under /World/Cameras
    fps: float = FPS

    def all_points(self) -> np.ndarray:
        """Every deformed position over all frames (for camera framing)."""
        return np.concatenate(
            [p for m in self.meshes for p in (m.samples.values() if m.samples else [m.points])], axis=0
        )


def grid_plane(width: float, height: float, n: int = PLANE_N) -> SceneMesh:
    """n×n quads centred at the origin in XY, CCW seen from +Z; st spans [0,1]² (vertex interpolation)."""
    xs = np.linspace(-0.5 * width, 0.5 * width, n + 1)
    ys = np.linspace(-0.5 * height, 0.5 * height, n + 1)
    X, Y = np.meshgrid(xs, ys)  # row j = y index
    rest = np.stack([X.ravel(), Y.ravel(), np.zeros(X.size)], axis=1)
    st = np.stack([(X.ravel() + 0.5 * width) / width, (Y.ravel() + 0.5 * height) / height], axis=1)
    j, i = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    v0 = (j * (n + 1) + i).ravel()
    faces = np.stack([v0, v0 + 1, v0 + n + 2, v0 + n + 1], axis=1).ravel()
    return SceneMesh(
        name="Plane",
        rest=rest,
        face_counts=np.full(n * n, 4, dtype=np.int64),
        face_indices=faces.astype(np.int64),
        st=st,
        st_interpolation="vertex",
        st_indices=None,
    )


def cylinder(nu: int, nv: int, subdivision: str) -> SceneMesh:
    """Open cylinder about Z (radius CYL_RADIUS, z in ±CYL_LENGTH/2): nu segments around, nv along.

    Points are welded (nu per ring); st is faceVarying indexed over an (nu+1)×(nv+1) grid,
    s = θ/2π with a seam at θ = 0 (s = 1 on the last column), t = (z + L/2)/L.
    """
    theta = 2.0 * math.pi * np.arange(nu) / nu
    z = -0.5 * CYL_LENGTH + CYL_LENGTH * np.arange(nv + 1) / nv
    Z, T = np.meshgrid(z, theta, indexing="ij")  # ring k, column j
    rest = np.stack([CYL_RADIUS * np.cos(T).ravel(), CYL_RADIUS * np.sin(T).ravel(), Z.ravel()], axis=1)
    S, Tt = np.meshgrid(np.arange(nu + 1) / nu, np.arange(nv + 1) / nv)
    st = np.stack([S.ravel(), Tt.ravel()], axis=1)
    k, j = np.meshgrid(np.arange(nv), np.arange(nu), indexing="ij")
    k, j = k.ravel(), j.ravel()
    jn = (j + 1) % nu
    faces = np.stack([k * nu + j, k * nu + jn, (k + 1) * nu + jn, (k + 1) * nu + j], axis=1).ravel()
    w = nu + 1
    st_idx = np.stack([k * w + j, k * w + j + 1, (k + 1) * w + j + 1, (k + 1) * w + j], axis=1).ravel()
    return SceneMesh(
        name="Cylinder",
        rest=rest,
        face_counts=np.full(nu * nv, 4, dtype=np.int64),
        face_indices=faces.astype(np.int64),
        st=st,
        st_interpolation="faceVarying",
        st_indices=st_idx.astype(np.int64),
        subdivision=subdivision,
    )


def uv_sphere(nu: int, nv: int) -> SceneMesh:
    """UV sphere of radius SPHERE_RADIUS: nu segments around, nv bands pole to pole, welded poles.

    The pole bands are triangles (3-gons), the rest quads. st is faceVarying, not indexed (one value per
    face-vertex): lat-long s = θ/2π (seam at θ = 0), t = 1 − φ/π (north pole t = 1); a pole corner gets the
    s of its triangle's middle, as Blender's UV sphere does.
    """
    phi = math.pi * np.arange(1, nv) / nv
    theta = 2.0 * math.pi * np.arange(nu) / nu
    P, T = np.meshgrid(phi, theta, indexing="ij")
    ring = np.stack([np.sin(P) * np.cos(T), np.sin(P) * np.sin(T), np.cos(P)], axis=-1).reshape(-1, 3)
    rest = SPHERE_RADIUS * np.concatenate([[[0.0, 0.0, 1.0]], ring, [[0.0, 0.0, -1.0]]], axis=0)
    south = 1 + (nv - 1) * nu

    def pid(i: int, j: int) -> int:
        return 1 + (i - 1) * nu + (j % nu)

    counts: list[int] = []
    idx: list[int] = []
    st: list[tuple[float, float]] = []
    for j in range(nu):  # north cap
        counts.append(3)
        idx += [0, pid(1, j), pid(1, j + 1)]
        st += [((j + 0.5) / nu, 1.0), (j / nu, 1.0 - 1.0 / nv), ((j + 1) / nu, 1.0 - 1.0 / nv)]
    for i in range(1, nv - 1):
        for j in range(nu):
            counts.append(4)
            idx += [pid(i, j), pid(i + 1, j), pid(i + 1, j + 1), pid(i, j + 1)]
            t0, t1 = 1.0 - i / nv, 1.0 - (i + 1) / nv
            st += [(j / nu, t0), (j / nu, t1), ((j + 1) / nu, t1), ((j + 1) / nu, t0)]
    for j in range(nu):  # south cap
        counts.append(3)
        idx += [pid(nv - 1, j), south, pid(nv - 1, j + 1)]
        st += [(j / nu, 1.0 / nv), ((j + 0.5) / nu, 0.0), ((j + 1) / nu, 1.0 / nv)]
    return SceneMesh(
        name="Sphere",
        rest=rest,
        face_counts=np.array(counts, dtype=np.int64),
        face_indices=np.array(idx, dtype=np.int64),
        st=np.array(st, dtype=np.float64),
        st_interpolation="faceVarying",
        st_indices=None,
    )


def _camera_placement(scene: Scene) -> tuple[np.ndarray, tuple[float, float, float], tuple[float, float]]:
    """Camera position, rotateXYZ (degrees) and clipping range framing every frame's points."""
    pts = scene.all_points()
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    centre, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
    if scene.view == "top":  # look down -Z: image axes X, Y
        axis, image_half, rot = np.array([0.0, 0.0, 1.0]), max(half[0], half[1]), (0.0, 0.0, 0.0)
        depth = half[2]
    else:  # from -Y looking along +Y, Z up: rotateX 90° turns the camera's -Z into +Y
        axis, image_half, rot = np.array([0.0, -1.0, 0.0]), max(half[0], half[2]), (90.0, 0.0, 0.0)
        depth = half[1]
    dist = depth + 1.15 * image_half / TAN_HALF_FOV  # 15% margin
    pos = np.round(centre + dist * axis, 4)
    near = round(max(0.25 * (dist - depth), 1e-3), 4)
    far = round(4.0 * (dist + depth), 4)
    return pos, rot, (near, far)


def scene_text(scene: Scene) -> str:
    """The scene as text USD (deterministic)."""
    ensure_bpy_site()
    from pxr import Gf, Sdf, Usd, UsdGeom, Vt  # bpy's own library: on the path once site.bpyenv puts bpy's site first

    stage = Usd.Stage.CreateInMemory()
    layer = stage.GetRootLayer()
    layer.documentation = scene.doc
    data: dict[str, Any] = {
        "ruga:scene": scene.name,
        "ruga:generator": "python -m rugakit.author.scenes",
        "ruga:analytic": " ".join(scene.doc.split()),
    }
    for key, value in scene.layer_data.items():
        data[key] = Gf.Vec2d(*value) if isinstance(value, tuple) else value
    layer.customLayerData = data
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.z)
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    stage.SetStartTimeCode(scene.start)
    stage.SetEndTimeCode(scene.end)
    stage.SetTimeCodesPerSecond(scene.fps)
    stage.SetFramesPerSecond(scene.fps)
    if scene.base:
        stage.SetDefaultPrim(stage.OverridePrim("/World"))
        for path, scheme in (scene.overrides or {f"/World/{m.name}": m.subdivision for m in scene.meshes}).items():
            over = stage.OverridePrim(path)
            over.CreateAttribute("subdivisionScheme", Sdf.ValueTypeNames.Token, custom=False,
                                 variability=Sdf.VariabilityUniform).Set(scheme)
        _write_views(stage, scene.views)
        # the sublayer goes on a copy no stage composes: its path is relative to the file the text is written
        # to, which an in-memory stage cannot resolve (USD would warn that it cannot load it)
        out = Sdf.Layer.CreateAnonymous(".usda")
        out.TransferContent(layer)
        out.subLayerPaths.append(scene.base)
        return out.ExportToString()
    world = UsdGeom.Xform.Define(stage, "/World")
    stage.SetDefaultPrim(world.GetPrim())

    def vec3f(a: np.ndarray) -> Any:
        return Vt.Vec3fArray.FromNumpy(np.ascontiguousarray(a, dtype=np.float32))

    def extent(a: np.ndarray) -> Any:
        a32 = np.asarray(a, dtype=np.float32)
        return vec3f(np.stack([a32.min(axis=0), a32.max(axis=0)]))

    for m in scene.meshes:
        mesh = UsdGeom.Mesh.Define(stage, f"/World/{m.name}")
        mesh.CreateFaceVertexCountsAttr(Vt.IntArray.FromNumpy(m.face_counts.astype(np.int32)))
        mesh.CreateFaceVertexIndicesAttr(Vt.IntArray.FromNumpy(m.face_indices.astype(np.int32)))
        mesh.CreateSubdivisionSchemeAttr(m.subdivision)
        pts_attr, ext_attr = mesh.CreatePointsAttr(), mesh.CreateExtentAttr()
        if m.samples is None:
            pts_attr.Set(vec3f(m.points))
            ext_attr.Set(extent(m.points))
        else:
            for f, p in sorted(m.samples.items()):
                pts_attr.Set(vec3f(p), Usd.TimeCode(f))
                ext_attr.Set(extent(p), Usd.TimeCode(f))
        api = UsdGeom.PrimvarsAPI(mesh.GetPrim())
        interp = UsdGeom.Tokens.vertex if m.st_interpolation == "vertex" else UsdGeom.Tokens.faceVarying
        st = api.CreatePrimvar("st", Sdf.ValueTypeNames.TexCoord2fArray, interp)
        st.Set(Vt.Vec2fArray.FromNumpy(np.ascontiguousarray(m.st, dtype=np.float32)))
        if m.st_indices is not None:
            st.SetIndices(Vt.IntArray.FromNumpy(m.st_indices.astype(np.int32)))
        pref = api.CreatePrimvar("Pref", Sdf.ValueTypeNames.Point3fArray, UsdGeom.Tokens.vertex)
        pref.Set(vec3f(m.rest))

    pos, rot, clip = _camera_placement(scene)
    cam = UsdGeom.Camera.Define(stage, "/World/Camera")
    cam.AddTranslateOp().Set(Gf.Vec3d(*pos.tolist()))
    if any(rot):
        cam.AddRotateXYZOp().Set(Gf.Vec3f(*rot))
    cam.CreateProjectionAttr(UsdGeom.Tokens.perspective)
    cam.CreateFocalLengthAttr(FOCAL)
    cam.CreateHorizontalApertureAttr(APERTURE)
    cam.CreateVerticalApertureAttr(APERTURE)
    cam.CreateClippingRangeAttr(Gf.Vec2f(*clip))
    _write_views(stage, scene.views)
    return layer.ExportToString()


def look_at_matrix(eye: tuple[float, float, float], target: tuple[float, float, float]) -> np.ndarray:
    """The 4x4 camera-to-world transform (USD's row-vector convention) of a camera at ``eye`` looking at
    ``target``: its -Z along the view, its +Y as near world +Z as the view allows (world +Y when looking
    straight up or down)."""
    e, f = np.asarray(eye, dtype=np.float64), np.asarray(target, dtype=np.float64) - np.asarray(eye, dtype=np.float64)
    f /= np.linalg.norm(f)
    up = np.array([0.0, 0.0, 1.0]) if abs(f[2]) < 0.999 else np.array([0.0, 1.0, 0.0])
    right = np.cross(f, up)
    right /= np.linalg.norm(right)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3], m[3, :3] = right, np.cross(right, f), -f, e
    return m


def _write_views(stage: Any, views: tuple[View, ...]) -> None:
    """Each view as a UsdGeomCamera ``/World/Cameras/<name>``: its look-at transform, its lens on the 36 mm
    back (tenths of a scene unit), its frame in customData ``ruga:frame`` and its doc."""
    from pxr import Gf, UsdGeom  # bpy's own library: on the path once site.bpyenv puts bpy's site first

    if not views:
        return
    UsdGeom.Scope.Define(stage, "/World/Cameras")
    for v in views:
        cam = UsdGeom.Camera.Define(stage, f"/World/Cameras/{v.name}")
        m = np.round(look_at_matrix(v.eye, v.target), 6)
        cam.AddTransformOp().Set(Gf.Matrix4d(*m.ravel().tolist()))
        cam.CreateProjectionAttr(UsdGeom.Tokens.perspective)
        cam.CreateFocalLengthAttr(v.lens / 100.0)
        cam.CreateHorizontalApertureAttr(APERTURE)
        cam.CreateVerticalApertureAttr(APERTURE)
        dist = float(np.linalg.norm(np.subtract(v.target, v.eye)))
        cam.CreateClippingRangeAttr(Gf.Vec2f(round(dist * 1e-3, 6), round(dist * 100, 4)))
        cam.GetPrim().SetCustomDataByKey("ruga:frame", float(v.frame))
        cam.GetPrim().SetDocumentation(v.doc)
