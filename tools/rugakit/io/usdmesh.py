# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""Read the harness's USD contract into NumPy arrays.

The contract (what :func:`read_stage` accepts):

- every ``UsdGeomMesh`` prim on the stage is read; ``points`` may be time-sampled (animation);
- ``faceVertexCounts`` / ``faceVertexIndices`` describe polygons of 3 or more corners;
- ``primvars:st`` is a 2-component float primvar (``texCoord2f[]``) with ``vertex`` (or ``varying``) or
  ``faceVarying`` interpolation, indexed or not;
- the rest pose is the first of ``primvars:Pref``, ``primvars:__Pref`` (RenderMan), ``primvars:pref``
  (``UsdUtilsGetPrefName()``, what maya-usd writes) and ``primvars:rest_position`` (Blender) that is authored
  (``point3f[]``, vertex interpolation, one value per point); without any, the rest pose is ``points`` at the
  stage's start time code, and a note says so;
- optional painted region masks: the float primvars of :data:`MASK_PRIMVARS` (``primvars:region`` and
  ``primvars:region2``, the wrinkles' Region Mask and Region 2 Mask, and ``primvars:map1_region`` ...
  ``map4_region``, the wrinkle maps' regions; ``vertex`` interpolation, one value per point, matched by name as a
  renderer binds a primvar to a ``lockgeom = 0`` parameter) land in :attr:`MeshData.masks`;
- optional per-vertex strain: the vector primvars of :data:`STRAIN_PRIMVARS` and :data:`STRAIN_CURVATURE`
  (``vertex`` interpolation, one value per point, at the frame; ``tools/ruga strain`` authors them) land in
  :attr:`MeshData.strain`; the harness binds them to the ruga_wrinkles parameters of their names.

Spaces: :attr:`MeshData.points` and :attr:`MeshData.rest` are both in OBJECT space, as authored; the prim's
local-to-world transform at the frame is :attr:`MeshData.transform` (:meth:`MeshData.world_points` applies
it). The shaders compare P and Pref in object space too, so moving, rotating or scaling a mesh's transform
is no strain.

Problems with the file raise :class:`~rugakit.site.errors.RugaError` with a one-line message naming the file.
Non-finite values are not errors: they are passed through for the shaders' robustness tests.
"""

from __future__ import annotations

import json
import math
import os
import re
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..contract.wiring import (MASK_NAMES as MASK_PRIMVARS, REST_NAMES as REST_PRIMVARS, STRAIN_CURVATURE,
                               STRAIN_TENSOR as STRAIN_PRIMVARS)  # looked up in this order
from ..site.bpyenv import ensure_bpy_site
from ..site.errors import RugaError
from .atomic import atomic_output

_FLOAT2_TYPES = ("GfVec2f", "GfVec2d", "GfVec2h")  # float2/texCoord2f and their double/half forms
_FLOAT3_TYPES = ("GfVec3f", "GfVec3d", "GfVec3h")


@dataclass
class MeshData:
    """One mesh of the contract, as float64/int64 NumPy arrays."""

    path: str  # prim path
    points: np.ndarray  # (N,3) deformed pose at the frame, object space (as authored)
    rest: np.ndarray  # (N,3) rest pose, object space (as authored)
    rest_source: str  # "primvars:<one of REST_PRIMVARS>" or "points@<startTimeCode>"
    face_counts: np.ndarray  # (F,)
    face_indices: np.ndarray  # (sum(face_counts),)
    st: np.ndarray  # (K,2)
    st_indices: np.ndarray  # (sum(face_counts),) row of `st` for each face-vertex
    subdivision: str  # subdivisionScheme token; unauthored reads as USD's fallback "catmullClark"
    animated: bool = False  # points has more than one time sample
    transform: np.ndarray = field(default_factory=lambda: np.eye(4))  # local-to-world at the frame (row vectors)
    masks: dict[str, np.ndarray] = field(default_factory=dict)  # MASK_PRIMVARS present: name -> (N,) values
    strain: dict[str, np.ndarray] = field(default_factory=dict)  # STRAIN_PRIMVARS (both or none): name -> (N,3)

    @property
    def rest_name(self) -> str:
        """The rest primvar's name without ``primvars:`` ("Pref" when the rest pose came from points)."""
        return self.rest_source.split(":", 1)[1] if self.rest_source.startswith("primvars:") else "Pref"

    def world_points(self) -> np.ndarray:
        """(N,3) deformed pose in world space (:attr:`transform` applied; non-finite values pass through)."""
        m = np.asarray(self.transform, dtype=np.float64)
        if np.array_equal(m, np.eye(4)):
            return self.points
        with np.errstate(all="ignore"):
            hom = np.concatenate([self.points, np.ones((len(self.points), 1))], axis=1) @ m
            return hom[:, :3] if np.array_equal(m[:, 3], [0, 0, 0, 1]) else hom[:, :3] / hom[:, 3:4]

    def _fan_corners(self) -> np.ndarray:
        """(T,3) face-vertex positions (indices into face_indices) of the fan triangulation."""
        counts = np.asarray(self.face_counts, dtype=np.int64)
        ntri = np.maximum(counts - 2, 0)
        starts = np.cumsum(counts) - counts  # first face-vertex of each face
        first = np.repeat(starts, ntri)
        # k = 1 .. n-2 within each face
        k = np.arange(int(ntri.sum()), dtype=np.int64) - np.repeat(np.cumsum(ntri) - ntri, ntri) + 1
        return np.stack([first, first + k, first + k + 1], axis=1)

    def triangles(self) -> tuple[np.ndarray, np.ndarray]:
        """Fan triangulation (corner 0, k, k+1 of each face): (T,3) vertex indices and (T,3) st indices."""
        corners = self._fan_corners()
        return self.face_indices[corners], self.st_indices[corners]

    def triangle_faces(self) -> np.ndarray:
        """(T,) index of the face each triangle of :meth:`triangles` comes from."""
        counts = np.asarray(self.face_counts, dtype=np.int64)
        return np.repeat(np.arange(len(counts), dtype=np.int64), np.maximum(counts - 2, 0))


@dataclass
class StageData:
    """What :func:`read_stage` found on a stage."""

    path: str
    meshes: list[MeshData]
    meters_per_unit: float
    start: float  # startTimeCode (0 when unauthored, as USD reports)
    end: float  # endTimeCode
    camera: dict[str, Any] | None  # the first UsdGeomCamera (rugakit.io.usdmesh._read_cameras), None without one
    notes: list[str] = field(default_factory=list)
    frame: float | None = None  # time code read; None = no time range: earliest sample / default value
    cameras: list[dict[str, Any]] = field(default_factory=list)  # every camera: the scene's named views


def pxr_modules() -> tuple[Any, Any, Any]:
    """(Usd, UsdGeom, Tf) from bpy's embedded site-packages (deferred: the dataclasses need only NumPy)."""
    ensure_bpy_site()
    from pxr import Tf, Usd, UsdGeom  # bpy's own library: on the path once site.bpyenv puts bpy's site first

    return Usd, UsdGeom, Tf


def _tf_message(exc: BaseException) -> str:
    """The first diagnostic of a pxr Tf.ErrorException, on one line, without file/line boilerplate."""
    text = str(exc)
    msgs = re.findall(r"Error in '.*?' at line \d+ in file .*? : '(.*)'\s*$", text, flags=re.M)
    msg = msgs[0] if msgs else text
    msg = " ".join(msg.split())
    return msg[:300] + ("..." if len(msg) > 300 else "")


def _fmt_time(t: float) -> str:
    """A time code for messages: 1 rather than 1.0."""
    return str(int(t)) if float(t).is_integer() else repr(float(t))


def _as_array(value: Any, dtype: Any, ncomp: int | None) -> np.ndarray:
    """A Vt array (or None) as a NumPy array of shape (n,) or (n, ncomp)."""
    if value is None:
        arr = np.zeros((0,) if ncomp is None else (0, ncomp), dtype=dtype)
    else:
        arr = np.array(value, dtype=dtype)
    if ncomp is None:
        return arr.reshape(-1)
    return arr.reshape(-1, ncomp)


def _check_indices(idx: np.ndarray, bound: int, what: str, where: str) -> None:
    """Raise unless every entry of `idx` lies in [0, bound)."""
    if idx.size and (idx.min() < 0 or idx.max() >= bound):
        bad = idx[(idx < 0) | (idx >= bound)][0]
        raise RugaError(f"{where}: {what} contains index {int(bad)} outside [0, {bound})")


def _read_topology(mesh: Any, time: Any, where: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The mesh's points at ``time`` (object space), faceVertexCounts and faceVertexIndices, checked."""
    pts_local = _as_array(mesh.GetPointsAttr().Get(time), np.float64, 3)
    if pts_local.shape[0] == 0:
        raise RugaError(f"{where} has no points")
    n = pts_local.shape[0]
    counts = _as_array(mesh.GetFaceVertexCountsAttr().Get(time), np.int64, None)
    indices = _as_array(mesh.GetFaceVertexIndicesAttr().Get(time), np.int64, None)
    if counts.size == 0:
        raise RugaError(f"{where} has no faceVertexCounts")
    if counts.min() < 3:
        raise RugaError(f"{where}: faceVertexCounts has a face with {int(counts.min())} vertices (need >= 3)")
    nfv = int(counts.sum())
    if indices.size != nfv:
        raise RugaError(f"{where}: faceVertexIndices has {indices.size} entries, faceVertexCounts sums to {nfv}")
    _check_indices(indices, n, "faceVertexIndices", where)
    return pts_local, counts, indices


def _read_st(api: Any, time: Any, indices: np.ndarray, n: int, where: str) -> tuple[np.ndarray, np.ndarray]:
    """primvars:st's values and, per face-vertex, the index of its value (vertex or faceVarying, indexed or not)."""
    nfv = indices.size
    pv = api.GetPrimvar("st")
    if not pv or not pv.HasAuthoredValue():
        raise RugaError(f"{where} has no primvars:st (the UV map the strain is measured through)")
    tname = pv.GetTypeName()
    if not (tname.isArray and tname.scalarType.type.typeName in _FLOAT2_TYPES):
        raise RugaError(f"{where}: primvars:st has type {tname} (expected texCoord2f[])")
    values = _as_array(pv.Get(time), np.float64, 2)
    interp = pv.GetInterpolation()
    pv_idx = _as_array(pv.GetIndices(time), np.int64, None) if pv.IsIndexed() else None
    if interp in ("vertex", "varying"):  # varying = vertex for a polygon mesh
        count = pv_idx.size if pv_idx is not None else values.shape[0]
        if count != n:
            kind = "indices" if pv_idx is not None else "values"
            raise RugaError(f"{where}: primvars:st ({interp}) has {count} {kind} for {n} points")
        if pv_idx is None:
            return values, indices.copy()
        _check_indices(pv_idx, values.shape[0], "primvars:st indices", where)
        return values, pv_idx[indices]
    if interp != "faceVarying":
        raise RugaError(f"{where}: primvars:st has interpolation '{interp}' (expected vertex or faceVarying)")
    if pv_idx is not None:
        if pv_idx.size != nfv:
            raise RugaError(f"{where}: primvars:st (faceVarying) has {pv_idx.size} indices for {nfv} face-vertices")
        _check_indices(pv_idx, values.shape[0], "primvars:st indices", where)
        return values, pv_idx
    if values.shape[0] != nfv:
        raise RugaError(f"{where}: primvars:st (faceVarying) has {values.shape[0]} values for {nfv} face-vertices")
    return values, np.arange(nfv, dtype=np.int64)


def _read_rest(mesh: Any, api: Any, time: Any, rest_time: Any, n: int, scheme: str, where: str,
               notes: list[str]) -> tuple[np.ndarray, str]:
    """The rest pose and where it came from: the first rest primvar authored (REST_PRIMVARS), else the points at
    ``rest_time`` (noted)."""
    path = str(mesh.GetPrim().GetPath())
    for name in REST_PRIMVARS:
        rp = api.GetPrimvar(name)
        if not (rp and rp.HasAuthoredValue()):
            continue
        rtype = rp.GetTypeName()
        if not (rtype.isArray and rtype.scalarType.type.typeName in _FLOAT3_TYPES):
            raise RugaError(f"{where}: primvars:{name} has type {rtype} (expected point3f[])")
        rinterp = rp.GetInterpolation()
        if rinterp not in ("vertex", "varying"):
            raise RugaError(f"{where}: primvars:{name} has interpolation '{rinterp}' (expected vertex)")
        rest = _as_array(rp.ComputeFlattened(time), np.float64, 3)
        if rest.shape[0] != n:
            raise RugaError(f"{where}: primvars:{name} has {rest.shape[0]} values for {n} points")
        if rinterp == "varying" and scheme != "none":
            notes.append(f"mesh {path}: primvars:{name} is varying on a {scheme} subdivision surface: a "
                         "renderer interpolates it linearly while it subdivides P, which reads as strain at "
                         "rest; author it with vertex interpolation (the harness subdivides it like P)")
        return rest, f"primvars:{name}"
    if rest_time.IsEarliestTime():  # no authored time range: the first sample, else the default value
        samples = mesh.GetPointsAttr().GetTimeSamples()
        rest_label = _fmt_time(samples[0]) if samples else "default"
    else:
        rest_label = _fmt_time(rest_time.GetValue())
    rest = _as_array(mesh.GetPointsAttr().Get(rest_time), np.float64, 3)
    if rest.shape[0] != n:
        raise RugaError(f"{where}: points at {rest_label} has {rest.shape[0]} values, at the frame {n}")
    notes.append(f"mesh {path} has no rest primvar ({', '.join(REST_PRIMVARS)}); rest pose = points at time "
                 f"{rest_label}")
    return rest, f"points@{rest_label}"


def _vertex_primvars(api: Any, names: tuple[str, ...], time: Any, n: int, where: str, types: tuple[str, ...],
                     width: int | None, expected: str) -> dict[str, np.ndarray]:
    """The per-vertex primvars of ``names`` the mesh authors (scalar type in ``types``, ``width`` components),
    checked: name -> (n,) or (n, width) values."""
    found = {}
    for name in names:
        pv = api.GetPrimvar(name)
        if not (pv and pv.HasAuthoredValue()):
            continue
        ptype = pv.GetTypeName()
        if not (ptype.isArray and ptype.scalarType.type.typeName in types):
            raise RugaError(f"{where}: primvars:{name} has type {ptype} (expected {expected})")
        if pv.GetInterpolation() not in ("vertex", "varying"):
            raise RugaError(f"{where}: primvars:{name} has interpolation '{pv.GetInterpolation()}' (expected vertex)")
        vals = _as_array(pv.ComputeFlattened(time), np.float64, width)
        if vals.shape[0] != n:
            raise RugaError(f"{where}: primvars:{name} has {vals.shape[0]} values for {n} points")
        found[name] = vals
    return found


def _read_mesh(prim: Any, time: Any, rest_time: Any, where: str, notes: list[str]) -> MeshData:
    """Read one UsdGeomMesh prim at `time` (rest fallback: points at `rest_time`); `where` prefixes messages."""
    UsdGeom = pxr_modules()[1]
    mesh = UsdGeom.Mesh(prim)
    points, counts, indices = _read_topology(mesh, time, where)
    n = points.shape[0]
    # World transform of the deformed pose (row vectors, as Gf.Matrix4d); the points stay in object space.
    m = np.array(UsdGeom.Xformable(prim).ComputeLocalToWorldTransform(time), dtype=np.float64)
    api = UsdGeom.PrimvarsAPI(prim)
    values, st_indices = _read_st(api, time, indices, n, where)
    scheme = str(mesh.GetSubdivisionSchemeAttr().Get())  # fallback value "catmullClark" when unauthored
    rest, rest_source = _read_rest(mesh, api, time, rest_time, n, scheme, where, notes)
    masks = _vertex_primvars(api, MASK_PRIMVARS, time, n, where, ("float",), None, "float[]")
    strain = _vertex_primvars(api, STRAIN_PRIMVARS + (STRAIN_CURVATURE,), time, n, where, _FLOAT3_TYPES, 3,
                              "vector3f[]")
    if strain and not all(s in strain for s in STRAIN_PRIMVARS):
        have = [s for s in STRAIN_PRIMVARS + (STRAIN_CURVATURE,) if s in strain]
        raise RugaError(f"{where}: primvars:{have[0]} without primvars:"
                        f"{[s for s in STRAIN_PRIMVARS if s not in strain][0]} (the strain needs both of "
                        f"{', '.join(STRAIN_PRIMVARS)})")
    return MeshData(path=str(prim.GetPath()), points=points, rest=rest, rest_source=rest_source, face_counts=counts,
                    face_indices=indices, st=values, st_indices=st_indices, subdivision=scheme, transform=m,
                    animated=mesh.GetPointsAttr().GetNumTimeSamples() > 1, masks=masks, strain=strain)


def _read_cameras(stage: Any, time: Any) -> list[dict[str, Any]]:
    """Every UsdGeomCamera on the stage in traversal order, as plain dicts: path, name, transform (4x4, row
    vectors), focal length and apertures, projection, clipping range, and what Ruga's scenes add to a named
    view in the prim's customData: ``ruga:frame`` (the frame the view is meant for) and its doc."""
    UsdGeom = pxr_modules()[1]
    cams = []
    for prim in stage.Traverse():
        if prim.IsA(UsdGeom.Camera):
            cam = UsdGeom.Camera(prim)
            clip = cam.GetClippingRangeAttr().Get(time)
            frame = prim.GetCustomDataByKey("ruga:frame")
            cams.append({
                "path": str(prim.GetPath()),
                "name": prim.GetName(),
                "doc": prim.GetDocumentation(),
                "frame": None if frame is None else float(frame),
                "projection": str(cam.GetProjectionAttr().Get(time) or "perspective"),
                "transform": np.array(cam.ComputeLocalToWorldTransform(time), dtype=np.float64),
                "focal_length": float(cam.GetFocalLengthAttr().Get(time)),
                "horizontal_aperture": float(cam.GetHorizontalApertureAttr().Get(time)),
                "vertical_aperture": float(cam.GetVerticalApertureAttr().Get(time)),
                "clipping_range": (float(clip[0]), float(clip[1])),
            })
    return cams


def read_stage(path: str, frame: float | None = None) -> StageData:
    """Read every mesh (and the first camera) of the USD file `path` at time code `frame`.

    `frame` None reads the stage's start time code when the stage authors a time range, else the earliest
    time sample (the default value where there are none); the rest-pose fallback uses the same time. A frame
    outside [start, end] is read (USD holds the nearest sample) and noted.
    """
    if not os.path.exists(path):
        raise RugaError(f"{path}: no such file")
    if os.path.isdir(path):
        raise RugaError(f"{path}: is a directory, not a USD file")
    if os.path.getsize(path) == 0:
        raise RugaError(f"{path}: file is empty")
    Usd, UsdGeom, Tf = pxr_modules()
    try:
        stage = Usd.Stage.Open(path)
    except Tf.ErrorException as exc:
        raise RugaError(f"{path}: not a readable USD file ({_tf_message(exc)})") from None
    if stage is None:
        raise RugaError(f"{path}: not a readable USD file")

    notes: list[str] = []
    has_range = stage.HasAuthoredTimeCodeRange()
    start, end = float(stage.GetStartTimeCode()), float(stage.GetEndTimeCode())
    rest_time = Usd.TimeCode(start) if has_range else Usd.TimeCode.EarliestTime()
    if frame is None:
        time = rest_time
    else:
        if not math.isfinite(frame):
            raise RugaError(f"{path}: frame {frame} is not a finite time code")
        time = Usd.TimeCode(float(frame))
        if has_range and not (start <= frame <= end):
            notes.append(
                f"frame {_fmt_time(frame)} is outside the stage's time range "
                f"[{_fmt_time(start)}, {_fmt_time(end)}]; USD holds the nearest sample"
            )

    meshes = [
        _read_mesh(prim, time, rest_time, f"{path}: mesh {prim.GetPath()}", notes)
        for prim in stage.Traverse()
        if prim.IsA(UsdGeom.Mesh)
    ]
    if not meshes:
        raise RugaError(f"{path}: no UsdGeomMesh prims on the stage")
    cameras = _read_cameras(stage, time)
    return StageData(
        path=path,
        meshes=meshes,
        meters_per_unit=float(UsdGeom.GetStageMetersPerUnit(stage)),
        start=start,
        end=end,
        camera=cameras[0] if cameras else None,
        notes=notes,
        frame=None if time.IsEarliestTime() or time.IsDefault() else float(time.GetValue()),
        cameras=cameras,
    )


#: a mesh is at its rest pose when no point is further than this share of its size from the rest pose rigidly
#: moved onto it
REST_TOLERANCE = 1e-6


def _rigid_residual(rest: np.ndarray, points: np.ndarray) -> float:
    """Largest distance between `points` and `rest` moved onto them by the best rigid motion (Kabsch), over the
    rest pose's size: 0 for a mesh that is only moved, rotated or not animated at all."""
    if points.shape != rest.shape or not len(rest) or not (np.isfinite(points).all() and np.isfinite(rest).all()):
        return math.inf  # not comparable: no claim that the frame is the rest pose
    a, b = rest - rest.mean(0), points - points.mean(0)
    u, _, vt = np.linalg.svd(a.T @ b)
    d = np.sign(np.linalg.det(u @ vt)) or 1.0
    rot = u @ np.diag([1.0, 1.0, d]) @ vt
    size = max(float(np.ptp(rest, axis=0).max()), 1e-30)
    return float(np.abs(a @ rot - b).max()) / size


def _static_stage(data: StageData) -> bool:
    """Every mesh of ``data`` at its rest pose at the frame read (up to a rigid motion), none carrying strain."""
    return not (any(md.strain for md in data.meshes)
                or any(_rigid_residual(md.rest, md.points) > REST_TOLERANCE for md in data.meshes))


def _deforming_times(data: StageData, times: list[float] | None = None) -> set[float]:
    """Of ``times`` (default: the meshes' points time samples), those at which some mesh of ``data`` is away from
    its rest pose by more than a rigid motion (the stage is opened again to read them)."""
    Usd, UsdGeom, _ = pxr_modules()
    stage = Usd.Stage.Open(data.path)
    deforming: set[float] = set()
    for md in data.meshes:
        attr = UsdGeom.Mesh(stage.GetPrimAtPath(md.path)).GetPointsAttr()
        for t in attr.GetTimeSamples() if times is None else times:
            pts = np.asarray(attr.Get(Usd.TimeCode(t)), dtype=np.float64)
            if _rigid_residual(md.rest, pts) > REST_TOLERANCE:
                deforming.add(float(t))
    return deforming


def rest_frame_warning(data: StageData) -> str | None:
    """When every mesh of a stage read by :func:`read_stage` is at its rest pose at the frame read (and none
    carries per-vertex strain), the warning that nothing will fold, naming the time samples at which the meshes
    do deform."""
    if not _static_stage(data):
        return None
    deforming = _deforming_times(data)
    at = "the start" if data.frame is None else f"frame {_fmt_time(data.frame)}"
    if not deforming:
        return f"{at} is the rest pose and no mesh deforms at any time sample: nothing will fold"
    frames = sorted(deforming)
    span = _fmt_time(frames[0]) if len(frames) == 1 else f"{_fmt_time(frames[0])}-{_fmt_time(frames[-1])}"
    return f"{at} is the rest pose (every mesh matches its rest pose up to a rigid motion): nothing will fold; " \
           f"the meshes deform at frames {span} (--frame)"


def rest_frames_warning(data: StageData, frames: list[float]) -> str | None:
    """For a bake of several ``frames`` of the stage read by :func:`read_stage`: the warning naming those of them
    at which every mesh is at its rest pose (nothing folds there), or None; none is at rest where a mesh carries
    per-vertex strain."""
    if any(md.strain for md in data.meshes):
        return None
    deforming = _deforming_times(data, frames)
    at_rest = [f for f in frames if f not in deforming]
    if not at_rest:
        return None
    listed = ", ".join(_fmt_time(f) for f in at_rest[:6]) + (", ..." if len(at_rest) > 6 else "")
    one = len(at_rest) == 1
    return f"{len(at_rest)} of the {len(frames)} frames baked {'is' if one else 'are'} the rest pose (every mesh " \
           f"matches its rest pose up to a rigid motion), so nothing folds there: frame{'' if one else 's'} {listed}"


def overlay_layer(path: str, scene: str, key: str, record: dict[str, Any], comment: str) -> Any:
    """A new anonymous text layer to be written at `path` that sublayers `scene` (by its path relative to `path`'s
    directory), its custom layer data ``{key: record as JSON}`` and `comment`: the start of a layer that adds
    primvars to a scene's meshes with ``over`` specs (tools/ruga facemask, tools/ruga strain). Write it with
    :func:`export_layer`."""
    ensure_bpy_site()
    from pxr import Sdf  # bpy's own library: on the path once site.bpyenv puts bpy's site first

    layer = Sdf.Layer.CreateAnonymous(".usda")
    layer.subLayerPaths.append(os.path.relpath(os.path.abspath(scene), os.path.dirname(os.path.abspath(path))))
    layer.customLayerData = {key: json.dumps(record, sort_keys=True)}
    layer.comment = comment
    return layer


def export_layer(layer: Any, path: str) -> None:
    """Write `layer` to `path` through a temporary file (a failed run leaves `path` untouched)."""
    with atomic_output(path) as tmp:
        if not layer.Export(tmp):
            raise RugaError(f"{path}: USD could not write the layer")
