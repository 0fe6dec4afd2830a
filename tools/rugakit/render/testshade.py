# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""The testshade backend of the shader tests: upstream OSL's ``testshade`` on analytic grids, no mesh.

testshade shades a W×H grid whose globals are fixed by testshade itself: ``u``, ``v`` across the grid, the
position ``P = (u, v, 1)`` with ``dPdx = (1/(W-1), 0, 0)``, ``dPdy = (0, 1/(H-1), 0)`` and ``N = (0, 0, 1)``;
object, shader and world space coincide. The rest pose and the UV map are supplied by an upstream layer
(affine maps of ``(u, v, 1)``, optionally rolled onto a cylinder),
``tests/shaders/testshade_grid.osl``, whose outputs ``Pref_out`` and ``st_out`` are connected to the tested
shader's ``Pref`` and ``st`` parameters (``--layer``/``--connect``), so they carry derivatives like any
connected value. A grid is named after the Cycles scene it stands for, so one ``[[bake]]`` entry of a
``test.toml`` runs on either backend:

- the plane scenes (``plane_rest``, ``plane_uniaxial_stretch`` ...; the unit tests use ``plane_rest``):
  testshade's ``P`` is the deformed pose (``--scaleuv``: the scene's deformed plane, 0.1 × 0.1 at rest, where
  the deformation is diagonal, so st spans [0, 1]² as in the scene; a 0.1 × 0.1 square under a shear), with
  samples on the grid's corners, where ``dPdx`` and ``du`` agree (with ``--center`` testshade's ``dPdx`` stays
  1/(W-1) while ``du`` becomes 1/W: a false strain of 1/(W-1)). The layer maps it back to the scene's rest pose
  with the inverse of its in-plane deformation gradient (``scenes.PLANE_MAPS``); the UV map is the scene's
  (conformal, or 2:1 for ``plane_nonconformal``). ``plane_rigid`` is a rotation by 37° about z plus a shift
  (testshade's ``P`` cannot leave the z = 1 plane, so the scene's 3D rotation becomes an in-plane one: the same
  strain, zero). Samples sit on the grid's corners, not the bake's pixel centres.
- ``plane_rest_centers`` (testshade only): Cycles' ``plane_rest`` bake sample for sample (``--center``: st =
  ((c + 0.5)/W, (r + 0.5)/H) before the row flip, Pref = 0.1 st - 0.05), for shaders that read only st and
  Pref; this is the grid on which tests compare the two runtimes.
- ``bent_sheet`` (testshade only): the rest pose is a sheet rolled onto a cylinder of radius
  :data:`BENT_RADIUS` about the y axis, deformed by unrolling it flat (``P`` spans 1 × 1) and scaling it by
  :data:`BENT_F` (arc length × 0.8, width × 1.1): principal stretches (1.1, 0.8), compression along the arc.

Images come back as the Cycles bake's do: (H, W, C) float32, row 0 at the top (largest ``v``), float outputs
in three channels, and a ``coverage`` output of ones (the grid covers every pixel).
"""

from __future__ import annotations

import math
import os
import re
import shutil
import subprocess
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..io.exr import read_exr
from ..reference import strain as R
from ..reference.motions import PLANE_MAPS, PLANE_SIDE
from ..site.errors import RugaError
from ..site.paths import REPO_ROOT

GRID_SHADER_SOURCE = os.path.join(REPO_ROOT, "tests", "shaders", "testshade_grid.osl")
BENT_RADIUS = 0.5
BENT_F = (0.8, 1.1)  # unrolled arc length and width, relative to the rest sheet
_PARAM_RE = re.compile(r"^(o?param)\s+(\S+(?:\s*\[\d*\])?)\s+(\w+)")


@dataclass
class Grid:
    """One testshade grid: the layer's parameters, where samples sit, and testshade's ``--scaleuv``."""

    center: bool
    rest_from_P: np.ndarray  # 4x4, OSL's row-vector convention: p' = p @ M
    st_from_rest: np.ndarray  # 4x4, same convention
    bend_radius: float = 0.0
    scale: tuple[float, float] = (1.0, 1.0)  # u and v (and so P.x, P.y) span [0, scale]


def _affine(A: np.ndarray, t: np.ndarray | None = None) -> np.ndarray:
    """The 4x4 row-vector matrix of x -> A x + t (A is 3x3 in the column convention)."""
    M = np.eye(4)
    M[:3, :3] = np.asarray(A, dtype=np.float64).T
    if t is not None:
        M[3, :3] = t
    return M


def _st_from_rest(width: float, height: float) -> np.ndarray:
    """st = (x / w + 1/2, y / h + 1/2, 0) for a flat rest sheet of size (w, h) centred on the origin."""
    return _affine(np.diag([1 / width, 1 / height, 0.0]), np.array([0.5, 0.5, 0.0]))


def _deformed_plane(F2: np.ndarray, width: float, height: float, shift: np.ndarray | None = None) -> Grid:
    """testshade's P (a rectangle at z = 1) as the deformed pose of a flat width x height rest sheet under the
    in-plane gradient F2: rest = F2^-1 (P - centre) (+ shift), st its UV map. A diagonal F2 maps the rest sheet
    onto a rectangle, which P then covers exactly (st spans [0, 1]^2 as in the scene); otherwise P is the
    width x width square and st covers the part of the sheet it maps back to."""
    F2 = np.asarray(F2, dtype=np.float64)
    diagonal = F2[0, 1] == 0 and F2[1, 0] == 0
    su, sv = (F2[0, 0] * width, F2[1, 1] * height) if diagonal else (width, width)
    Finv = np.zeros((3, 3))
    Finv[:2, :2] = np.linalg.inv(F2)  # z of the rest pose: 0
    shift = np.zeros(3) if shift is None else shift
    rest = _affine(Finv, -Finv @ np.array([su / 2, sv / 2, 1.0]) + shift)
    st = _affine(np.eye(3), -shift) @ _st_from_rest(width, height)
    return Grid(False, rest, st, 0.0, (float(su), float(sv)))


def grid_for(scene: str) -> Grid:
    """The testshade grid that stands for ``scene`` (a Cycles scene name, ``bent_sheet`` or
    ``plane_rest_centers``)."""
    if scene == "plane_rest_centers":
        # Cycles' plane_rest bake sample for sample: pixel centres, st = (u, v), Pref = 0.1 st - 0.05
        rest = _affine(np.diag([PLANE_SIDE, PLANE_SIDE, 0.0]), np.array([-PLANE_SIDE / 2, -PLANE_SIDE / 2, 0.0]))
        return Grid(True, rest, _st_from_rest(PLANE_SIDE, PLANE_SIDE))
    if scene == "bent_sheet":
        g = _deformed_plane(np.diag(BENT_F), 1 / BENT_F[0], 1 / BENT_F[1])  # P: the unit square
        g.bend_radius = BENT_RADIUS
        return g
    if scene in PLANE_MAPS:
        if scene == "plane_rigid":
            a = math.radians(37.0)
            F2 = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
            return _deformed_plane(F2, PLANE_SIDE, PLANE_SIDE, np.array([0.03, -0.02, 0.0]))
        F, _ = PLANE_MAPS[scene]
        height = PLANE_SIDE / 2 if scene == "plane_nonconformal" else PLANE_SIDE
        return _deformed_plane(F[:2, :2], PLANE_SIDE, height)
    raise RugaError(f"testshade has no grid for scene '{scene}' (grids: the plane_* scenes, plane_rest_centers, "
                    "bent_sheet)")


def shader_params(oso: str) -> dict[str, tuple[str, bool]]:
    """``{name: (type, is_output)}`` of a compiled shader, read from its .oso text."""
    params: dict[str, tuple[str, bool]] = {}
    try:
        with open(oso, encoding="utf-8") as fh:
            for line in fh:
                m = _PARAM_RE.match(line)
                if m:
                    params[m.group(3)] = (m.group(2).replace(" ", ""), m.group(1) == "oparam")
    except OSError as exc:
        raise RugaError(f"{oso}: cannot read: {exc.strerror}") from exc
    if not params:
        raise RugaError(f"{oso}: no parameters found (not a compiled OSL shader?)")
    return params


def _param_args(name: str, value: Any, ptype: str) -> list[str]:
    """``--param:type=T name value`` with testshade's syntax (aggregates comma-separated). Values come as
    ``tools/ruga bake --param`` takes them: numbers, lists, or space-separated strings for aggregates."""
    if isinstance(value, str) and ptype != "string" and len(value.split()) > 1:
        value = value.split()
    if isinstance(value, (list, tuple)):
        text = ",".join(repr(float(v)) if ptype.startswith(("float", "color", "point", "vector", "normal", "matrix"))
                        else str(v) for v in value)
    elif isinstance(value, bool):
        text = str(int(value))
    elif ptype == "float":
        text = repr(float(value))
    elif ptype in ("color", "point", "vector", "normal"):
        text = ",".join([repr(float(value))] * 3)
    else:
        text = str(value)
    return [f"--param:type={ptype}", name, text]


def _size(res: list[int]) -> tuple[int, int]:
    """(W, H) of a bake-style ``res`` ([N] means N x N)."""
    return (res[0], res[0]) if len(res) == 1 else (res[0], res[1])


def _matrix_text(M: np.ndarray) -> str:
    return ",".join(repr(float(x)) for x in M.reshape(-1))


def compile_grid_shader(oslc: str, out_dir: str) -> str:
    """Compile the grid layer with the upstream oslc into ``out_dir``; return the .oso path."""
    oso = os.path.join(out_dir, "testshade_grid.oso")
    proc = subprocess.run([oslc, "-Werror", "-o", oso, GRID_SHADER_SOURCE], capture_output=True, text=True)
    if proc.returncode != 0:
        raise RugaError(f"compiling {GRID_SHADER_SOURCE} failed:\n{proc.stdout}{proc.stderr}")
    return oso


def shade(testshade: str, oso: str, grid_oso: str, scene: str, outputs: list[str], res: list[int],
          params: dict[str, Any] | None, out_dir: str, name: str) -> tuple[dict[str, np.ndarray], str]:
    """Run testshade for one bake-equivalent; return ``({output: image}, log)``."""
    grid = grid_for(scene)
    w, h = _size(res)
    sparams = shader_params(oso)
    wanted = [o for o in outputs if o != "coverage"]
    for o in wanted:
        if o not in sparams or not sparams[o][1]:
            raise RugaError(f"{os.path.basename(oso)} has no output '{o}'")
    # testshade finds shaders by name in its working directory
    run_dir = os.path.join(out_dir, f"{name}.testshade")
    shutil.rmtree(run_dir, ignore_errors=True)
    os.makedirs(run_dir)
    shader_name = os.path.splitext(os.path.basename(oso))[0]
    shutil.copyfile(oso, os.path.join(run_dir, shader_name + ".oso"))
    shutil.copyfile(grid_oso, os.path.join(run_dir, "testshade_grid.oso"))
    cmd = [testshade, "-g", str(w), str(h), "-od", "float"]
    if grid.center:
        cmd.append("--center")
    if grid.scale != (1.0, 1.0):
        cmd += ["--scaleuv", repr(grid.scale[0]), repr(grid.scale[1])]
    cmd += ["--param:type=matrix", "rest_from_P", _matrix_text(grid.rest_from_P),
            "--param:type=matrix", "st_from_rest", _matrix_text(grid.st_from_rest),
            "--param:type=float", "bend_radius", repr(grid.bend_radius),
            "--layer", "grid", "testshade_grid"]
    for k, v in (params or {}).items():
        if k not in sparams or sparams[k][1]:
            raise RugaError(f"{shader_name} has no input parameter '{k}'")
        cmd += _param_args(k, v, sparams[k][0])
    cmd += ["--layer", "test", shader_name]
    for src, dst in (("Pref_out", "Pref"), ("st_out", "st")):
        if dst in sparams:
            cmd += ["--connect", "grid", src, "test", dst]
    files = {o: f"{o}.exr" for o in wanted}
    for o, f in files.items():
        cmd += ["-o", o, f]
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=run_dir)
    log = " ".join(cmd) + "\n" + proc.stdout + proc.stderr
    if proc.returncode != 0 or "ERROR" in proc.stdout + proc.stderr:
        raise RugaError(f"testshade failed ({proc.returncode}) for '{name}':\n{log}")
    images: dict[str, np.ndarray] = {}
    for o, f in files.items():
        img = read_exr(os.path.join(run_dir, f))[::-1]  # testshade's row 0 is v = 0; the bake's is the top
        if img.shape[2] == 1:
            img = np.repeat(img, 3, axis=2)
        images[o] = np.ascontiguousarray(img)
    if "coverage" in outputs:
        images["coverage"] = np.ones((h, w, 3), dtype=np.float32)
    return images, log


def _maps(grid: Grid, uu: np.ndarray, vv: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """NumPy float64 twin of testshade_grid.osl: (P, Pref, st) at testshade coordinates (uu, vv)."""
    P = np.stack([uu, vv, np.ones_like(uu), np.ones_like(uu)], -1)
    flat = P @ grid.rest_from_P
    st = (flat @ grid.st_from_rest)[..., :3]
    rest = flat[..., :3]
    if grid.bend_radius > 0:
        a = rest[..., 0] / grid.bend_radius
        rest = np.stack([grid.bend_radius * np.sin(a), rest[..., 1], grid.bend_radius * (1 - np.cos(a))], -1)
    return P[..., :3], rest, st


def _coords(grid: Grid, res: list[int]) -> tuple[np.ndarray, np.ndarray]:
    """testshade's (u, v) of every pixel, bake-oriented (row 0 at the top)."""
    w, h = _size(res)
    if grid.center:
        u, v = (np.arange(w) + 0.5) / w, (np.arange(h) + 0.5) / h
    else:
        u, v = np.arange(w) / max(1, w - 1), np.arange(h) / max(1, h - 1)
    uu, vv = np.meshgrid(u * grid.scale[0], v * grid.scale[1])
    return uu[::-1], vv[::-1]


def sample_points(scene: str, res: list[int]) -> dict[str, np.ndarray]:
    """Where a grid samples: bake-oriented (H, W, 3) arrays ``P``, ``Pref`` and ``st``."""
    grid = grid_for(scene)
    P, rest, st = _maps(grid, *_coords(grid, res))
    return {"P": P, "Pref": rest, "st": st}


def grid_strains(scene: str, res: list[int], model: str = "intrinsic",
                 measure: str = "cauchy_green") -> dict[str, np.ndarray]:
    """The NumPy reference strain at every pixel of a grid (bake-oriented (H, W) arrays, as
    :func:`rugakit.reference.strain.strain` returns them, plus rest-space ``stretch_dir``/``compression_dir``).

    Jacobians of the grid's maps by central differences in float64 (step 1e-6 in u and v: exact for the affine
    planes, error ~1e-12 for the bent sheet), solved with the same functions as the mesh reference.
    """
    grid = grid_for(scene)
    uu, vv = _coords(grid, res)
    e = 1e-6
    d = [np.subtract(*(_maps(grid, uu + s * du, vv + s * dv)[k] for s in (1, -1))) / (2 * e)
         for du, dv in ((e, 0), (0, e)) for k in range(3)]
    dP_du, dR_du, ds_du, dP_dv, dR_dv, ds_dv = d
    Jr, ok_r = R.jacobian_from_differentials(dR_du, dR_dv, ds_du[..., :2], ds_dv[..., :2])
    Jd, ok_d = R.jacobian_from_differentials(dP_du, dP_dv, ds_du[..., :2], ds_dv[..., :2])
    res_ = R.strain(R.fundamental_form(Jr), R.fundamental_form(Jd), model, measure)
    res_["valid"] = res_["valid"] & ok_r & ok_d
    res_["stretch_dir"] = R.lift(Jr, res_["v_stretch"])
    res_["compression_dir"] = R.lift(Jr, res_["v_compress"])
    return res_
