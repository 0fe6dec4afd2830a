# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""ruga_wrinkles' analysis on curved meshes.

Per pixel: against reference.triangle_strains (the exact strain of the mesh's piecewise-linear map: each
triangle maps linearly), to 1e-3 and 1 degree. A pixel whose centre lies within a hundredth of a pixel of a
triangle edge may be shaded by either neighbour (Cycles' bake samples a hair off the pixel centre), so there
the best of the triangles around it counts. Directions are compared where the principal stretches differ by
more than 1e-3 (elsewhere every direction is principal).

Continuous: the bending and twisting cylinders against their analytic fields (rugakit.author.scenes), with the
error at 96x80 below the error at 48x40 (discretisation error shrinks with refinement).
"""

from __future__ import annotations

import os

import numpy as np

from rugakit.reference import strain as R
from rugakit.author import scenes as S
from rugakit.reference import motions as M
from rugakit.io.usdmesh import read_stage
from rugakit.site.paths import REPO_ROOT as REPO

TOL = 1e-3
ANGLE = 1.0
EDGE_PX = 0.01


def _angle(a, b):
    a = a / np.linalg.norm(a, axis=-1, keepdims=True)
    b = b / np.linalg.norm(b, axis=-1, keepdims=True)
    return np.degrees(np.arccos(np.clip(np.abs((a * b).sum(-1)), 0, 1)))


def _candidates(tri_st, W, H, pts):
    """For pixel centres `pts` (N, 2) in st: the triangles containing a point within EDGE_PX pixels of each
    centre (the centre moved by +-EDGE_PX along both axes and diagonals)."""
    offsets = EDGE_PX * np.array([[0, 0], [1, 0], [-1, 0], [0, 1], [0, -1], [1, 1], [1, -1], [-1, 1], [-1, -1]])
    offsets = offsets / [W, H]
    p0 = tri_st[:, 0]
    e1, e2 = tri_st[:, 1] - p0, tri_st[:, 2] - p0
    det = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
    ok = np.abs(det) > 1e-14
    out = []
    for p in pts:
        q = p[None, :] + offsets  # (9, 2)
        d = q[:, None, :] - p0[None]  # (9, T, 2)
        with np.errstate(all="ignore"):
            l1 = (d[..., 0] * e2[:, 1] - d[..., 1] * e2[:, 0]) / det
            l2 = (d[..., 1] * e1[:, 0] - d[..., 0] * e1[:, 1]) / det
        inside = ok & np.any((l1 >= 0) & (l2 >= 0) & (l1 + l2 <= 1), axis=0)
        out.append(np.nonzero(inside)[0])
    return out


def _compare(ctx, name, scene, frame, model="intrinsic"):
    mesh = read_stage(os.path.join(REPO, "scenes", scene + ".usda"), frame).meshes[0]
    ref, tri_st = R.triangle_strains(mesh, model)
    cov = ctx.images[f"{name}.coverage"][..., 0] > 0
    H, W = cov.shape
    idx, _ = R.rasterize_uv(tri_st, W, H)
    assert np.array_equal(cov, idx >= 0) or (cov != (idx >= 0)).sum() < 1e-3 * cov.size, \
        f"{name}: coverage differs from the UV rasterisation at {(cov != (idx >= 0)).sum()} pixels"
    got = {o: ctx.images[f"{name}.{o}"] for o in ("stretch", "compression", "area_ratio", "stretch_dir", "compression_dir")}
    rows, cols = np.nonzero(cov & (idx >= 0))
    k = idx[rows, cols]
    valid = ref["valid"][k]
    err = np.zeros(len(k))
    for o in ("stretch", "compression", "area_ratio"):
        err = np.maximum(err, np.abs(got[o][rows, cols, 0] - ref[o][k]))
    distinct = (ref["lam1"][k] - ref["lam2"][k]) > 1e-3
    aerr = np.zeros(len(k))
    for o in ("stretch_dir", "compression_dir"):
        aerr = np.maximum(aerr, np.where(distinct, _angle(got[o][rows, cols], ref[o][k]), 0))
    bad = valid & ((err > TOL) | (aerr > ANGLE))
    # pixels within EDGE_PX of an edge: accept the best neighbouring triangle
    if bad.any():
        st = np.stack([(cols[bad] + 0.5) / W, 1 - (rows[bad] + 0.5) / H], 1)
        still = []
        for r, c, ids in zip(rows[bad], cols[bad], _candidates(tri_st, W, H, st)):
            ids = ids[ref["valid"][ids]]
            e = np.zeros(len(ids))
            for o in ("stretch", "compression", "area_ratio"):
                e = np.maximum(e, np.abs(got[o][r, c, 0] - ref[o][ids]))
            dist = (ref["lam1"][ids] - ref["lam2"][ids]) > 1e-3
            for o in ("stretch_dir", "compression_dir"):
                a = _angle(np.broadcast_to(got[o][r, c], ref[o][ids].shape), ref[o][ids])
                e = np.maximum(e, np.where(dist & (a > ANGLE), np.inf, 0))
            still.append(len(ids) == 0 or e.min() > TOL)
        n_bad = int(np.sum(still))
    else:
        n_bad = 0
    print(f"  {name}: {len(k)} pixels, max strain error {err[valid].max():.2e}, max angle {aerr[valid].max():.3f} deg"
          f" ({int(bad.sum())} edge pixels resolved by a neighbour, {n_bad} unresolved)")
    assert n_bad == 0, f"{name}: {n_bad} pixels differ from the piecewise-linear reference"
    return mesh


def check_elbow_cage_matches_piecewise_linear(ctx):
    for frame in (13, 25):
        _compare(ctx, f"elbow_cage{frame}", "elbow_cage", frame)


def check_twist_matches_piecewise_linear(ctx):
    _compare(ctx, "twist25", "twist", 25)


def check_sphere_matches_piecewise_linear(ctx):
    _compare(ctx, "sphere2", "sphere_squash", 2)


def check_rest_frame_is_unstrained(ctx):
    cov = ctx.images["elbow_rest.coverage"][..., 0] > 0
    for o in ("stretch", "compression"):
        m = np.abs(ctx.images[f"elbow_rest.{o}"][..., 0][cov]).max()
        assert m < 1e-4, f"rest frame: |{o}| = {m:.2g}"


def _field_error(ctx, name, scene_name, frame, analytic, bake_scene=None):
    """Max |baked (sigma1, sigma2) - analytic| over covered pixels, at each pixel's rest position."""
    if bake_scene is not None:
        ctx.bake(name, bake_scene, ["stretch", "compression", "coverage"], res=[201, 171], frame=frame)
    cov = ctx.images[f"{name}.coverage"][..., 0] > 0
    H, W = cov.shape
    r, c = np.nonzero(cov)
    s, t = (c + 0.5) / W, 1 - (r + 0.5) / H
    theta, z = 2 * np.pi * s, -0.5 * M.CYL_LENGTH + M.CYL_LENGTH * t
    a, b = analytic(theta, z, frame)
    s1, s2 = np.maximum(a, b), np.minimum(a, b)
    g1 = ctx.images[f"{name}.stretch"][r, c, 0] + 1
    g2 = 1 / (ctx.images[f"{name}.compression"][r, c, 0] + 1)
    # the mesh's own chords under-sample the circle near the seam column; keep the interior of the chart
    inner = (s > 0.03) & (s < 0.97) & (t > 0.03) & (t < 0.97)
    return float(max(np.abs(g1 - s1)[inner].max(), np.abs(g2 - s2)[inner].max()))


def check_continuous_fields_converge(ctx):
    extra = os.path.join(ctx.out_dir, "extra")
    S.write_scenes(extra, list(S.EXTRA))
    for coarse, fine, analytic, bound in (("elbow_cage25", "elbow_fine", M.elbow_strain, 0.04),
                                          ("twist25", "twist_fine", M.twist_strain, 1e-3)):
        e_c = _field_error(ctx, coarse, None, 25, analytic)
        e_f = _field_error(ctx, f"{fine}25", None, 25, analytic, os.path.join(extra, fine + ".usda"))
        print(f"  {coarse} vs analytic: {e_c:.2e}; {fine}: {e_f:.2e}")
        assert e_c < bound, f"{coarse}: {e_c:.3g} from the analytic field (bound {bound})"
        assert e_f < 0.75 * e_c, f"refining {coarse} -> {fine} does not reduce the error ({e_c:.3g} -> {e_f:.3g})"
