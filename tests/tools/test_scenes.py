# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""The reference scenes: committed files up to date, USD structure, and strains equal to the analytic ones."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from rugakit.author import scenes as S
from rugakit.reference import motions as M
from rugakit.reference.strain import MEASURES, MODELS, triangle_strains
from rugakit.io.usdmesh import MeshData, read_stage

PLANES = [n for n in S.SCENES if n.startswith("plane_")]
CONFORMAL_PLANES = [n for n in PLANES if n != "plane_nonconformal"]
EPS32 = 2.0**-24  # float32 unit roundoff


def scene_path(repo: Path, name: str) -> str:
    """The committed file of a scene."""
    return str(repo / "scenes" / f"{name}.usda")


def principal(res: dict) -> tuple[np.ndarray, np.ndarray]:
    """(σ1, σ2) from a strain dict (ε_s = σ1 − 1, ε_c = 1/σ2 − 1)."""
    return res["stretch"] + 1.0, 1.0 / (res["compression"] + 1.0)


def float32_bound(mesh: MeshData) -> float:
    """Worst-case stretch error from storing coordinates as float32: a few ulps over the shortest edge."""
    vi, _ = mesh.triangles()
    r = mesh.rest[vi]
    edges = np.linalg.norm(r - np.roll(r, 1, axis=1), axis=-1)
    scale = max(np.abs(mesh.points).max(), np.abs(mesh.rest).max())
    return 8.0 * EPS32 * scale / edges.min()


def test_committed_scenes_up_to_date(repo: Path) -> None:
    """`python -m rugakit.author.scenes --check` passes on the committed scenes (and so generation is deterministic)."""
    env = dict(os.environ, PYTHONPATH=str(repo / "tools"))
    proc = subprocess.run(
        [sys.executable, "-m", "rugakit.author.scenes", "--check"], cwd=repo, env=env, capture_output=True, text=True
    )
    assert proc.returncode == 0, proc.stderr


def test_check_reports_missing_and_changed(tmp_path: Path) -> None:
    """check_scenes names files that are missing or differ, and not the ones that match."""
    S.write_scenes(tmp_path, ["plane_rest", "plane_biaxial"])
    p = tmp_path / "plane_biaxial.usda"
    p.write_text(p.read_text().replace("1.3", "1.31", 1))
    bad = S.check_scenes(tmp_path)
    assert "plane_biaxial.usda" in bad and "plane_rest.usda" not in bad
    assert set(bad) == {f"{n}.usda" for n in S.COMMITTED} - {"plane_rest.usda"}


@pytest.mark.parametrize("name", list(S.REFERENCE))
def test_scene_structure(repo: Path, name: str) -> None:
    """The USD contract of every committed scene, checked with pxr directly."""
    from pxr import Usd, UsdGeom

    stage = Usd.Stage.Open(scene_path(repo, name))
    assert UsdGeom.GetStageUpAxis(stage) == "Z"
    assert UsdGeom.GetStageMetersPerUnit(stage) == 1.0
    assert stage.GetTimeCodesPerSecond() == 24
    assert stage.GetDefaultPrim().GetPath() == "/World" and stage.GetDefaultPrim().IsA(UsdGeom.Xform)
    meshes = [p for p in stage.Traverse() if p.IsA(UsdGeom.Mesh)]
    assert len(meshes) == 1 and meshes[0].GetParent().GetPath() == "/World"
    mesh = UsdGeom.Mesh(meshes[0])
    api = UsdGeom.PrimvarsAPI(meshes[0])
    st, pref = api.GetPrimvar("st"), api.GetPrimvar("Pref")
    assert str(st.GetTypeName()) == "texCoord2f[]"
    assert str(pref.GetTypeName()) == "point3f[]" and pref.GetInterpolation() == "vertex"
    expected_scheme = "catmullClark" if name == "elbow" else "none"
    assert mesh.GetSubdivisionSchemeAttr().Get() == expected_scheme
    assert UsdGeom.Camera.Get(stage, "/World/Camera")
    data = stage.GetRootLayer().customLayerData
    assert data["ruga:scene"] == name and len(data["ruga:analytic"]) > 20
    assert stage.GetRootLayer().documentation
    samples = mesh.GetPointsAttr().GetTimeSamples()
    if name.startswith("plane_"):
        assert samples == [] and (stage.GetStartTimeCode(), stage.GetEndTimeCode()) == (1, 1)
        s1, s2 = data["ruga:principalStretches"]
        ref = M.plane_analytic(name)
        assert (s1, s2) == pytest.approx((ref["sigma1"], ref["sigma2"]))
    elif name == "sphere_squash":
        assert samples == [1, 2]
    elif name == "bend_rings":
        assert samples == [] and (stage.GetStartTimeCode(), stage.GetEndTimeCode()) == (1, 1)
    elif name == "compress_sweep":  # frame k shortened by COMPRESS_SWEEP[k - 1] along x, from the file's points
        assert samples == list(range(1, len(M.COMPRESS_SWEEP) + 1))
        rest = np.array(pref.Get(), dtype=np.float64)
        for k, e in enumerate(M.COMPRESS_SWEEP):
            pts = np.array(mesh.GetPointsAttr().Get(k + 1), dtype=np.float64)
            assert np.allclose(pts[:, 0], (1 - e) * rest[:, 0], atol=1e-7) and np.allclose(pts[:, 1:], rest[:, 1:])
    else:
        assert samples == list(range(1, 26)) and (stage.GetStartTimeCode(), stage.GetEndTimeCode()) == (1, 25)


@pytest.mark.parametrize("name", list(S.REFERENCE))
def test_camera_frames_mesh(repo: Path, name: str) -> None:
    """Every point of the mesh at the first, middle and last frame projects inside the image and clip range."""
    sd = read_stage(scene_path(repo, name))
    frames = sorted({sd.start, round(0.5 * (sd.start + sd.end)), sd.end})
    for f in frames:
        sd = read_stage(scene_path(repo, name), f)
        cam = sd.camera
        assert cam is not None
        inv = np.linalg.inv(cam["transform"])
        p = np.concatenate([sd.meshes[0].points, np.ones((len(sd.meshes[0].points), 1))], axis=1) @ inv
        depth = -p[:, 2]  # the camera looks down its -Z
        near, far = cam["clipping_range"]
        assert (depth > near).all() and (depth < far).all()
        x = cam["focal_length"] * p[:, 0] / depth
        y = cam["focal_length"] * p[:, 1] / depth
        assert (np.abs(x) < 0.5 * cam["horizontal_aperture"]).all()
        assert (np.abs(y) < 0.5 * cam["vertical_aperture"]).all()
        # and it is not lost in the frame: the mesh spans over half the image one way
        assert max(np.ptp(x) / cam["horizontal_aperture"], np.ptp(y) / cam["vertical_aperture"]) > 0.5


@pytest.mark.parametrize("scene, views", [("elbow", S.ELBOW_VIEWS), ("face", S.FACE_VIEWS)])
def test_named_views(repo: Path, scene: str, views) -> None:
    """Each named view is a camera /World/Cameras/<name> at its eye, looking at its target (its -Z along the
    view, its +Y in the vertical plane, up), with its lens on the 36 mm back and its frame; the target is in
    front of it and projects onto the image centre."""
    sd = read_stage(scene_path(repo, scene))
    cams = {c["name"]: c for c in sd.cameras}
    for v in views:
        cam = cams[v.name]
        m = cam["transform"]  # row vectors: rows 0-2 the camera's axes, row 3 its position
        d = np.subtract(v.target, v.eye) / np.linalg.norm(np.subtract(v.target, v.eye))
        np.testing.assert_allclose(m[3, :3], v.eye, atol=1e-6)
        np.testing.assert_allclose(-m[2, :3], d, atol=1e-5)
        assert abs(m[0, 2]) < 1e-6 and m[1, 2] > 0  # no roll: the camera's x is horizontal, its y points up
        assert cam["focal_length"] / cam["horizontal_aperture"] == pytest.approx(v.lens / 36.0, rel=1e-6)
        assert cam["frame"] == v.frame and cam["path"] == f"/World/Cameras/{v.name}" and cam["doc"]
    assert sd.camera["path"] == "/World/Camera"  # the default camera is unchanged


def test_face_layer(repo: Path) -> None:
    """scenes/face.usda: the ICT face with its painted regions as a Catmull-Clark surface, frames 1-40."""
    from pxr import Usd, UsdGeom

    stage = Usd.Stage.Open(scene_path(repo, "face"))
    assert UsdGeom.GetStageUpAxis(stage) == "Z" and UsdGeom.GetStageMetersPerUnit(stage) == 1.0
    assert (stage.GetStartTimeCode(), stage.GetEndTimeCode()) == (1, 40)
    head = UsdGeom.Mesh(stage.GetPrimAtPath("/World/Head"))
    assert head.GetSubdivisionSchemeAttr().Get() == "catmullClark"
    api = UsdGeom.PrimvarsAPI(head.GetPrim())
    assert api.GetPrimvar("region") and api.GetPrimvar("region2") and api.GetPrimvar("Pref")
    assert head.GetPointsAttr().GetTimeSamples()[:2] == [1.0, 2.0]


def plane_errors(res: dict, ref: dict) -> float:
    """Max deviation of per-triangle (σ1, σ2) and principal directions from a plane's analytic values."""
    s1, s2 = principal(res)
    err = max(np.abs(s1 - ref["sigma1"]).max(), np.abs(s2 - ref["sigma2"]).max())
    for key, rkey in (("stretch_dir", "stretch_dir"), ("compression_dir", "compression_dir")):
        if ref[rkey] is not None:
            err = max(err, np.abs(1.0 - np.abs(res[key] @ ref[rkey])).max())
    return float(err)


@pytest.mark.parametrize("name", PLANES)
def test_plane_exact_strain(name: str) -> None:
    """Per-triangle strain of the generator's float64 mesh equals the closed form to 1e-9 (intrinsic; paper too
    where the UV map is conformal)."""
    mesh = S.SCENES[name]().meshes[0].meshdata()
    ref = M.plane_analytic(name)
    models = MODELS if name in CONFORMAL_PLANES else ("intrinsic",)
    for model in models:
        for measure in MEASURES:
            res, _ = triangle_strains(mesh, model, measure)
            assert res["valid"].all()
            assert plane_errors(res, ref) < 1e-9, (model, measure)


@pytest.mark.parametrize("name", PLANES)
def test_plane_file_strain(repo: Path, name: str) -> None:
    """The committed file gives the same strain up to float32 storage of the coordinates."""
    mesh = read_stage(scene_path(repo, name)).meshes[0]
    res, _ = triangle_strains(mesh)
    bound = float32_bound(mesh)
    assert bound < 1e-4
    assert plane_errors(res, M.plane_analytic(name)) < bound


def test_bend_rings_strain(repo: Path) -> None:
    """bend_rings (the committed file): per triangle, the compression is radial about (0, -0.1) and 30 % (sigma2 =
    0.7), the stretch along the rings rho'/rho at the triangle's centroid; written from the map's definition
    (rho' = 0.1 + 0.7 (rho - 0.1), angles kept), to the triangles' own size (the map is not affine)."""
    mesh = read_stage(scene_path(repo, "bend_rings")).meshes[0]
    res, _ = triangle_strains(mesh)
    vi, _ = mesh.triangles()
    c = mesh.rest[vi].mean(axis=1)
    rho = np.hypot(c[:, 0], c[:, 1] + M.BEND_CENTRE)
    radial = np.stack([c[:, 0], c[:, 1] + M.BEND_CENTRE, 0 * rho], 1) / rho[:, None]
    s1, s2 = principal(res)
    along = (M.BEND_CENTRE + (1 - M.BEND_SHORTENING) * (rho - M.BEND_CENTRE)) / rho
    h = M.BEND_SIDE / S.BEND_N
    assert np.abs(s2 - (1 - M.BEND_SHORTENING)).max() < 0.01
    assert np.abs(s1 - along).max() < 2 * h / rho.min()
    assert np.degrees(np.arccos(np.abs((res["compression_dir"] * radial).sum(1)).clip(0, 1))).max() < 1.0


@pytest.mark.parametrize("frame", [None, 1, 7.5, -3, 1000])
def test_rigid_plane_any_frame(repo: Path, frame: float | None) -> None:
    """The static scenes read the same pose at any frame; the rigid plane has zero strain there."""
    sd = read_stage(scene_path(repo, "plane_rigid"), frame)
    mesh = sd.meshes[0]
    res, _ = triangle_strains(mesh, "paper")
    assert np.abs(res["stretch"]).max() < float32_bound(mesh)
    assert np.abs(res["compression"]).max() < float32_bound(mesh)
    F, t = M.PLANE_MAPS["plane_rigid"]
    np.testing.assert_allclose(mesh.points, mesh.rest @ F.T + t, atol=1e-7)
    if frame is not None and frame != 1:
        assert any("outside the stage's time range" in n for n in sd.notes)


def test_nonconformal_paper_deviates(repo: Path) -> None:
    """On plane_nonconformal the intrinsic model gives the truth (1, 0.6) and the paper's model misses by > 0.01."""
    mesh = read_stage(scene_path(repo, "plane_nonconformal")).meshes[0]
    truth, _ = triangle_strains(mesh, "intrinsic")
    s1, s2 = principal(truth)
    assert np.abs(s1 - 1.0).max() < 1e-5 and np.abs(s2 - 0.6).max() < 1e-5
    for measure in MEASURES:
        paper, _ = triangle_strains(mesh, "paper", measure)
        p1, p2 = principal(paper)
        assert (np.maximum(np.abs(p1 - 1.0), np.abs(p2 - 0.6)) > 0.01).all()


def field_error(mesh: MeshData, analytic, frame: float) -> float:
    """Max over triangles of |per-triangle (σ1, σ2) − analytic (σ1, σ2) at the triangle's rest centroid|."""
    res, _ = triangle_strains(mesh)
    assert res["valid"].all()
    vi, _ = mesh.triangles()
    c = mesh.rest[vi].mean(axis=1)
    a, b = analytic(np.arctan2(c[:, 1], c[:, 0]), c[:, 2], frame)
    s1, s2 = principal(res)
    return float(max(np.abs(s1 - np.maximum(a, b)).max(), np.abs(s2 - np.minimum(a, b)).max()))


@pytest.mark.parametrize(
    ("coarse", "fine", "analytic", "bound_coarse", "bound_fine", "order_ratio"),
    [
        # First order in both directions: a fan triangle measures the axial stretch on one column, a third
        # of a column from its centroid, and pairs a ring edge with an axial chord half an element further
        # along the bend, so the cross-sections' rotation Δz/(2 Rb) shows up as shear.
        ("elbow_cage", "elbow_fine", M.elbow_strain, 0.02, 0.01, 0.6),
        ("twist", "twist_fine", M.twist_strain, 5e-4, 1.5e-4, 0.35),  # second order
    ],
)
def test_refinement_converges(repo: Path, coarse: str, fine: str, analytic, bound_coarse: float,
                              bound_fine: float, order_ratio: float) -> None:
    """Per-triangle strain approaches the analytic field as the mesh is refined (48×40 -> 96×80)."""
    for frame in (13, 25):
        e_c = field_error(read_stage(scene_path(repo, coarse), frame).meshes[0], analytic, frame)
        e_f = field_error(S.SCENES[fine]().meshes[0].meshdata(frame), analytic, frame)  # not committed
        assert e_c < bound_coarse and e_f < bound_fine
        assert e_f < order_ratio * e_c
    # frame 1 is the rest pose
    assert field_error(read_stage(scene_path(repo, coarse), 1).meshes[0], analytic, 1) < 1e-5


def test_elbow_catmull_clark_cage_matches(repo: Path) -> None:
    """elbow and elbow_cage hold the same cage; only the subdivision scheme differs."""
    a = read_stage(scene_path(repo, "elbow"), 25).meshes[0]
    b = read_stage(scene_path(repo, "elbow_cage"), 25).meshes[0]
    assert (a.subdivision, b.subdivision) == ("catmullClark", "none")
    np.testing.assert_array_equal(a.points, b.points)
    np.testing.assert_array_equal(a.st[a.st_indices], b.st[b.st_indices])


def test_elbow_geometry_matches_its_analytic_claim() -> None:
    """Measured on the fine generator mesh: inner/outer generator lines shorten/lengthen by the analytic
    axial stretch, rings keep their perimeter (rigid cross-sections), the centre stays put."""
    mesh = S.elbow_fine().meshes[0]
    nu, frame = 96, 25
    p = mesh.points_at(frame).reshape(-1, nu, 3)  # [ring, column]
    r = mesh.rest.reshape(-1, nu, 3)
    for col in (0, nu // 4, nu // 2):
        theta = 2 * np.pi * col / nu
        ratio = np.linalg.norm(np.diff(p[:, col], axis=0), axis=1).sum() / M.CYL_LENGTH
        assert ratio == pytest.approx(M.elbow_strain(theta, 0.0, frame)[0], abs=1e-4)
    perim = lambda q: np.linalg.norm(q - np.roll(q, 1, axis=1), axis=-1).sum(axis=1)  # noqa: E731
    np.testing.assert_allclose(perim(p), perim(r), rtol=1e-12)
    assert M.elbow_strain(0.0, 0.0, frame)[0] == pytest.approx(1 - 0.04 * (2 * np.pi / 3) / 0.4)
    mid = p[p.shape[0] // 2]
    np.testing.assert_allclose(mid, r[r.shape[0] // 2], atol=1e-15)


def test_twist_geometry_matches_its_analytic_claim() -> None:
    """Generator lines become helices of length L·sqrt(1 + γ²), radii are kept, and σ1 σ2 = 1."""
    mesh = S.twist_fine().meshes[0]
    nu, frame = 96, 25
    p = mesh.points_at(frame).reshape(-1, nu, 3)
    gam = M.CYL_RADIUS * (np.pi / 2) / M.CYL_LENGTH
    ratio = np.linalg.norm(np.diff(p[:, 7], axis=0), axis=1).sum() / M.CYL_LENGTH
    assert ratio == pytest.approx(np.sqrt(1 + gam * gam), abs=1e-6)
    np.testing.assert_allclose(np.linalg.norm(p[..., :2], axis=-1), M.CYL_RADIUS, rtol=1e-12)
    s1, s2 = M.twist_strain(0.3, 0.1, frame)
    assert float(s1 * s2) == pytest.approx(1.0, abs=1e-14)
    assert float(s1) == pytest.approx(gam / 2 + np.sqrt(1 + gam * gam / 4))


def test_sphere_squash(repo: Path) -> None:
    """Per-triangle strain is exactly that of A = diag(1, 1, 0.6) on each flat triangle's plane; on the smooth
    sphere's normal at the centroid it is within the faceting error; frame 1 is the rest pose."""
    mesh = S.sphere_squash().meshes[0].meshdata(2)
    assert set(mesh.face_counts.tolist()) == {3, 4}
    res, _ = triangle_strains(mesh)
    assert res["valid"].all()
    vi, _ = mesh.triangles()
    r = mesh.rest[vi]
    s1, s2 = principal(res)
    a, b = M.sphere_strain(np.cross(r[:, 1] - r[:, 0], r[:, 2] - r[:, 0]), 2)
    assert np.abs(s1 - a).max() < 1e-9 and np.abs(s2 - b).max() < 1e-9
    a, b = M.sphere_strain(r.mean(axis=1), 2)
    assert np.abs(s2 - b).max() < 0.015
    assert np.abs(s2 - b).max() > 1e-4  # the faceting error is real, not zero
    rest_res, _ = triangle_strains(read_stage(scene_path(repo, "sphere_squash"), 1).meshes[0])
    assert np.abs(rest_res["stretch"]).max() < 1e-5 and np.abs(rest_res["compression"]).max() < 1e-5
    # the file at frame 2 gives the same as the generator, to float32
    file_res, _ = triangle_strains(read_stage(scene_path(repo, "sphere_squash"), 2).meshes[0])
    assert np.abs(principal(file_res)[1] - s2).max() < 1e-4
