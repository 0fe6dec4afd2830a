# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""rugakit.reference.strain against analytic solutions: strains of known affine maps, invariances, degeneracies."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

from rugakit.reference.strain import (
    MEASURES,
    MODELS,
    eig_sym2,
    fundamental_form,
    jacobian_from_differentials,
    lift,
    rasterize_uv,
    strain,
    triangle_strains,
)
from rugakit.io.usdmesh import MeshData

RNG_SEED = 20261213


def rot2(a: float) -> np.ndarray:
    """2×2 rotation by `a` radians."""
    return np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])


def frame3(rng: np.random.Generator) -> np.ndarray:
    """A random 3×2 orthonormal frame (a tangent plane embedded in 3D)."""
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    return q[:, :2]


def rot3(rng: np.random.Generator) -> np.ndarray:
    """A random proper rotation."""
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


def case(rng: np.random.Generator, s1: float, s2: float, conformal: bool = True) -> dict:
    """Rest/deformed Jacobians of an in-plane map F = R(α) diag(s1, s2) R(β)ᵀ followed by a rigid motion.

    The rest surface is E·A (E a 3×2 orthonormal frame, A = scale·rotation when conformal, else a general
    matrix); the true principal stretches are (s1, s2) and the rest-space stretch direction E R(β) e1.
    """
    E = frame3(rng)
    if conformal:
        A = rng.uniform(0.05, 2.0) * rot2(rng.uniform(0, 2 * math.pi))
    else:
        A = rng.normal(size=(2, 2))
        while np.linalg.cond(A) > 10:  # general but well conditioned
            A = rng.normal(size=(2, 2))
    al, be = rng.uniform(0, 2 * math.pi, size=2)
    F = rot2(al) @ np.diag([s1, s2]) @ rot2(be).T
    Jr = E @ A
    Jd = rot3(rng) @ E @ F @ A
    return {"Jr": Jr, "Jd": Jd, "s1": s1, "s2": s2, "dir1": E @ rot2(be)[:, 0], "dir2": E @ rot2(be)[:, 1]}


def run(c: dict, model: str, measure: str) -> dict:
    """strain() of a case."""
    return strain(fundamental_form(c["Jr"]), fundamental_form(c["Jd"]), model, measure)


STRETCH_PAIRS = [(1.5, 1.0), (1.0, 0.7), (1.3, 0.8), (2.0, 0.5), (1.2, 1.1), (0.9, 0.6), (1.0, 1.0)]


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("measure", MEASURES)
def test_known_stretches_conformal(model: str, measure: str) -> None:
    """Both models recover the principal stretches and directions of known maps when the UV map is conformal."""
    rng = np.random.default_rng(RNG_SEED)
    for s1, s2 in STRETCH_PAIRS:
        for _ in range(5):
            c = case(rng, s1, s2)
            r = run(c, model, measure)
            assert r["valid"]
            assert r["stretch"] == pytest.approx(s1 - 1.0, abs=1e-10)
            assert r["compression"] == pytest.approx(1.0 / s2 - 1.0, abs=1e-10)
            assert r["area_ratio"] == pytest.approx(s1 * s2, rel=1e-10)
            if s1 - s2 > 1e-3:
                d1, d2 = lift(c["Jr"], r["v_stretch"]), lift(c["Jr"], r["v_compress"])
                assert abs(d1 @ c["dir1"]) == pytest.approx(1.0, abs=1e-9)
                assert abs(d2 @ c["dir2"]) == pytest.approx(1.0, abs=1e-9)


def test_intrinsic_exact_for_any_uv_map() -> None:
    """The intrinsic model gives the true stretches whatever the UV map; directions are G-orthonormal."""
    rng = np.random.default_rng(RNG_SEED + 1)
    for s1, s2 in STRETCH_PAIRS:
        for measure in MEASURES:
            c = case(rng, s1, s2, conformal=False)
            r = run(c, "intrinsic", measure)
            assert r["stretch"] == pytest.approx(s1 - 1.0, abs=1e-10)
            assert r["compression"] == pytest.approx(1.0 / s2 - 1.0, abs=1e-10)
            G = fundamental_form(c["Jr"])
            V = np.stack([r["v_stretch"], r["v_compress"]], axis=1)
            np.testing.assert_allclose(V.T @ G @ V, np.eye(2), atol=1e-10)
            if s1 - s2 > 1e-3:
                assert abs(lift(c["Jr"], r["v_stretch"]) @ c["dir1"]) == pytest.approx(1.0, abs=1e-9)


def test_paper_model_deviates_when_not_conformal() -> None:
    """The nonconformal plane: UV stretched 2:1, F = R(30°) diag(0.6, 1) R(−30°); truth (1, 0.6) at 30°."""
    Jr = np.array([[0.1, 0.0], [0.0, 0.05], [0.0, 0.0]])  # st -> 0.1 × 0.05 m
    F2 = rot2(math.radians(30)) @ np.diag([0.6, 1.0]) @ rot2(math.radians(-30))
    F = np.eye(3)
    F[:2, :2] = F2
    Jd = F @ Jr
    G, g = fundamental_form(Jr), fundamental_form(Jd)
    truth = strain(G, g, "intrinsic")
    assert truth["stretch"] == pytest.approx(0.0, abs=1e-12)
    assert truth["compression"] == pytest.approx(1 / 0.6 - 1, abs=1e-12)
    cdir = lift(Jr, truth["v_compress"])
    assert abs(cdir @ [math.cos(math.radians(30)), math.sin(math.radians(30)), 0]) == pytest.approx(1, abs=1e-12)
    for measure in MEASURES:
        paper = strain(G, g, "paper", measure)
        dev = max(abs(paper["stretch"] - truth["stretch"]), abs(paper["compression"] - truth["compression"]))
        assert dev > 0.01


@pytest.mark.parametrize("model", MODELS)
def test_euler_almansi_equals_cauchy_green(model: str) -> None:
    """Solving e = ½(I − B⁻¹) and recovering λ (Eq. 4) gives the same strains and directions as B."""
    rng = np.random.default_rng(RNG_SEED + 2)
    cases = [case(rng, s1, s2, conformal=bool(i % 2)) for i, (s1, s2) in enumerate(STRETCH_PAIRS[:-1] * 3)]
    G = np.stack([fundamental_form(c["Jr"]) for c in cases])
    g = np.stack([fundamental_form(c["Jd"]) for c in cases])
    cg, ea = strain(G, g, model, "cauchy_green"), strain(G, g, model, "euler_almansi")
    for key in ("stretch", "compression", "area_ratio"):
        np.testing.assert_allclose(ea[key], cg[key], rtol=1e-9, atol=1e-12)
    for key in ("v_stretch", "v_compress"):
        np.testing.assert_allclose(ea[key], cg[key], rtol=1e-7, atol=1e-9)
    # e = ½(1 − 1/λ) relates the two eigenvalue sets
    np.testing.assert_allclose(ea["lam1"], 0.5 * (1 - 1 / cg["lam1"]), atol=1e-12)
    np.testing.assert_allclose(ea["lam2"], 0.5 * (1 - 1 / cg["lam2"]), atol=1e-12)


@pytest.mark.parametrize("model", MODELS)
def test_rotation_invariance(model: str) -> None:
    """Rigid motions of rest and deformed surfaces (independently) and UV rotations leave strains unchanged."""
    rng = np.random.default_rng(RNG_SEED + 3)
    c = case(rng, 1.4, 0.75, conformal=(model == "paper"))
    base = run(c, model, "cauchy_green")
    for _ in range(5):
        Q = rot2(rng.uniform(0, 2 * math.pi))  # rotate the UV parameters: J -> J Q
        moved = {"Jr": rot3(rng) @ c["Jr"] @ Q, "Jd": rot3(rng) @ c["Jd"] @ Q}
        r = run(moved, model, "cauchy_green")
        assert r["stretch"] == pytest.approx(base["stretch"], abs=1e-10)
        assert r["compression"] == pytest.approx(base["compression"], abs=1e-10)
        assert r["area_ratio"] == pytest.approx(base["area_ratio"], rel=1e-10)
        # directions transform contravariantly (v -> Qᵀ v), up to sign
        assert abs(r["v_stretch"] @ (Q.T @ base["v_stretch"])) == pytest.approx(
            np.linalg.norm(base["v_stretch"]) ** 2, rel=1e-8
        )


def test_intrinsic_invariant_under_reparametrisation() -> None:
    """J -> J A for any invertible A (including a flip) changes nothing in the intrinsic model."""
    rng = np.random.default_rng(RNG_SEED + 4)
    c = case(rng, 1.25, 0.8, conformal=False)
    base = run(c, "intrinsic", "euler_almansi")
    for A in (np.array([[2.0, 0.3], [0.1, 0.5]]), np.array([[0.0, 1.0], [1.0, 0.0]]), np.diag([3.0, -0.2])):
        r = run({"Jr": c["Jr"] @ A, "Jd": c["Jd"] @ A}, "intrinsic", "euler_almansi")
        assert r["stretch"] == pytest.approx(base["stretch"], abs=1e-10)
        assert r["compression"] == pytest.approx(base["compression"], abs=1e-10)
        d_new = lift(c["Jr"] @ A, r["v_stretch"])
        d_old = lift(c["Jr"], base["v_stretch"])
        assert abs(d_new @ d_old) == pytest.approx(1.0, abs=1e-9)


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("measure", MEASURES)
def test_degenerate_inputs(model: str, measure: str) -> None:
    """Non-finite or singular forms give valid False and the finite values of zero strain."""
    nan, inf = math.nan, math.inf
    good = np.array([[1.0, 0.1], [0.1, 2.0]])
    bad = [
        np.full((2, 2), nan),
        np.array([[inf, 0.0], [0.0, 1.0]]),
        np.zeros((2, 2)),
        np.array([[1.0, 1.0], [1.0, 1.0]]),  # rank 1
        np.array([[1.0, 2.0], [2.0, 1.0]]),  # indefinite
        -np.eye(2),
        np.array([[1e-300, 0.0], [0.0, 1.0]]),  # aspect far beyond DET_REL_EPS
    ]
    G = np.stack([good] * len(bad) + bad)
    g = np.stack(bad + [good] * len(bad))
    r = strain(G, g, model, measure)
    for key, value in r.items():
        assert np.isfinite(value).all(), key
    assert not r["valid"].any()
    assert (r["stretch"] == 0).all() and (r["compression"] == 0).all() and (r["area_ratio"] == 1).all()
    np.testing.assert_array_equal(r["v_stretch"], np.broadcast_to([1.0, 0.0], r["v_stretch"].shape))
    np.testing.assert_array_equal(r["v_compress"], np.broadcast_to([0.0, 1.0], r["v_compress"].shape))
    ok = strain(good, 1.21 * good, model, measure)
    assert ok["valid"] and ok["stretch"] == pytest.approx(0.1) and ok["compression"] == pytest.approx(1 / 1.1 - 1)


def test_eig_sym2_closed_form_and_signs() -> None:
    """Eigenvalues match tr/2 ± sqrt((a−c)²/4 + b²); A v = λ v; the sign convention holds."""
    rng = np.random.default_rng(RNG_SEED + 5)
    a, b, c = rng.normal(size=(3, 200))
    lam1, lam2, v1, v2 = eig_sym2(a, b, c)
    root = np.sqrt(0.25 * (a - c) ** 2 + b * b)
    np.testing.assert_allclose(lam1, 0.5 * (a + c) + root, atol=1e-12)
    np.testing.assert_allclose(lam2, 0.5 * (a + c) - root, atol=1e-12)
    M = np.stack([np.stack([a, b], -1), np.stack([b, c], -1)], -2)
    for lam, v in ((lam1, v1), (lam2, v2)):
        np.testing.assert_allclose((M @ v[..., None])[..., 0], lam[:, None] * v, atol=1e-12)
        np.testing.assert_allclose(np.linalg.norm(v, axis=-1), 1.0, atol=1e-12)
        assert (v[:, 0] > 0).all()  # random vectors never have an exactly zero first component
    # first component zero -> second positive
    l1, l2, w1, w2 = eig_sym2(1.0, 0.0, 2.0)
    assert (l1, l2) == (2.0, 1.0)
    np.testing.assert_array_equal(w1, [0.0, 1.0])
    np.testing.assert_array_equal(w2, [1.0, 0.0])
    l1, l2, w1, w2 = eig_sym2(2.0, 1.0, 2.0)
    np.testing.assert_allclose(w1, [2**-0.5, 2**-0.5], atol=1e-15)
    np.testing.assert_allclose(w2, [2**-0.5, -(2**-0.5)], atol=1e-15)
    assert np.isnan(eig_sym2(math.nan, 0.0, 1.0)[0])


def test_strain_directions_follow_sign_convention() -> None:
    """v_stretch / v_compress have a positive first component (or zero first and positive second)."""
    rng = np.random.default_rng(RNG_SEED + 6)
    cases = [case(rng, 1.3, 0.7, conformal=False) for _ in range(50)]
    G = np.stack([fundamental_form(c["Jr"]) for c in cases])
    g = np.stack([fundamental_form(c["Jd"]) for c in cases])
    for model in MODELS:
        r = strain(G, g, model)
        for v in (r["v_stretch"], r["v_compress"]):
            assert (v[:, 0] > 0).all()
    # axis-aligned: compression along t exactly -> (0, +)
    r = strain(np.eye(2), np.diag([1.5, 0.5]))
    np.testing.assert_allclose(r["v_stretch"], [1.0, 0.0])
    np.testing.assert_allclose(r["v_compress"], [0.0, 1.0])


def test_jacobian_from_differentials() -> None:
    """Screen differentials of a known linear map recover J; parallel st differentials are invalid."""
    rng = np.random.default_rng(RNG_SEED + 7)
    J = rng.normal(size=(100, 3, 2))
    dst = rng.normal(size=(100, 2, 2))  # columns: dst/dx, dst/dy
    dP = J @ dst
    got, ok = jacobian_from_differentials(dP[..., 0], dP[..., 1], dst[..., 0], dst[..., 1])
    assert ok.all()
    np.testing.assert_allclose(got, J, atol=1e-9)
    got, ok = jacobian_from_differentials([1, 0, 0], [2, 0, 0], [0.1, 0.2], [0.2, 0.4])
    assert not ok and (got == 0).all()
    got, ok = jacobian_from_differentials([math.nan, 0, 0], [0, 1, 0], [1, 0], [0, 1])
    assert not ok and np.isfinite(got).all()


def test_lift() -> None:
    """lift() is Jr·v normalised (Eq. 5), and 0 for a degenerate Jacobian."""
    Jr = np.array([[2.0, 0.0], [0.0, 3.0], [0.0, 4.0]])
    np.testing.assert_allclose(lift(Jr, np.array([0.0, 1.0])), [0.0, 0.6, 0.8])
    np.testing.assert_allclose(lift(Jr, np.array([1.0, 0.0])), [1.0, 0.0, 0.0])
    np.testing.assert_array_equal(lift(np.zeros((3, 2)), np.array([1.0, 0.0])), [0.0, 0.0, 0.0])


def test_triangle_strains_single_triangle() -> None:
    """One triangle, st -> rest conformal, rest -> deformed diag(2, 0.5): stretch 1, compression 1."""
    rest = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    mesh = MeshData(
        path="/T",
        points=rest * [2.0, 0.5, 1.0] + [5.0, 0.0, 1.0],
        rest=rest,
        rest_source="primvars:Pref",
        face_counts=np.array([3]),
        face_indices=np.array([0, 1, 2]),
        st=np.array([[0.0, 0.0], [0.5, 0.0], [0.0, 0.5]]),
        st_indices=np.array([0, 1, 2]),
        subdivision="none",
    )
    for model in MODELS:
        res, tri_st = triangle_strains(mesh, model)
        assert res["stretch"][0] == pytest.approx(1.0, abs=1e-12)
        assert res["compression"][0] == pytest.approx(1.0, abs=1e-12)
        np.testing.assert_allclose(res["stretch_dir"][0], [1, 0, 0], atol=1e-12)
        np.testing.assert_allclose(res["compression_dir"][0], [0, 1, 0], atol=1e-12)
        np.testing.assert_allclose(tri_st[0], mesh.st)
    # a zero-area UV triangle is invalid, not an exception
    mesh.st = np.array([[0.0, 0.0], [0.5, 0.0], [1.0, 0.0]])
    res, _ = triangle_strains(mesh)
    assert not res["valid"][0] and res["stretch"][0] == 0


def test_rasterize_two_triangles() -> None:
    """The unit square split along s = t; row 0 is the top (t near 1); edge pixels are flagged."""
    W = H = 8
    tri = np.array([[[0, 0], [1, 0], [1, 1]], [[0, 0], [1, 1], [0, 1]]], dtype=float)  # below / above s = t
    idx, near = rasterize_uv(tri, W, H)
    assert idx.shape == (H, W) and near.shape == (H, W)
    for r in range(H):
        for c in range(W):
            s, t = (c + 0.5) / W, 1 - (r + 0.5) / H
            if abs(s - t) < 1e-12:
                assert near[r, c] and idx[r, c] in (0, 1)
            else:
                assert idx[r, c] == (0 if s > t else 1)
                assert not near[r, c]
    assert idx[0, 0] == 1  # top-left pixel: small s, large t
    # a triangle covering the lower-left quarter only
    idx, near = rasterize_uv(np.array([[[0, 0], [0.5, 0], [0, 0.5]]]), 4, 4)
    expected = np.full((4, 4), -1)
    expected[3, 0] = expected[3, 1] = expected[2, 0] = 0  # centres (.125,.125), (.375,.125), (.125,.375)
    np.testing.assert_array_equal(idx, expected)
    # degenerate and non-finite triangles are skipped
    idx, _ = rasterize_uv(np.array([[[0, 0], [1, 1], [0.5, 0.5]], [[0, 0], [math.nan, 0], [0, 1]]]), 4, 4)
    assert (idx == -1).all()


def test_rasterize_grid_fast_and_complete() -> None:
    """A 64×64-quad grid (8192 triangles) on 256²: every pixel covered by the analytically expected cell, < 2 s."""
    n, W = 64, 256
    u = np.arange(n + 1) / n
    cells = []
    for j in range(n):
        for i in range(n):
            a, b, c, d = (u[i], u[j]), (u[i + 1], u[j]), (u[i + 1], u[j + 1]), (u[i], u[j + 1])
            cells += [[a, b, c], [a, c, d]]
    tri = np.array(cells)
    t0 = time.perf_counter()
    idx, near = rasterize_uv(tri, W, W)
    assert time.perf_counter() - t0 < 2.0
    assert (idx >= 0).all()
    c = np.arange(W)
    s = (c + 0.5) / W
    t = 1 - (c + 0.5) / W
    S, T = np.meshgrid(s, t)  # [r, c]
    i, j = np.floor(S * n).astype(int), np.floor(T * n).astype(int)
    upper = (T * n - j) > (S * n - i)  # above the cell diagonal -> second triangle
    expected = 2 * (j * n + i) + upper
    ok = (idx == expected) | near
    assert ok.all()
