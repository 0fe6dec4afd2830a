# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""rugakit.io.usdmesh on hand-written USD text: the contract's arrays, transforms, rest poses and errors."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from rugakit.site.errors import RugaError
from rugakit.io.usdmesh import read_stage

# A quad and a triangle: points 0..3 the unit square, 4..6 a triangle beside it.
POINTS = "[(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (2, 0, 0), (3, 0, 0), (2, 1, 0)]"
COUNTS = "[4, 3]"
INDICES = "[0, 1, 2, 3, 4, 5, 6]"
ST_VERTEX = "[(0, 0), (0.25, 0), (0.25, 0.5), (0, 0.5), (0.5, 0), (0.75, 0), (0.5, 0.5)]"


def usda(
    mesh_body: str,
    *,
    header: str = "",
    xform: str = "",
    extra: str = "",
) -> str:
    """A stage with /World (optional xform ops) holding a Mesh "M" with `mesh_body`."""
    return f"""#usda 1.0
(
    {header}
)

def Xform "World"
{{
    {xform}
    def Mesh "M"
    {{
{mesh_body}
    }}
    {extra}
}}
"""


def body(
    *,
    points: str = f"point3f[] points = {POINTS}",
    counts: str = COUNTS,
    indices: str = INDICES,
    st: str | None = f'texCoord2f[] primvars:st = {ST_VERTEX} (interpolation = "vertex")',
    pref: str | None = f'point3f[] primvars:Pref = {POINTS} (interpolation = "vertex")',
    scheme: str | None = 'uniform token subdivisionScheme = "none"',
    more: str = "",
) -> str:
    """Mesh attributes; pass None to leave one out."""
    lines = [points, f"int[] faceVertexCounts = {counts}", f"int[] faceVertexIndices = {indices}"]
    lines += [x for x in (st, pref, scheme) if x is not None]
    lines.append(more)
    return "\n".join("        " + ln for ln in lines)


def write(tmp_path: Path, text: str, name: str = "scene.usda") -> str:
    """Write `text` to tmp_path/name and return the path."""
    p = tmp_path / name
    p.write_text(text)
    return str(p)


def test_basic_arrays_and_fan(tmp_path: Path) -> None:
    """Vertex-interpolated st: st_indices = face_indices; fan triangulation of a quad and a triangle."""
    sd = read_stage(write(tmp_path, usda(body())))
    assert len(sd.meshes) == 1
    m = sd.meshes[0]
    assert m.path == "/World/M"
    assert m.points.dtype == np.float64 and m.points.shape == (7, 3)
    np.testing.assert_array_equal(m.face_counts, [4, 3])
    np.testing.assert_array_equal(m.face_indices, [0, 1, 2, 3, 4, 5, 6])
    np.testing.assert_array_equal(m.st_indices, m.face_indices)
    np.testing.assert_allclose(m.st[2], [0.25, 0.5])
    assert m.rest_source == "primvars:Pref" and m.subdivision == "none" and not m.animated
    vi, si = m.triangles()
    np.testing.assert_array_equal(vi, [[0, 1, 2], [0, 2, 3], [4, 5, 6]])
    np.testing.assert_array_equal(si, vi)
    np.testing.assert_array_equal(m.triangle_faces(), [0, 0, 1])
    assert sd.meters_per_unit == 0.01  # USD's fallback when unauthored
    assert sd.camera is None and sd.notes == [] and sd.frame is None


def test_fan_of_pentagon() -> None:
    """A 5-gon fans into (0,1,2), (0,2,3), (0,3,4) of its corners."""
    from rugakit.io.usdmesh import MeshData

    m = MeshData("/P", np.zeros((9, 3)), np.zeros((9, 3)), "primvars:Pref", np.array([3, 5]),
                 np.array([8, 7, 6, 0, 1, 2, 3, 4]), np.zeros((8, 2)), np.arange(8)[::-1].copy(), "none")
    vi, si = m.triangles()
    np.testing.assert_array_equal(vi, [[8, 7, 6], [0, 1, 2], [0, 2, 3], [0, 3, 4]])
    np.testing.assert_array_equal(si, [[7, 6, 5], [4, 3, 2], [4, 2, 1], [4, 1, 0]])


def test_facevarying_indexed_and_flat(tmp_path: Path) -> None:
    """faceVarying st: indices as authored, or arange when not indexed; vertex-indexed st is composed."""
    fv_idx = (
        "texCoord2f[] primvars:st = [(0, 0), (1, 0), (1, 1), (0, 1)] (interpolation = \"faceVarying\")\n"
        "        int[] primvars:st:indices = [0, 1, 2, 3, 0, 1, 3]"
    )
    m = read_stage(write(tmp_path, usda(body(st=fv_idx)), "a.usda")).meshes[0]
    np.testing.assert_array_equal(m.st_indices, [0, 1, 2, 3, 0, 1, 3])
    assert m.st.shape == (4, 2)
    flat = "texCoord2f[] primvars:st = [(0,0),(1,0),(1,1),(0,1),(0,0),(1,0),(0,1)] (interpolation = \"faceVarying\")"
    m = read_stage(write(tmp_path, usda(body(st=flat)), "b.usda")).meshes[0]
    np.testing.assert_array_equal(m.st_indices, np.arange(7))
    vtx_idx = (
        "texCoord2f[] primvars:st = [(0, 0), (9, 9)] (interpolation = \"vertex\")\n"
        "        int[] primvars:st:indices = [0, 1, 0, 1, 0, 1, 1]"
    )
    m = read_stage(write(tmp_path, usda(body(st=vtx_idx)), "c.usda")).meshes[0]
    np.testing.assert_array_equal(m.st_indices, [0, 1, 0, 1, 0, 1, 1])


def test_points_and_rest_in_object_space_transform_kept(tmp_path: Path) -> None:
    """points and rest stay as authored (object space); the local-to-world transform (parent translate·scale,
    own rotateZ 90°) is kept beside them and world_points() applies it."""
    text = usda(
        body(more='double3 xformOp:rotateXYZ = (0, 0, 90)\n'
                  '        uniform token[] xformOpOrder = ["xformOp:rotateXYZ"]'),
        xform='double3 xformOp:translate = (1, 2, 3)\n    double3 xformOp:scale = (2, 2, 2)\n'
        '    uniform token[] xformOpOrder = ["xformOp:translate", "xformOp:scale"]',
    )
    m = read_stage(write(tmp_path, text)).meshes[0]
    local = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 0, 0], [3, 0, 0], [2, 1, 0]], float)
    rotated = np.stack([-local[:, 1], local[:, 0], local[:, 2]], axis=1)  # rotate 90° about z
    np.testing.assert_allclose(m.world_points(), 2.0 * rotated + [1, 2, 3], atol=1e-12)
    np.testing.assert_allclose(m.points, local)
    np.testing.assert_allclose(m.rest, local)
    expected = np.eye(4)
    expected[:3, :3] = 2.0 * np.array([[0, 1, 0], [-1, 0, 0], [0, 0, 1]])  # row vectors: x -> 2y, y -> -2x
    expected[3, :3] = [1, 2, 3]
    np.testing.assert_allclose(m.transform, expected, atol=1e-12)


@pytest.mark.parametrize(
    ("pref", "source"),
    [
        (f'point3f[] primvars:Pref = {POINTS} (interpolation = "vertex")', "primvars:Pref"),
        (f'point3f[] primvars:__Pref = {POINTS} (interpolation = "vertex")', "primvars:__Pref"),
        (f'point3f[] primvars:pref = {POINTS} (interpolation = "vertex")', "primvars:pref"),
        (f'point3f[] primvars:rest_position = {POINTS} (interpolation = "vertex")', "primvars:rest_position"),
    ],
)
def test_rest_primvars(tmp_path: Path, pref: str, source: str) -> None:
    """Every host's rest primvar name is read: Pref, __Pref (RenderMan), pref (USD), rest_position (Blender)."""
    m = read_stage(write(tmp_path, usda(body(pref=pref)))).meshes[0]
    assert m.rest_source == source
    assert m.rest_name == source.split(":")[1]


def test_rest_defaults_to_points_at_start(tmp_path: Path) -> None:
    """Without a rest primvar the rest pose is points at startTimeCode, and a note says so."""
    anim = (
        "point3f[] points.timeSamples = {\n"
        f"            3: {POINTS},\n"
        "            5: [(0, 0, 0), (2, 0, 0), (2, 1, 0), (0, 1, 0), (4, 0, 0), (6, 0, 0), (4, 1, 0)],\n"
        "        }"
    )
    path = write(tmp_path, usda(body(points=anim, pref=None), header="startTimeCode = 3\n    endTimeCode = 5"))
    sd = read_stage(path, frame=5)
    m = sd.meshes[0]
    assert m.rest_source == "points@3" and m.animated
    assert sd.notes == ["mesh /World/M has no rest primvar (Pref, __Pref, pref, rest_position); rest pose = "
                        "points at time 3"]
    np.testing.assert_allclose(m.points[1], [2, 0, 0])
    np.testing.assert_allclose(m.rest[1], [1, 0, 0])
    assert (sd.start, sd.end, sd.frame) == (3.0, 5.0, 5.0)
    # frame None = start time; frame 4 = halfway (USD interpolates linearly)
    assert read_stage(path).meshes[0].points[1] == pytest.approx([1, 0, 0])
    assert read_stage(path, 4).meshes[0].points[1] == pytest.approx([1.5, 0, 0])
    # outside the range: held at the last sample, with a note
    sd = read_stage(path, 9)
    assert sd.meshes[0].points[1] == pytest.approx([2, 0, 0])
    assert any("frame 9 is outside" in n and "[3, 5]" in n for n in sd.notes)


def test_no_time_range(tmp_path: Path) -> None:
    """Without startTimeCode/endTimeCode: the earliest sample is read; static points read as the default."""
    anim = f"point3f[] points.timeSamples = {{\n            3: {POINTS},\n            5: {POINTS},\n        }}"
    sd = read_stage(write(tmp_path, usda(body(points=anim, pref=None)), "a.usda"))
    assert sd.meshes[0].rest_source == "points@3" and sd.frame is None
    np.testing.assert_allclose(sd.meshes[0].points[5], [3, 0, 0])
    sd = read_stage(write(tmp_path, usda(body(pref=None)), "b.usda"), frame=7)
    assert sd.meshes[0].rest_source == "points@default" and sd.frame == 7.0
    assert sd.notes == ["mesh /World/M has no rest primvar (Pref, __Pref, pref, rest_position); rest pose = "
                        "points at time default"]


def test_unauthored_scheme_is_catmull_clark(tmp_path: Path) -> None:
    """USD's fallback subdivisionScheme is catmullClark."""
    assert read_stage(write(tmp_path, usda(body(scheme=None)))).meshes[0].subdivision == "catmullClark"


def test_camera_and_stage_metadata(tmp_path: Path) -> None:
    """The first camera's world transform (row vectors), lens and clipping; metersPerUnit."""
    cam = """def Camera "Cam"
    {
        float focalLength = 0.5
        float horizontalAperture = 0.36
        float verticalAperture = 0.24
        float2 clippingRange = (0.01, 100)
        double3 xformOp:translate = (0, 0, 5)
        uniform token[] xformOpOrder = ["xformOp:translate"]
    }"""
    sd = read_stage(write(tmp_path, usda(body(), header="metersPerUnit = 1", extra=cam)))
    assert sd.meters_per_unit == 1.0
    c = sd.camera
    assert c is not None and c["path"] == "/World/Cam"
    np.testing.assert_allclose(c["transform"][3], [0, 0, 5, 1])
    np.testing.assert_allclose(c["transform"][:3, :3], np.eye(3))
    assert c["focal_length"] == pytest.approx(0.5)
    assert (c["horizontal_aperture"], c["vertical_aperture"]) == pytest.approx((0.36, 0.24))
    assert c["clipping_range"] == pytest.approx((0.01, 100))


def test_non_finite_values_pass_through(tmp_path: Path) -> None:
    """NaN/inf points are not errors (the shaders' robustness tests feed them)."""
    pts = "point3f[] points = [(nan, 0, 0), (1, inf, 0), (1, 1, 0), (0, 1, 0), (2, 0, 0), (3, 0, 0), (2, 1, -inf)]"
    m = read_stage(write(tmp_path, usda(body(points=pts)))).meshes[0]
    assert math.isnan(m.points[0, 0]) and math.isinf(m.points[1, 1]) and m.points[6, 2] == -math.inf
    assert m.points[0, 1] == 0.0 and m.points[6, 0] == 2.0  # identity transform: other components untouched


def assert_error(path: str, *fragments: str, frame: float | None = None) -> None:
    """read_stage(path) raises a one-line RugaError naming the file and containing `fragments`."""
    with pytest.raises(RugaError) as info:
        read_stage(path, frame)
    msg = str(info.value)
    assert path in msg
    assert "\n" not in msg
    for f in fragments:
        assert f in msg, msg


def test_error_missing_file(tmp_path: Path) -> None:
    """A missing file."""
    assert_error(str(tmp_path / "nope.usda"), "no such file")


def test_error_empty_file(tmp_path: Path) -> None:
    """A zero-byte file."""
    assert_error(write(tmp_path, ""), "empty")


@pytest.mark.parametrize("text", ['#usda 1.0\ndef Mesh "M" { garbage', "hello world", "#usda 1.0\n(\n"])
def test_error_corrupt_file(tmp_path: Path, text: str) -> None:
    """Unparseable text is reported as not readable USD."""
    assert_error(write(tmp_path, text), "not a readable USD file")


def test_error_no_meshes(tmp_path: Path) -> None:
    """A valid stage without meshes."""
    assert_error(write(tmp_path, '#usda 1.0\ndef Xform "World"\n{\n}\n'), "no UsdGeomMesh")


def test_error_no_st(tmp_path: Path) -> None:
    """A mesh without primvars:st."""
    assert_error(write(tmp_path, usda(body(st=None))), "/World/M", "no primvars:st")


@pytest.mark.parametrize(
    ("kwargs", "fragment"),
    [
        ({"st": 'texCoord2f[] primvars:st = [(0, 0), (1, 0)] (interpolation = "vertex")'}, "2 values for 7 points"),
        (
            {"st": 'texCoord2f[] primvars:st = [(0, 0), (1, 0)] (interpolation = "faceVarying")'},
            "2 values for 7 face-vertices",
        ),
        (
            {"st": 'texCoord2f[] primvars:st = [(0, 0)] (interpolation = "faceVarying")\n'
                   "        int[] primvars:st:indices = [0, 0, 0, 0, 0, 0, 1]"},
            "index 1 outside [0, 1)",
        ),
        ({"st": 'texCoord2f[] primvars:st = [(0, 0)] (interpolation = "constant")'}, "interpolation 'constant'"),
        ({"st": 'float3[] primvars:st = [(0, 0, 0)] (interpolation = "constant")'}, "expected texCoord2f[]"),
        ({"indices": "[0, 1, 2, 3, 4, 5, 7]"}, "faceVertexIndices contains index 7 outside [0, 7)"),
        ({"indices": "[0, 1, 2, 3, 4, 5]"}, "6 entries"),
        ({"counts": "[4, 2, 1]"}, "face with 1 vertices"),
        (
            {"pref": 'point3f[] primvars:Pref = [(0, 0, 0)] (interpolation = "vertex")'},
            "primvars:Pref has 1 values for 7 points",
        ),
        ({"points": "point3f[] points = []"}, "has no points"),
    ],
)
def test_error_inconsistent_mesh(tmp_path: Path, kwargs: dict, fragment: str) -> None:
    """Counts and indices that do not match the interpolation or the points are errors naming the mesh."""
    assert_error(write(tmp_path, usda(body(**kwargs))), "/World/M", fragment)


def test_error_directory(tmp_path: Path) -> None:
    """A directory is not a USD file."""
    assert_error(str(tmp_path), "directory")


@pytest.mark.parametrize(("interp", "scheme", "noted"), [("varying", "catmullClark", True), ("vertex", "catmullClark", False),
                                                         ("varying", "none", False)])
def test_varying_rest_on_subdivision_surface_is_noted(tmp_path: Path, interp: str, scheme: str, noted: bool) -> None:
    """A varying Pref on a subdivision surface is interpolated linearly while P is subdivided: false strain at
    rest in a renderer. The reader says so (and only then)."""
    pref = f'point3f[] primvars:Pref = {POINTS} (interpolation = "{interp}")'
    sd = read_stage(write(tmp_path, usda(body(pref=pref, scheme=f'uniform token subdivisionScheme = "{scheme}"'))))
    hits = [n for n in sd.notes if "varying" in n and "vertex interpolation" in n]
    assert bool(hits) == noted, sd.notes


def test_region_masks(tmp_path: Path) -> None:
    """The painted masks primvars:region / region2 (float[], vertex, one per point) land in MeshData.masks by
    name, values as authored; absent ones are absent; wrong type, interpolation or count is an error."""
    vals = [0, 0.25, 0.5, 1, 0, 0.125, 0.75]
    ok = body(more=f'float[] primvars:region2 = {vals} (interpolation = "vertex")')
    md = read_stage(write(tmp_path, usda(ok)), None).meshes[0]
    assert list(md.masks) == ["region2"] and np.array_equal(md.masks["region2"], vals)
    assert read_stage(write(tmp_path, usda(body()), "plain.usda"), None).meshes[0].masks == {}
    for i, (more, fragment) in enumerate(((f'float[] primvars:region = {vals} (interpolation = "faceVarying")', "interpolation"),
                           ('float[] primvars:region = [0, 1] (interpolation = "vertex")', "2 values for 7 points"),
                           (f'int[] primvars:region = {[int(v) for v in vals]} (interpolation = "vertex")', "expected float[]"))):
        assert_error(write(tmp_path, usda(body(more=more)), f"bad{i}.usda"), "primvars:region", fragment)
