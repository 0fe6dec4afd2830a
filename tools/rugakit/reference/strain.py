# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""NumPy reference implementation of Ruga's strain math (the OSL shaders implement the same; tests compare).

Conventions
-----------
- A Jacobian ``J`` has shape (..., 3, 2): its columns are dp/ds and dp/dt, the derivatives of a surface
  position with respect to the UV parameters (s, t).
- First fundamental form (Eq. 1): ``G = Jrᵀ Jr`` for the rest pose, ``g = Jdᵀ Jd`` for the deformed pose.
- Two strain models, see :func:`strain`:

  ``"paper"``: the paper's F = g·G⁻¹, B = F·Fᵀ, e = ½(I − B⁻¹) (Eq. 2); ε_s = λ1^(1/4) − 1,
  ε_c = λ2^(−1/4) − 1 (Eq. 3), with λ recovered from e as 1/(1 − 2 e_i) (Eq. 4). Exact only where the UV map
  is conformal (G a multiple of I).

  ``"intrinsic"``: the generalized eigenproblem g v = λ G v, λ = σ² (σ the principal stretches of the
  rest-to-deformed map, independent of the UV map); ε_s = σ1 − 1, ε_c = 1/σ2 − 1.

- Eigenvectors live in parameter space; their sign is fixed so that the first component is > 0, or, when
  that component is 0 (|v0| <= 1e-12 |v|), the second is > 0. :func:`lift` maps them to rest space (Eq. 5).
- Degenerate input (any non-finite entry, det G or det g not clearly positive) gives ``valid`` False and
  the values of zero strain: stretch = compression = 0, area_ratio = 1, lam1 = lam2 = 1 (cauchy_green)
  or 0 (euler_almansi), v_stretch = (1, 0), v_compress = (0, 1).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from ..io.usdmesh import MeshData

DET_REL_EPS = 1e-12  # a 2x2 form is degenerate when det <= DET_REL_EPS * trace² (σ2/σ1 below ~1e-6)
JAC_REL_EPS = 1e-12  # UV differentials are degenerate when |det| <= JAC_REL_EPS * |dst/dx| |dst/dy|
SIGN_EPS = 1e-12  # relative size below which an eigenvector component counts as 0 (sign convention)
NEAR_EDGE = 1e-5  # barycentric distance to an edge within which a rasterised pixel is "near an edge"

MODELS = ("intrinsic", "paper")
MEASURES = ("cauchy_green", "euler_almansi")


def fundamental_form(J: np.ndarray) -> np.ndarray:
    """First fundamental form Jᵀ J (Eq. 1): (..., 3, 2) -> (..., 2, 2)."""
    J = np.asarray(J, dtype=np.float64)
    return np.swapaxes(J, -1, -2) @ J


def jacobian_from_differentials(
    dPdx: np.ndarray, dPdy: np.ndarray, dstdx: np.ndarray, dstdy: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Solve [dPdx dPdy] = J [dstdx dstdy] for J (…, 3, 2); also return the validity mask.

    Screen-space differentials of P (…, 3) and of st (…, 2) determine J when the st differentials are
    independent. Where |det [dstdx dstdy]| <= JAC_REL_EPS |dstdx| |dstdy| (or anything is non-finite) J is 0
    and the mask False.
    """
    dPdx, dPdy, dstdx, dstdy = (np.asarray(a, dtype=np.float64) for a in (dPdx, dPdy, dstdx, dstdy))
    P = np.stack(np.broadcast_arrays(dPdx, dPdy), axis=-1)  # (..., 3, 2)
    sx, sy = np.broadcast_arrays(dstdx, dstdy)
    det = sx[..., 0] * sy[..., 1] - sy[..., 0] * sx[..., 1]
    scale = np.linalg.norm(sx, axis=-1) * np.linalg.norm(sy, axis=-1)
    with np.errstate(all="ignore"):
        finite = np.isfinite(P).all(axis=(-1, -2)) & np.isfinite(sx).all(axis=-1) & np.isfinite(sy).all(axis=-1)
        valid = finite & (np.abs(det) > JAC_REL_EPS * scale) & (scale > 0)
        safe = np.where(valid, det, 1.0)
        # inverse of M = [[sx0, sy0], [sx1, sy1]]
        inv = np.stack(
            [np.stack([sy[..., 1], -sy[..., 0]], axis=-1), np.stack([-sx[..., 1], sx[..., 0]], axis=-1)], axis=-2
        ) / safe[..., None, None]
        J = P @ inv
    J = np.where(valid[..., None, None], J, 0.0)
    return J, valid


def _canonical_sign(v: np.ndarray) -> np.ndarray:
    """Flip 2-vectors (…, 2) so that v0 > 0, or v1 > 0 where |v0| <= SIGN_EPS |v|."""
    n = np.linalg.norm(v, axis=-1)
    v0, v1 = v[..., 0], v[..., 1]
    small = np.abs(v0) <= SIGN_EPS * n
    flip = np.where(small, v1 < 0, v0 < 0)
    return np.where(flip[..., None], -v, v)


def eig_sym2(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Eigen decomposition of [[a, b], [b, c]] via np.linalg.eigh: (lam1, lam2, v1, v2), lam1 >= lam2.

    Eigenvectors (…, 2) are unit length with the sign convention of the module. Non-finite input gives NaN.
    """
    a, b, c = np.broadcast_arrays(*(np.asarray(x, dtype=np.float64) for x in (a, b, c)))
    finite = np.isfinite(a) & np.isfinite(b) & np.isfinite(c)
    M = np.stack([np.stack([a, b], axis=-1), np.stack([b, c], axis=-1)], axis=-2)
    M = np.where(finite[..., None, None], M, np.eye(2))
    w, V = np.linalg.eigh(M)  # ascending
    lam1, lam2 = w[..., 1], w[..., 0]
    v1, v2 = _canonical_sign(V[..., :, 1]), _canonical_sign(V[..., :, 0])
    nan = ~finite
    lam1, lam2 = np.where(nan, np.nan, lam1), np.where(nan, np.nan, lam2)
    v1, v2 = np.where(nan[..., None], np.nan, v1), np.where(nan[..., None], np.nan, v2)
    return lam1, lam2, v1, v2


def _sym_parts(M: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(m00, symmetric m01, m11) of (…, 2, 2) matrices."""
    return M[..., 0, 0], 0.5 * (M[..., 0, 1] + M[..., 1, 0]), M[..., 1, 1]


def _mat(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray) -> np.ndarray:
    """[[a, b], [c, d]] as (…, 2, 2)."""
    return np.stack([np.stack([a, b], axis=-1), np.stack([c, d], axis=-1)], axis=-2)


Arrays6 = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]


def _solve_tensor(T: np.ndarray, measure: str) -> Arrays6:
    """Eigensolve the symmetric stretch tensor T (B or C) or, for euler_almansi, ½(I − T⁻¹).

    Returns (lam1, lam2) of the solved tensor, (v1, v2) and (Λ1, Λ2) the eigenvalues of T itself.
    """
    t00, t01, t11 = _sym_parts(T)
    if measure == "cauchy_green":
        lam1, lam2, v1, v2 = eig_sym2(t00, t01, t11)
        return lam1, lam2, v1, v2, lam1, lam2
    det = t00 * t11 - t01 * t01
    # e = ½(I − T⁻¹) (Eq. 2), T⁻¹ = adj(T) / det
    e00 = 0.5 * (1.0 - t11 / det)
    e01 = 0.5 * (t01 / det)
    e11 = 0.5 * (1.0 - t00 / det)
    lam1, lam2, v1, v2 = eig_sym2(e00, e01, e11)
    # Eq. 4: λ = 1 / (1 − 2 e)
    return lam1, lam2, v1, v2, 1.0 / (1.0 - 2.0 * lam1), 1.0 / (1.0 - 2.0 * lam2)


def strain(
    G: np.ndarray, g: np.ndarray, model: str = "intrinsic", measure: str = "cauchy_green"
) -> dict[str, np.ndarray]:
    """Principal strains from the rest and deformed first fundamental forms G, g (…, 2, 2).

    Returns a dict of arrays over the batch shape: ``stretch`` (ε_s), ``compression`` (ε_c), ``lam1`` >=
    ``lam2`` (eigenvalues of the tensor that was eigensolved: B or C for cauchy_green, e or E for
    euler_almansi), ``v_stretch`` / ``v_compress`` (…, 2) parameter-space directions (Euclidean-normalised
    for "paper", G-normalised for "intrinsic"), ``area_ratio`` = sqrt(det g / det G) and ``valid``.
    Inputs are symmetrised ((M + Mᵀ)/2). See the module docstring for the degenerate case.
    """
    if model not in MODELS:
        raise ValueError(f"model must be one of {MODELS}, not {model!r}")
    if measure not in MEASURES:
        raise ValueError(f"measure must be one of {MEASURES}, not {measure!r}")
    G, g = np.broadcast_arrays(np.asarray(G, dtype=np.float64), np.asarray(g, dtype=np.float64))
    a, b, c = _sym_parts(G)
    p, q, r = _sym_parts(g)
    with np.errstate(all="ignore"):
        finite = np.isfinite(G).all(axis=(-1, -2)) & np.isfinite(g).all(axis=(-1, -2))
        detG, trG = a * c - b * b, a + c
        detg, trg = p * r - q * q, p + r
        valid = finite & (trG > 0) & (detG > DET_REL_EPS * trG * trG) & (trg > 0) & (detg > DET_REL_EPS * trg * trg)
        # Degenerate entries are replaced by G = g = I (zero strain) and masked at the end.
        one, zero = np.ones_like(a), np.zeros_like(a)
        a, b, c = np.where(valid, a, one), np.where(valid, b, zero), np.where(valid, c, one)
        p, q, r = np.where(valid, p, one), np.where(valid, q, zero), np.where(valid, r, one)
        detG, detg = a * c - b * b, p * r - q * q
        gm = _mat(p, q, q, r)

        if model == "paper":
            Ginv = _mat(c, -b, -b, a) / detG[..., None, None]
            F = gm @ Ginv  # F = g G⁻¹
            B = F @ np.swapaxes(F, -1, -2)  # B = F Fᵀ
            lam1, lam2, v1, v2, L1, L2 = _solve_tensor(B, measure)
            stretch = L1**0.25 - 1.0  # Eq. 3
            compression = L2**-0.25 - 1.0
        else:
            # G = L Lᵀ (Cholesky); C = L⁻¹ g L⁻ᵀ has the eigenvalues σ² of g v = λ G v.
            l11 = np.sqrt(a)
            l21 = b / l11
            l22 = np.sqrt(c - l21 * l21)
            Linv = _mat(1.0 / l11, zero, -l21 / (l11 * l22), 1.0 / l22)
            C = Linv @ gm @ np.swapaxes(Linv, -1, -2)
            lam1, lam2, w1, w2, L1, L2 = _solve_tensor(C, measure)
            # v = L⁻ᵀ w (G-orthonormal already; renormalised against rounding), then the sign convention
            LinvT = np.swapaxes(Linv, -1, -2)
            Gm = _mat(a, b, b, c)

            def to_param(w: np.ndarray) -> np.ndarray:
                v = (LinvT @ w[..., None])[..., 0]
                return _canonical_sign(v / np.sqrt(np.einsum("...i,...ij,...j->...", v, Gm, v))[..., None])

            v1, v2 = to_param(w1), to_param(w2)
            stretch = np.sqrt(L1) - 1.0
            compression = 1.0 / np.sqrt(L2) - 1.0
        area_ratio = np.sqrt(detg / detG)

        ok = (
            np.isfinite(stretch)
            & np.isfinite(compression)
            & np.isfinite(area_ratio)
            & (L2 > 0)
            & np.isfinite(v1).all(axis=-1)
            & np.isfinite(v2).all(axis=-1)
        )
    valid = valid & ok
    rest_lam = 1.0 if measure == "cauchy_green" else 0.0
    e0, e1 = np.array([1.0, 0.0]), np.array([0.0, 1.0])
    return {
        "stretch": np.where(valid, stretch, 0.0),
        "compression": np.where(valid, compression, 0.0),
        "lam1": np.where(valid, lam1, rest_lam),
        "lam2": np.where(valid, lam2, rest_lam),
        "v_stretch": np.where(valid[..., None], v1, e0),
        "v_compress": np.where(valid[..., None], v2, e1),
        "area_ratio": np.where(valid, area_ratio, 1.0),
        "valid": valid,
    }


def lift(Jr: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rest-space unit direction v_x dp/ds + v_y dp/dt of a parameter-space vector (Eq. 5); 0 if degenerate."""
    Jr, v = np.asarray(Jr, dtype=np.float64), np.asarray(v, dtype=np.float64)
    d = (Jr @ v[..., None])[..., 0]
    with np.errstate(all="ignore"):
        n = np.linalg.norm(d, axis=-1, keepdims=True)
        ok = np.isfinite(n) & (n > 0)
        return np.where(ok, d / np.where(ok, n, 1.0), 0.0)


def triangle_strains(
    mesh: MeshData, model: str = "intrinsic", measure: str = "cauchy_green"
) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """Exact strain of the mesh's piecewise-linear map, one value per fan triangle.

    Each triangle's linear maps st -> rest and st -> deformed give constant Jacobians Jr, Jd. Returns the
    :func:`strain` dict (plus ``stretch_dir`` / ``compression_dir``, unit rest-space vectors from
    :func:`lift`, and ``Jr``, ``Jd``) and the triangles' st coordinates (T, 3, 2). A triangle whose UV or
    3D shape is degenerate is invalid.
    """
    vi, si = mesh.triangles()
    tri_st = np.asarray(mesh.st, dtype=np.float64)[si]
    rest = np.asarray(mesh.rest, dtype=np.float64)[vi]
    pts = np.asarray(mesh.points, dtype=np.float64)[vi]
    dst1, dst2 = tri_st[:, 1] - tri_st[:, 0], tri_st[:, 2] - tri_st[:, 0]
    Jr, ok_r = jacobian_from_differentials(rest[:, 1] - rest[:, 0], rest[:, 2] - rest[:, 0], dst1, dst2)
    Jd, ok_d = jacobian_from_differentials(pts[:, 1] - pts[:, 0], pts[:, 2] - pts[:, 0], dst1, dst2)
    res = strain(fundamental_form(Jr), fundamental_form(Jd), model, measure)
    valid = res["valid"] & ok_r & ok_d
    res["valid"] = valid
    res["stretch_dir"] = lift(Jr, res["v_stretch"])
    res["compression_dir"] = lift(Jr, res["v_compress"])
    res["Jr"], res["Jd"] = Jr, Jd
    return res, tri_st


def rasterize_uv(tri_st: np.ndarray, W: int, H: int) -> tuple[np.ndarray, np.ndarray]:
    """Which triangle covers each pixel of a W×H UV-space image (row 0 at the top).

    Pixel (c, r) is sampled at st = ((c + 0.5)/W, 1 − (r + 0.5)/H). Returns ``index`` (H, W) int64 (lowest
    covering triangle, −1 where none) and ``near_edge`` (H, W) bool: the pixel centre lies within NEAR_EDGE
    (barycentric) of an edge of a triangle, so either neighbour is an acceptable answer there. Triangles
    with non-finite or zero-area st are skipped.
    """
    tri = np.asarray(tri_st, dtype=np.float64).reshape(-1, 3, 2)
    index = np.full(H * W, np.iinfo(np.int64).max, dtype=np.int64)
    near = np.zeros(H * W, dtype=bool)
    p0 = tri[:, 0]
    e1, e2 = tri[:, 1] - p0, tri[:, 2] - p0
    with np.errstate(all="ignore"):
        det = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
        span = np.ptp(tri, axis=1).max(axis=1)
        ok = np.isfinite(tri).all(axis=(1, 2)) & (np.abs(det) > 1e-14 * span * span)
        lo = tri.min(axis=1) - NEAR_EDGE * span[:, None]
        hi = tri.max(axis=1) + NEAR_EDGE * span[:, None]
        c0 = np.ceil(lo[:, 0] * W - 0.5)
        c1 = np.floor(hi[:, 0] * W - 0.5)
        r0 = np.ceil(H * (1.0 - hi[:, 1]) - 0.5)
        r1 = np.floor(H * (1.0 - lo[:, 1]) - 0.5)
    c0, r0 = np.clip(np.nan_to_num(c0), 0, W), np.clip(np.nan_to_num(r0), 0, H)
    c1, r1 = np.clip(np.nan_to_num(c1), -1, W - 1), np.clip(np.nan_to_num(r1), -1, H - 1)
    bw, bh = (c1 - c0 + 1).astype(np.int64), (r1 - r0 + 1).astype(np.int64)
    ok &= (bw > 0) & (bh > 0)
    ids = np.nonzero(ok)[0]
    if ids.size:
        ids = ids[np.lexsort((bw[ids], bh[ids]))]  # similar boxes together: little padding
        budget = 1 << 21  # candidate pixels per chunk
        start = 0
        while start < ids.size:
            # grow the chunk while its padded box fits the budget (at least one triangle)
            stop, mh, mw = start, 0, 0
            while stop < ids.size:
                t = ids[stop]
                nh, nw = max(mh, bh[t]), max(mw, bw[t])
                if stop > start and (stop - start + 1) * nh * nw > budget:
                    break
                mh, mw, stop = nh, nw, stop + 1
            sel = ids[start:stop]
            start = stop
            cols = c0[sel, None, None].astype(np.int64) + np.arange(mw)[None, None, :]
            rows = r0[sel, None, None].astype(np.int64) + np.arange(mh)[None, :, None]
            inbox = (cols <= c1[sel, None, None]) & (rows <= r1[sel, None, None])
            s = (cols + 0.5) / W - p0[sel, 0, None, None]
            t = 1.0 - (rows + 0.5) / H - p0[sel, 1, None, None]
            d = det[sel, None, None]
            l1 = (s * e2[sel, 1, None, None] - t * e2[sel, 0, None, None]) / d
            l2 = (t * e1[sel, 0, None, None] - s * e1[sel, 1, None, None]) / d
            lmin = np.minimum(np.minimum(l1, l2), 1.0 - l1 - l2)
            flat = np.broadcast_to(rows * W + cols, lmin.shape)
            hit = inbox & (lmin >= -1e-12)
            np.minimum.at(index, flat[hit], np.broadcast_to(sel[:, None, None], lmin.shape)[hit])
            close = inbox & (np.abs(lmin) <= NEAR_EDGE)
            near[flat[close]] = True
    index[index == np.iinfo(np.int64).max] = -1
    return index.reshape(H, W), near.reshape(H, W)
