# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""The real face: where the wrinkles appear, from anatomy, not from the shader's own output.

Regions are boxes in the neutral (rest) pose, metres, Z up, the face looking down -Y, placed from the mesh's
own landmarks (its eye openings are boundary loops at |x| 0.0205-0.0445 m, z 0.029-0.0425 m): the forehead
above the brows, the crow's-feet skin just outside the outer eye corners. Each pixel of a tile-1001 bake is
assigned the rest centroid of the triangle covering it by a NumPy rasterisation of the UVs (the reference).
"""

from __future__ import annotations

import os
import subprocess

import numpy as np

from rugakit.reference import folds as FR
from rugakit.reference import strain as R
from rugakit.contract.presets import load_presets
from rugakit.io.usdmesh import read_stage
from rugakit.site.paths import REPO_ROOT as REPO

FACE = os.path.join(REPO, "data", "ict_face", "ict_face_expressions.usdc")
#: (x range as |x|, y max, z range) of the regions in the rest pose
FOREHEAD = ((0.0, 0.045), -0.075, (0.060, 0.095))
CROWS_FEET = ((0.047, 0.062), -0.045, (0.022, 0.050))


def _rest_at_pixels(w, h, tile=1001):
    """(H, W, 3) rest centroid of the triangle covering each pixel of `tile` (NaN where none)."""
    mesh = read_stage(FACE, 1).meshes[0]
    tri_v, tri_st = mesh.triangles()
    du, dv = (tile - 1001) % 10, (tile - 1001) // 10
    st = np.asarray(mesh.st, dtype=np.float64)[tri_st] - [du, dv]
    idx, _ = R.rasterize_uv(st, w, h)
    cent = mesh.rest[tri_v].mean(axis=1)
    out = np.full((h, w, 3), np.nan)
    out[idx >= 0] = cent[idx[idx >= 0]]
    return out, idx


def _region(rest, box):
    (x0, x1), ymax, (z0, z1) = box
    ax = np.abs(rest[..., 0])
    with np.errstate(invalid="ignore"):
        return (ax >= x0) & (ax <= x1) & (rest[..., 1] <= ymax) & (rest[..., 2] >= z0) & (rest[..., 2] <= z1)


def check_no_wrinkles_at_rest(ctx):
    """Frame 1 is the neutral mesh itself: wrinkle_amount < 0.01 everywhere (the issue's bound), strain < 1e-3
    (float32 rounding of the derivatives in the sliver polygons at the lid and lip rims reaches 3e-4; the
    compression threshold is 0.02), Pref bound."""
    cov = ctx.images["rest.coverage"][..., 0] > 0
    assert cov.mean() > 0.3, f"the face covers only {cov.mean():.0%} of tile 1001"
    amount = ctx.images["rest.wrinkle_amount"][..., 0][cov]
    assert amount.max() < 0.01, f"wrinkles at rest: wrinkle_amount up to {amount.max():.3g}"
    for out in ("compression", "stretch"):
        err = np.abs(ctx.images[f"rest.{out}"][..., 0][cov]).max()
        assert err < 1e-3, f"{out} at rest up to {err:.3g}"
    assert np.unique(ctx.images["rest.rest_binding"][..., 0][cov]).tolist() == [1.0]


def _share(ctx, name, box, level=0.05):
    h, w = ctx.images[f"{name}.coverage"].shape[:2]
    rest, idx = _rest_at_pixels(w, h)
    cov = ctx.images[f"{name}.coverage"][..., 0] > 0
    assert np.array_equal(cov, idx >= 0) or (cov != (idx >= 0)).mean() < 0.01, "coverage differs from the UVs"
    reg = _region(rest, box) & cov
    assert reg.sum() > 50, f"region {box} holds only {reg.sum()} pixels"
    amount = ctx.images[f"{name}.wrinkle_amount"][..., 0]
    return float((amount[reg] > level).mean()), float(np.median(amount[reg])), reg


def check_surprise_forehead(ctx):
    """Raised brows compress the forehead vertically: wrinkles over most of it, crests running across."""
    share, med, reg = _share(ctx, "surprise", FOREHEAD)
    print(f"    surprise: forehead share with wrinkles {share:.2f}, median amount {med:.3f}")
    assert share > 0.5, f"surprise: only {share:.0%} of the forehead wrinkles (amount > 0.05)"
    # compressed vertically: the compression direction is mostly along Z there (crests horizontal)
    d = ctx.images["surprise.compression_dir"][reg].astype(np.float64)
    amt = ctx.images["surprise.wrinkle_amount"][..., 0][reg] > 0.05
    vert = np.abs(d[amt, 2]) / np.maximum(np.linalg.norm(d[amt], axis=1), 1e-12)
    assert np.median(vert) > 0.7, f"surprise: forehead compression not vertical (median |d_z| {np.median(vert):.2f})"
    rest_share, _, _ = _share(ctx, "rest", FOREHEAD, 0.01) if "rest.wrinkle_amount" in ctx.images else (0, 0, 0)
    assert rest_share == 0.0


def check_smile_eye_corners(ctx):
    """A broad smile (cheek squint) compresses the skin at the outer eye corners: crow's feet."""
    share, med, _ = _share(ctx, "smile", CROWS_FEET)
    print(f"    smile: eye-corner share with wrinkles {share:.2f}, median amount {med:.3f}")
    assert share > 0.5, f"smile: only {share:.0%} of the outer eye corners wrinkle (amount > 0.05)"
    # ...and the forehead, which a smile leaves alone, mostly does not
    fshare, _, _ = _share(ctx, "smile", FOREHEAD)
    assert fshare < share, f"smile: the forehead ({fshare:.0%}) wrinkles more than the eye corners ({share:.0%})"


def check_udim_bake_covers_both_tiles(ctx):
    """`ruga bake --udim auto` finds tiles 1001 and 1002 and writes one file each; each tile's coverage is the
    NumPy rasterisation of the UVs shifted into it."""
    from rugakit.io.exr import read_exr

    pattern = os.path.join(ctx.out_dir, "udim.coverage.<UDIM>.exr")
    proc = subprocess.run([os.path.join(REPO, "tools", "ruga"), "bake", FACE, "--shader", "ruga_wrinkles", "--frame", "1",
                           "--res", "96", "--udim", "auto", "-o", f"coverage={pattern}"], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr[-2000:]
    for tile in (1001, 1002):
        path = pattern.replace("<UDIM>", str(tile))
        assert os.path.exists(path), f"no file for tile {tile}: {proc.stdout} {proc.stderr}"
        cov = read_exr(path)[..., 0] > 0
        _, idx = _rest_at_pixels(96, 96, tile)
        agree = (cov == (idx >= 0)).mean()
        assert cov.mean() > 0.2 and agree > 0.99, f"tile {tile}: coverage {cov.mean():.0%}, agreement {agree:.3f}"
    assert not os.path.exists(pattern.replace("<UDIM>", "1003")) and not os.path.exists(pattern.replace("<UDIM>", "1011"))


def _tangent_gradient(w, h, g_st):
    """Height gradient on the rest surface (object space) from its (d/ds, d/dt): per pixel, the NumPy Jacobian
    J = dPref/d(s, t) of the covering rest triangle, g = J (J^T J)^-1 (h_s, h_t); and the triangle normal."""
    mesh = read_stage(FACE, 1).meshes[0]
    tri_v, tri_st = mesh.triangles()
    st = np.asarray(mesh.st, dtype=np.float64)[tri_st]
    P = mesh.rest[tri_v]
    E = np.stack([P[:, 1] - P[:, 0], P[:, 2] - P[:, 0]], axis=2)  # (T, 3, 2)
    S = np.stack([st[:, 1] - st[:, 0], st[:, 2] - st[:, 0]], axis=2)  # (T, 2, 2)
    ok = np.abs(np.linalg.det(S)) > 1e-14
    J = np.zeros_like(E)
    J[ok] = E[ok] @ np.linalg.inv(S[ok])
    idx, _ = R.rasterize_uv(st, w, h)
    valid = idx >= 0
    Jp = J[idx[valid]]
    G = np.einsum("nij,nik->njk", Jp, Jp)
    det = np.linalg.det(G)
    good = det > 1e-20
    gs = g_st[valid][:, :2]
    coef = np.zeros_like(gs)
    coef[good] = np.linalg.solve(G[good], gs[good][..., None])[..., 0]
    g = np.einsum("nij,nj->ni", Jp, coef)
    n = np.cross(Jp[:, :, 0], Jp[:, :, 1])
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-30)
    return valid, g, n, good


def _crest_alignment(ctx, name, box):
    """Pooled over the region where folds show: the dominant direction of the height's gradient (across the
    crests) against the local compression direction, in each pixel's (c, n x c) frame."""
    cov = ctx.images[f"{name}.coverage"][..., 0] > 0
    h, w = cov.shape
    rest, _ = _rest_at_pixels(w, h)
    valid, g, n, good = _tangent_gradient(w, h, ctx.images[f"{name}.height_gradient"].astype(np.float64))
    c = ctx.images[f"{name}.compression_dir"].astype(np.float64)[valid]
    amount = ctx.images[f"{name}.wrinkle_amount"][..., 0][valid]
    reg = _region(rest, box)[valid] & good & (amount > 0.05)
    c = c - (c * n).sum(1, keepdims=True) * n
    c /= np.maximum(np.linalg.norm(c, axis=1, keepdims=True), 1e-30)
    t = np.cross(n, c)
    a, b = (g * c).sum(1)[reg], (g * t).sum(1)[reg]
    ang = 0.5 * np.degrees(np.arctan2(2 * (a * b).sum(), (a * a - b * b).sum()))
    coh = np.hypot((a * a - b * b).sum(), 2 * (a * b).sum()) / (a * a + b * b).sum()
    return abs(ang), coh, int(reg.sum())


def check_folds_run_across_the_local_compression(ctx):
    """Physical mode: the folds' gradients point along the local compression direction (crests
    across it) over the surprised forehead and the smiling eye corners, where that direction turns over the
    face; the Jacobians come from the mesh in NumPy, not from the shader."""
    for name, box in (("surprise_folds", FOREHEAD), ("smile_folds", CROWS_FEET)):
        ang, coh, npx = _crest_alignment(ctx, name, box)
        print(f"    {name}: {npx} pixels, gradient {ang:.1f} deg off the local compression, coherence {coh:.2f}")
        assert npx > 200, f"{name}: only {npx} pixels with folds"
        assert ang < 10 and coh > 0.5, f"{name}: crests not across the local compression ({ang:.1f} deg, {coh:.2f})"


# ---------------------------------------------------------------------------------------------------------
# Three painted skin regions (data/ict_face/ict_face_regions.usda, tools/ruga facemask)

REGIONS = os.path.join(REPO, "data", "ict_face", "ict_face_regions.usda")
#: the region shapes as the docs state them (docs/face.md), in eye widths W, written out here independently
EYE_DX, EYE_AX, EYE_AZ = 0.3, 1.05, 0.75
CHEEK_DX, CHEEK_DZ, CHEEK_AX, CHEEK_AZ = 0.6, -1.75, 1.35, 1.15
FADE, FRONT_Y0, FRONT_FADE = 0.4, 2.0, 0.6


def _lambda(h, r):
    """The film-on-foundation wavelength 2 pi h (r/3)^(1/3) (Allen 1969; Chen & Hutchinson 2004)."""
    return 2.0 * np.pi * h * (r / 3.0) ** (1.0 / 3.0)


def _reference_masks(mesh):
    """NumPy reference of the regions from the rest geometry: boundary edges are the edges one face uses
    (np.unique counts), their connected components (SciPy) the openings; the eyes are the two openings off the
    mid-plane above the nose tip; then the ellipses of the docs."""
    import scipy.sparse as sp
    from scipy.sparse.csgraph import connected_components

    counts, idx = np.asarray(mesh.face_counts), np.asarray(mesh.face_indices)
    starts = np.cumsum(counts) - counts
    nxt = np.concatenate([np.roll(idx[s:s + c], -1) for s, c in zip(starts, counts)])
    e, k = np.unique(np.sort(np.stack([idx, nxt], 1), axis=1), axis=0, return_counts=True)
    be = e[k == 1]
    n = len(mesh.rest)
    _, lab = connected_components(sp.coo_matrix((np.ones(len(be)), (be[:, 0], be[:, 1])), shape=(n, n)), directed=False)
    rest = mesh.rest
    nose_z = rest[np.argmin(rest[:, 1]), 2]
    eyes = []
    for comp in np.unique(lab[np.unique(be)]):
        v = np.unique(be)[lab[np.unique(be)] == comp]
        c = rest[v].mean(0)
        if abs(c[0]) > 0.01 and c[2] > nose_z:
            eyes.append((c, np.ptp(rest[v, 0])))
    assert len(eyes) == 2, f"expected two eye openings, found {len(eyes)}"
    ex = np.mean([abs(c[0]) for c, _ in eyes])
    ey = np.mean([c[1] for c, _ in eyes])
    ez = np.mean([c[2] for c, _ in eyes])
    W = np.mean([w for _, w in eyes])
    ax = np.abs(rest[:, 0])

    def inside(cx, cz, a, b):
        d = np.sqrt(((ax - cx) / (a * W)) ** 2 + ((rest[:, 2] - cz) / (b * W)) ** 2)
        t = np.clip((d - 1.0) / FADE, 0, 1)
        return 1.0 - (3 * t ** 2 - 2 * t ** 3)

    t = np.clip((rest[:, 1] - ey - FRONT_Y0 * W) / (FRONT_FADE * W), 0, 1)
    front = 1.0 - (3 * t ** 2 - 2 * t ** 3)
    r1 = inside(ex + EYE_DX * W, ez, EYE_AX, EYE_AZ) * front
    r2 = inside(ex + CHEEK_DX * W, ez + CHEEK_DZ * W, CHEEK_AX, CHEEK_AZ) * front * (1.0 - r1)
    return r1, r2, W


def check_mask_tool_matches_numpy(ctx):
    """The committed masks are the NumPy reference of the regions (to the 1e-6 the layer rounds to), `ruga
    facemask` reproduces the committed layer and textures, and each texture pixel is the reference interpolated
    over its triangle (R = region, G = region2, B = 1 - R - G, to 8 bits)."""
    from PIL import Image

    mesh = read_stage(REGIONS, 1).meshes[0]
    r1, r2, W = _reference_masks(mesh)
    assert abs(W - 0.024) < 0.001, f"eye width {W:.4f} m"
    for name, ref in (("region", r1), ("region2", r2)):
        got = mesh.masks[name]
        err = np.abs(got - ref).max()
        print(f"    {name}: {np.mean(ref > 0.99):.1%} of the points at 1, max |asset - NumPy| {err:.2g}")
        assert err < 2e-6, f"{name}: the committed mask differs from the NumPy regions by {err:.3g}"
    assert (r1 > 0.99).sum() > 300 and (r2 > 0.99).sum() > 100 and (r1 + r2).max() <= 1 + 1e-9
    out = os.path.join(ctx.out_dir, "facemask")
    os.makedirs(out, exist_ok=True)
    proc = subprocess.run([os.path.join(REPO, "tools", "ruga"), "facemask", FACE, "-o", os.path.join(out, "regions.usda"),
                           "--texture", os.path.join(out, "regions.<UDIM>.png"), "--res", "256"],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr[-2000:]
    fresh = read_stage(os.path.join(out, "regions.usda"), 1).meshes[0]
    for name in ("region", "region2"):
        assert np.array_equal(fresh.masks[name], mesh.masks[name]), f"ruga facemask no longer writes the committed {name}"
    tri_v, tri_st = mesh.triangles()
    for tile in (1001, 1002):
        img = np.asarray(Image.open(os.path.join(out, f"regions.{tile}.png")), dtype=np.float64) / 255.0
        committed = np.asarray(Image.open(os.path.join(REPO, "data", "ict_face", f"ict_face_regions.{tile}.png")),
                               dtype=np.float64) / 255.0
        assert np.array_equal(img, committed), f"tile {tile}: the committed texture is not the tool's output"
        st = np.asarray(mesh.st, dtype=np.float64)[tri_st] - [(tile - 1001) % 10, 0]
        idx, near = R.rasterize_uv(st, 256, 256)
        inner = (idx >= 0) & ~near
        rows, cols = np.nonzero(inner)
        t = idx[rows, cols]
        pts = np.stack([(cols + 0.5) / 256, 1 - (rows + 0.5) / 256], 1)
        a, b, c = st[t, 0], st[t, 1], st[t, 2]
        det = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
        l1 = ((pts[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (pts[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])) / det
        l2 = ((b[:, 0] - a[:, 0]) * (pts[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (pts[:, 0] - a[:, 0])) / det
        bary = np.stack([1 - l1 - l2, l1, l2], 1)
        ref1 = (bary * r1[tri_v[t]]).sum(1)
        ref2 = (bary * r2[tri_v[t]]).sum(1)
        err = max(np.abs(img[rows, cols, 0] - ref1).max(), np.abs(img[rows, cols, 1] - ref2).max(),
                  np.abs(img[rows, cols, 2] - (1 - ref1 - ref2)).max())
        assert err < 0.6 / 255 + 1e-6, f"tile {tile}: texture differs from the interpolated regions by {err * 255:.2f}/255"
        assert (img[idx < 0] == [0, 0, 1]).all(), f"tile {tile}: pixels outside the charts are not the base (blue)"


def check_plane_region_partition(ctx):
    """Compressed plane (20 %): region2 = 1 folds at the Region 2 material's wavelength (power-spectrum peak
    across the folds within 5 % of 2 pi h (r/3)^(1/3), h = 1.2 mm, r = 60: 20.5 mm); region = region2 = 1 is
    the mean of the two single-region fields (the masks scaled by 1/(w1 + w2))."""
    from rugakit.reference.motions import SWEEP_SIDE

    h1 = ctx.images["plane_r1.height"][..., 0].astype(np.float64)
    h2 = ctx.images["plane_r2.height"][..., 0].astype(np.float64)
    h12 = ctx.images["plane_r12.height"][..., 0].astype(np.float64)
    n = h2.shape[1]
    F = (np.abs(np.fft.rfft((h2 - h2.mean()) * np.hanning(n)[None, :], n=8 * n, axis=1)) ** 2).mean(0)
    k = np.fft.rfftfreq(8 * n, d=SWEEP_SIDE / n)
    got = 1.0 / k[np.argmax(F[1:]) + 1]
    lam = _lambda(0.0012, 60.0)
    print(f"    region2 = 1: peak wavelength {got * 1e3:.2f} mm, formula {lam * 1e3:.2f} mm")
    assert abs(got / lam - 1) < 0.05, f"region2 = 1: wavelength {got * 1e3:.2f} mm, formula {lam * 1e3:.2f} mm"
    err = np.abs(h12 - 0.5 * (h1 + h2)).max() / max(np.ptp(h1), np.ptp(h2))
    assert err < 1e-4, f"region = region2 = 1 is not half of each field (max error {err:.3g} of the range)"
    a = ctx.images["plane_r12.wrinkle_amount"][..., 0]
    assert np.allclose(a, 0.5 * (ctx.images["plane_r1.wrinkle_amount"][..., 0] + ctx.images["plane_r2.wrinkle_amount"][..., 0]),
                       atol=1e-5)


def _region_pixels(ctx, name):
    """Per covered pixel of bake `name`: rest position (barycentric), the reference masks, the height, its rest
    gradient, the pixel's UV and the UV metric G = J^T J of its rest triangle (NumPy)."""
    mesh = read_stage(REGIONS, 1).meshes[0]
    r1, r2, _ = _reference_masks(mesh)
    h = ctx.images[f"{name}.height"][..., 0].astype(np.float64)
    n = h.shape[0]
    valid, g, _, good = _tangent_gradient(n, n, ctx.images[f"{name}.height_gradient"].astype(np.float64))
    tri_v, tri_st = mesh.triangles()
    st = np.asarray(mesh.st, dtype=np.float64)[tri_st]
    idx, _ = R.rasterize_uv(st, n, n)
    rows, cols = np.nonzero(valid)
    t = idx[rows, cols]
    pts = np.stack([(cols + 0.5) / n, 1 - (rows + 0.5) / n], 1)
    a, b, c = st[t, 0], st[t, 1], st[t, 2]
    lam = np.linalg.solve(np.stack([b - a, c - a], 2), (pts - a)[..., None])[..., 0]
    bary = np.stack([1 - lam.sum(1), lam[:, 0], lam[:, 1]], 1)
    P = mesh.rest[tri_v]
    E = np.stack([P[:, 1] - P[:, 0], P[:, 2] - P[:, 0]], axis=2)
    S = np.stack([st[:, 1] - st[:, 0], st[:, 2] - st[:, 0]], axis=2)
    J = np.zeros_like(E)
    ok = np.abs(np.linalg.det(S)) > 1e-14
    J[ok] = E[ok] @ np.linalg.inv(S[ok])
    G = np.einsum("nij,nik->njk", J[t], J[t])
    return {"rest": (bary[:, :, None] * mesh.rest[tri_v[t]]).sum(1), "r1": (bary * r1[tri_v[t]]).sum(1),
            "r2": (bary * r2[tri_v[t]]).sum(1), "h": h[rows, cols], "g": g, "good": good, "uv": pts, "G": G,
            "amount": ctx.images[f"{name}.wrinkle_amount"][..., 0][rows, cols], "rows": rows, "cols": cols, "n": n}


def _spectral_peak(px, sel, lam0):
    """Wavelength of the peak of the radial power spectrum of the height over the pixels `sel`: a DFT on the UV
    chart made isometric at the region's mean metric (x = L^T st, G = L L^T), the height divided by
    wrinkle_amount (the envelope), tapered to zero towards the region's edge (sin^2 of the distance to it, over
    a quarter of the largest distance: the region's irregular outline would otherwise leak pixel-scale power
    into the band), the power summed over 45 directions; the fundamental is searched in 0.5-1.6 / lambda0 (the
    crease profile puts a harmonic at 2 / lambda0)."""
    from scipy.ndimage import distance_transform_edt

    n = px["n"]
    img = np.zeros((n, n), dtype=bool)
    img[px["rows"][sel], px["cols"][sel]] = True
    dist = distance_transform_edt(img)
    ramp = 0.25 * dist.max()
    win = np.sin(0.5 * np.pi * np.clip(dist[px["rows"][sel], px["cols"][sel]] / ramp, 0, 1)) ** 2
    h = px["h"][sel] / np.maximum(px["amount"][sel], 0.05)
    s = px["uv"][sel]
    L = np.linalg.cholesky(px["G"][sel].mean(0))
    X = (s - s.mean(0)) @ L
    h = (h - np.average(h, weights=win)) * win
    fs = np.linspace(0.5, 1.6, 221) / lam0
    power = np.zeros(len(fs))
    for th in np.radians(np.arange(0, 180, 4)):
        power += np.abs(np.exp(-2j * np.pi * np.outer(fs, X @ [np.cos(th), np.sin(th)])) @ h) ** 2
    return 1.0 / fs[np.argmax(power * fs)]


#: (region, side of x) whose spectrum peak is not asserted. Empty since the cheek's kernel is the isotropic one
#: (region2_bandwidth 1, region2_crest_length 1): with the forehead's long narrow-band kernel (0.3 / 1.25, reaching
#: 110 mm at the cheek's 20 mm wavelength) the +x cheek's spectrum peaked at 11-13 mm, the per-triangle steps of
#: the turning compression direction becoming seams (tests/shaders/folds_curved, docs/folds.md).
PEAK_NOT_ASSERTED: set[tuple[str, int]] = set()


def check_region_wavelengths_at_smile(ctx):
    """With the painted masks, the smile's folds take each region's own wavelength (2 pi h (r/3)^(1/3)): on both
    cheeks (region2 = 1 by the NumPy reference: skin_cheek, 20.5 mm) and at both outer eye corners (region = 1,
    the crow's-feet box: skin_eyes, 2.56 mm). Measured two ways: the power-spectrum peak of the height (tolerance
    25 % on the cheek: it holds about three wavelengths, so the window alone makes the peak about a third of its
    frequency wide, and the spectrum there is flat from 20 to 27 mm; 12 % at the eye corner, where the UV chart's
    metric varies by 35 % around the mean the chart is made isometric at; the forehead skin the masks replace
    folds at half the cheek's wavelength and four times the eye corner's),
    and the rms frequency of the spectrum the shader sets up, from its analytic gradient, sqrt(E|grad h|^2 /
    E h^2) / 2 pi, against the kernel's own (rugakit.reference.folds.kernel_rms_wavelength: 0.995 lambda for the eyes'
    narrow band, 0.934 lambda for the cheek's bandwidth 1; tolerance 7 %, the envelope's own slope adds a
    little). Without the masks (forehead skin everywhere) the rms wavelength is 10.1 mm on the cheek. The
    kernels are the smile_regions bake's region parameters, which are the presets' (checked here)."""
    px = _region_pixels(ctx, "smile_regions")
    ax = np.abs(px["rest"][:, 0])
    z = px["rest"][:, 2]
    (x0, x1), _, (z0, z1) = CROWS_FEET
    presets = load_presets()
    bake = next(b for b in ctx.spec["bake"] if b["name"] == "smile_regions")["params"]
    kernels = {}
    for label, pre, pfx in (("cheek", "skin_cheek", "region2_"), ("eye corner", "skin_eyes", "region_")):
        w = presets[pre]["ruga_wrinkles"]
        for k in ("film_thickness", "stiffness_ratio", "bandwidth", "crest_length"):
            assert bake[pfx + k] == w[k], f"smile_regions' {pfx + k} is not {pre}'s {k}"
        kernels[label] = FR.kernel_rms_wavelength(w["bandwidth"], w["crest_length"])
    cases = (("cheek", px["r2"] > 0.99, _lambda(0.0012, 60.0), 0.25),
             ("eye corner", (px["r1"] > 0.99) & (ax >= x0) & (ax <= x1) & (z >= z0) & (z <= z1), _lambda(0.00015, 60.0),
              0.12))
    for label, region, lam0, tol in cases:
        lam_rms = kernels[label] * lam0
        for side in (1, -1):
            sel = region & (np.sign(px["rest"][:, 0]) == side) & (px["amount"] > 0.05) & px["good"]
            assert sel.sum() > 500, f"{label} {side:+d}: only {sel.sum()} folded pixels"
            peak = _spectral_peak(px, sel, lam0)
            rms = 2 * np.pi * np.sqrt((px["h"][sel] ** 2).sum() / (px["g"][sel] ** 2).sum())
            skip = (label, side) in PEAK_NOT_ASSERTED
            print(f"    smile, {label} (x {side:+d}): {sel.sum()} px, spectrum peak {peak * 1e3:.2f} mm"
                  f"{' (not asserted: PEAK_NOT_ASSERTED)' if skip else ''}, rms wavelength {rms * 1e3:.2f} mm "
                  f"(the kernel's {lam_rms * 1e3:.2f} mm), formula {lam0 * 1e3:.2f} mm")
            if not skip:
                assert abs(peak / lam0 - 1) < tol, f"{label} {side:+d}: peak {peak * 1e3:.2f} mm vs {lam0 * 1e3:.2f} mm"
            assert abs(rms / lam_rms - 1) < 0.07, \
                f"{label} {side:+d}: rms wavelength {rms * 1e3:.2f} mm vs the kernel's {lam_rms * 1e3:.2f} mm"


def check_bump_includes_the_masks_slope(ctx):
    """Painted ramps on a compressed plane (plane_masks.usda: region = smoothstep((x + 0.04) / 0.05), region2 =
    smoothstep((y + 0.01) / 0.05) at the vertices, checked here): the height is w0 h0 + w1 h1 + w2 h2 of the three
    single-material bakes with the NumPy weights (interpolated over the triangles, scaled by 1/(w1 + w2) past 1),
    and its analytic gradient (d/ds, d/dt) matches the height's central differences where the masks vary, to
    well under the masks' own term sum_k h_k grad w_k (NumPy), which is a sizeable part of the gradient there:
    without that term in the bump the check fails. Sinusoidal folds (crease 0), the vortices set aside."""
    mesh = read_stage(os.path.join(os.path.dirname(__file__), "plane_masks.usda"), 8).meshes[0]
    x, y = mesh.rest[:, 0], mesh.rest[:, 1]
    ss = lambda t: np.clip(t, 0, 1) ** 2 * (3 - 2 * np.clip(t, 0, 1))
    r1, r2 = ss((x + 0.04) / 0.05), ss((y + 0.01) / 0.05)
    assert np.abs(mesh.masks["region"] - r1).max() < 1e-5 and np.abs(mesh.masks["region2"] - r2).max() < 1e-5
    H = ctx.images["plane_masks.height"][..., 0].astype(np.float64)
    n = H.shape[0]
    tri_v, tri_st = mesh.triangles()
    st = np.asarray(mesh.st, dtype=np.float64)[tri_st]
    idx, near = R.rasterize_uv(st, n, n)
    rows, cols = np.nonzero(idx >= 0)
    t = idx[rows, cols]
    pts = np.stack([(cols + 0.5) / n, 1 - (rows + 0.5) / n], 1)
    a, b, c = st[t, 0], st[t, 1], st[t, 2]
    lam = np.linalg.solve(np.stack([b - a, c - a], 2), (pts - a)[..., None])[..., 0]
    bary = np.stack([1 - lam.sum(1), lam[:, 0], lam[:, 1]], 1)
    w = np.zeros((3, n, n))
    w1 = (bary * r1[tri_v[t]]).sum(1)
    w2 = (bary * r2[tri_v[t]]).sum(1)
    s = np.maximum(w1 + w2, 1.0)
    w[1][rows, cols], w[2][rows, cols] = w1 / s, w2 / s
    w[0] = 1 - w[1] - w[2]
    hk = [ctx.images[f"plane_m{k}.height"][..., 0].astype(np.float64) for k in range(3)]
    mix = sum(w[k] * hk[k] for k in range(3))
    err = np.abs(H - mix)[rows, cols].max() / np.ptp(H)
    print(f"    masked height vs the NumPy mix of the three fields: max error {err:.2g} of the range")
    assert err < 1e-3, f"the masked height is not w0 h0 + w1 h1 + w2 h2 (error {err:.3g} of the range)"
    # d/ds = n d/dcol, d/dt = -n d/drow (pixel centres at st = ((c + 0.5)/n, 1 - (r + 0.5)/n))
    def dst(f):
        gr, gc = np.gradient(f)
        return np.stack([gc * n, -gr * n], -1)
    fd = dst(H)
    term = sum(hk[k][..., None] * dst(w[k]) for k in range(3))
    g = ctx.images["plane_masks.height_gradient"][..., :2].astype(np.float64)
    inner = np.zeros((n, n), dtype=bool)
    inner[2:-2, 2:-2] = True
    wgrad = np.abs(dst(w[1])).sum(-1) + np.abs(dst(w[2])).sum(-1)
    sel = inner & (idx >= 0) & ~near & (wgrad > 0.25 * wgrad.max())
    # the phasor's vortices (cores far below a pixel, where the exact gradient peaks and central differences
    # cannot follow) set aside, as rugakit.reference.folds.st_gradient_agreement does: under 1 % of the pixels
    mag_g, mag_fd = np.linalg.norm(g, axis=-1), np.linalg.norm(fd, axis=-1)
    vortex = (mag_g > 6.0 * np.sqrt((mag_g[sel] ** 2).mean())) | (mag_fd > 6.0 * np.sqrt((mag_fd[sel] ** 2).mean()))
    assert (vortex & sel).sum() <= 0.01 * sel.sum(), "outlying slopes on more than 1 % of the pixels"
    sel &= ~vortex
    rms = lambda v: float(np.sqrt((v[sel] ** 2).mean()))
    e, tm, gm = rms(g - fd), rms(term), rms(fd)
    print(f"    where the masks vary ({sel.sum()} px): rms |analytic - central differences| {e:.3g}, the masks' term "
          f"{tm:.3g}, the gradient {gm:.3g}")
    assert tm > 0.05 * gm, f"the masks' term ({tm:.3g}) is too small a part of the gradient ({gm:.3g}) to test"
    assert e < 0.2 * tm, f"analytic gradient off the height's by {e:.3g} (the masks' term is {tm:.3g})"


def check_every_region_reaches_the_roughness(ctx):
    """The folds a pixel cannot resolve become slope variance whichever material they belong to: on the
    compressed plane at 8 px (folds far below the pixel), region = 1 and region2 = 1 with the same material give
    the same, non-zero slope covariance (region2's was once left out of the bump-to-roughness)."""
    same = {"region_film_thickness": 0.0006, "region_stiffness_ratio": 60, "region2_film_thickness": 0.0006,
            "region2_stiffness_ratio": 60, "region_bandwidth": 0.3, "region2_bandwidth": 0.3,
            "region_crest_length": 1.25, "region2_crest_length": 1.25}
    for name, mask in (("far_r1", {"region": 1}), ("far_r2", {"region2": 1})):
        ctx.bake(name, "compress_sweep", ["slope_covariance", "roughness"], res=[8, 8], frame=8,
                 params=dict(same, **mask), args=["--preset", "skin_elbow"])
    c1, c2 = ctx.images["far_r1.slope_covariance"], ctx.images["far_r2.slope_covariance"]
    assert c1[..., 0].max() > 0, "no unresolved slope variance at 8 px: the check cannot tell"
    assert np.array_equal(c1, c2), f"region2's folds reach the roughness differently (max {np.abs(c1 - c2).max():.3g})"
    assert np.array_equal(ctx.images["far_r1.roughness"], ctx.images["far_r2.roughness"])
