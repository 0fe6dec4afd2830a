# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""The proofs for the dynamic wrinkles, as numbers.

The plane is 0.1 m in rest length over st in [0, 1], so a bake of W pixels has rest-space pixel size 0.1/W and
the default omega = 250 cycles/m gives 25 cycles across it.
"""

from __future__ import annotations

import os

import numpy as np

RHO = 0.0003
OMEGA = 250.0
PLANE = 0.1


def _physical_rho() -> float:
    """Physical mode's rho: the Gaussian fold field's rms at full_compression (eps_c 0.25, shortening 0.2) for
    the skin_elbow preset, from rugakit.reference.folds (SciPy), not from the shader."""
    from rugakit.reference import folds as R
    from rugakit.contract.presets import load_presets

    p = load_presets()["skin_elbow"]["ruga_wrinkles"]
    e = p["full_compression"] / (1.0 + p["full_compression"])
    return float(R.gaussian_fold_rms(e, p["film_thickness"], p["stiffness_ratio"])[0])


#: the proofs that run in both modes: bake-name prefix -> the height scale their bounds are stated in
#: (artist: the skin preset in the artist model, rho; physical: the skin_elbow preset, rms height at
#: full_compression)
MODES = {"": RHO, "phys_": _physical_rho()}


def _h(ctx, name):
    return ctx.images[f"{name}.height"][..., 0].astype(np.float64)


def _structure_direction(h, px_x, px_y):
    """Dominant gradient direction (unit 2-vector, rest-space axes x right, y up) of an image, or of a list of
    images (realisations of the same field: their structure tensors pooled), by the structure tensor; pixel
    sizes px_x, px_y in rest units."""
    J = np.zeros((2, 2))
    for img in (h if isinstance(h, list) else [h]):
        gy, gx = np.gradient(img, px_y, px_x)  # rows go down: y up is -row
        gy = -gy
        J += np.array([[np.mean(gx * gx), np.mean(gx * gy)], [np.mean(gx * gy), np.mean(gy * gy)]])
    w, v = np.linalg.eigh(J)
    coherence = (w[1] - w[0]) / (w[1] + w[0])
    return v[:, 1], coherence


def _radial_spectrum(h, length):
    """Radially averaged power spectrum of a square image spanning `length` rest units; (freqs, power)."""
    n = h.shape[0]
    F = np.abs(np.fft.fftshift(np.fft.fft2((h - h.mean()) * np.outer(np.hanning(n), np.hanning(n))))) ** 2
    k = np.fft.fftshift(np.fft.fftfreq(n, d=length / n))
    kx, ky = np.meshgrid(k, k)
    kr = np.hypot(kx, ky)
    dk = 1.0 / length
    bins = np.arange(0, kr.max(), dk)
    idx = np.digitize(kr.ravel(), bins)
    p = np.bincount(idx, F.ravel(), minlength=len(bins) + 1)[1:len(bins)]
    c = np.bincount(idx, minlength=len(bins) + 1)[1:len(bins)]
    return (bins[:-1] + 0.5 * dk), p / np.maximum(c, 1)


def check_no_wrinkles_without_compression(ctx):
    for name in ("stretch", "rigid"):
        h = _h(ctx, name)
        assert np.abs(h).max() < 1e-9, f"{name}: |height| = {np.abs(h).max():.3g} without compression"
        assert np.abs(ctx.images[f"{name}.wrinkle_amount"]).max() == 0


def check_amplitude_is_rho_and_linear(ctx):
    h = _h(ctx, "compress")
    amount = ctx.images["compress.wrinkle_amount"][..., 0]
    # full strain response at eps_c = 0.43; the filter keeps > 98% at 10 px per wavelength
    assert amount.min() > 0.98 and amount.max() <= 1.0, "full response expected at eps_c = 0.43"
    std = h.std()
    assert abs(std / RHO - 1) < 0.15, f"height std {std:.3g} should be rho = {RHO} (unit-variance noise)"
    h2 = _h(ctx, "compress_rho2")
    assert np.abs(h2 - 2 * h).max() < 1e-6 * RHO + 1e-4 * np.abs(h).max(), "height is not linear in rho"


def check_crests_run_across_compression(ctx):
    for m in MODES:
        # uniaxial compression along x: the height's gradient (across the crests) points along x
        d, coh = _structure_direction(_h(ctx, m + "compress"), PLANE / 256, PLANE / 256)
        ang = np.degrees(np.arccos(min(1.0, abs(d[0]))))
        print(f"  {m or 'artist_'}compress: gradient {ang:.2f} deg off x, coherence {coh:.3f}")
        assert ang < 5, f"{m}compress: dominant gradient {ang:.2f} deg off the compression direction (x)"
        assert coh > 0.5, f"{m}compress: pattern not anisotropic (coherence {coh:.2f})"
        # pure shear: compression at 135 degrees
        d, _ = _structure_direction(_h(ctx, m + "shear"), PLANE / 256, PLANE / 256)
        c = ctx.images[f"{m}shear.compression_dir"].reshape(-1, 3).mean(0)[:2]
        ang = np.degrees(np.arccos(min(1.0, abs(d @ c / np.linalg.norm(c)))))
        assert ang < 5, f"{m}shear: gradient {ang:.2f} deg off the compression direction"
        d, _ = _structure_direction(_h(ctx, m + "uv2d"), PLANE / 256, PLANE / 256)
        assert np.degrees(np.arccos(min(1.0, abs(d[0])))) < 5, f"{m}uv2d: 2D (uv) variant misoriented"


def check_follows_the_bend(ctx):
    # elbow: compressed on the inside of the bend (s near 0 and 1, theta = 0); compression is axial, i.e.
    # along t. Rest pixel sizes: s spans the circumference 2 pi R, t the length L.
    # Three seeds pooled: one realisation's direction estimate scatters by several degrees (coherence ~0.1
    # over this strip; seeds 0-3 alone gave 0.9-5.0 deg), the pooled one by about a degree.
    for m, rho in MODES.items():
        comp = ctx.images[f"{m}elbow25.compression"][..., 0]
        h = _h(ctx, m + "elbow25")
        W = h.shape[1]
        inside = np.r_[0:W // 8, W - W // 8:W]
        strips = [_h(ctx, m + n)[:, inside] for n in ("elbow25", "elbow25_seed1", "elbow25_seed2")]
        d, coh = _structure_direction(strips, 2 * np.pi * 0.04 / W, 0.4 / h.shape[0])
        ang = np.degrees(np.arccos(min(1.0, abs(d[1]))))
        print(f"  {m or 'artist_'}elbow25: gradient {ang:.2f} deg off the axial compression")
        assert ang < 5, f"{m}elbow: gradient {ang:.2f} deg off the axial compression"
        outside = slice(3 * W // 8, 5 * W // 8)  # stretched side
        assert np.abs(h[:, outside]).max() < 1e-9, f"{m}elbow: wrinkles on the stretched side of the bend"
        assert comp[:, inside].mean() > 0.1 and np.abs(h[:, inside]).std() > 0.3 * rho


def check_frequency(ctx):
    for names, omega in ((("compress", "compress_seed1", "compress_seed2"), OMEGA), (("compress_omega400",), 400.0)):
        k, p = None, 0
        for n in names:
            k, pi = _radial_spectrum(_h(ctx, n), PLANE)
            p = p + pi
        # smooth over 3 bins and take the peak
        ps = np.convolve(p, np.ones(3) / 3, mode="same")
        peak = k[np.argmax(ps)]
        print(f"  spectrum peak {peak:.1f} cycles/m for omega {omega:g}")
        assert abs(peak / omega - 1) < 0.10, f"spectrum peaks at {peak:.1f}, omega asks for {omega:g}"


def check_glued_to_rest_pose_under_rigid_motion(ctx):
    from pxr import Gf, Usd, UsdGeom

    scenes = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(ctx.dir))), "scenes")
    stage = Usd.Stage.Open(os.path.join(scenes, "plane_uniaxial_compress.usda"))
    mesh = UsdGeom.Mesh(stage.GetPrimAtPath("/World/Plane"))
    pts = np.array(mesh.GetPointsAttr().Get(), dtype=np.float64)
    R = np.array(Gf.Matrix3d(Gf.Rotation(Gf.Vec3d(0.3, -1, 2), 71.0)).GetTranspose())  # column-vector matrix
    moved = pts @ R.T + [1.5, -0.7, 0.25]
    mesh.GetPointsAttr().Set([Gf.Vec3f(*p) for p in moved])
    path = os.path.join(ctx.out_dir, "compress_moved.usda")
    stage.GetRootLayer().Export(path)
    for m, rho in MODES.items():
        preset, model = ("skin_elbow", "physical") if m else ("skin", "artist")  # as the compress bakes
        ctx.bake(m + "moved", path, ["height"], res=[256, 256],
                 args=["--preset", preset, "--param", f"response_model={model}"])
        diff = np.abs(_h(ctx, m + "moved") - _h(ctx, m + "compress"))
        d, d99 = diff.max(), np.percentile(diff, 99)
        print(f"  {m or 'artist_'}moved: max difference {d:.3g} ({d / rho:.2g} rho), 99th percentile "
              f"{d99 / rho:.2g} rho")
        # the moved mesh's strain carries float rounding (positions 1.5 m from the origin: ~1e-4 of the strain);
        # physical mode's amplitude grows as sqrt(eps - eps_cr) and its crease with eps, so it passes that rounding
        # on a few times more than the artist's linear ramp; the phasor's phase turns the direction's rounding
        # into 1 / |G| times as much near its vortices (the maximum), far below a moved pattern's ~rho everywhere
        bound99 = (2e-3 if m else 1e-3) * rho
        assert d < 2e-2 * rho and d99 < bound99, \
            f"{m}: pattern moved with the mesh: max difference {d:.3g}, 99th percentile {d99:.3g} (rho {rho:.3g})"


def _smoothness(h12, h13, h14, physical, rho):
    """(step, bound on the step, 2nd difference, the pixels it is taken over) of three consecutive frames.

    Artist: the response is a linear ramp from the threshold, so the 2nd difference is bounded everywhere and the
    step by rho. Physical: the amplitude grows as sqrt(eps - eps_cr) from the critical strain (a bifurcation), so
    where a pixel crosses it between the frames the 2nd difference equals the step (0 -> growing); there the bound
    is that no frame changes by more than a quarter of the folds' height, and the 2nd difference is bounded where
    the folds already stood at the first frame."""
    d1, d2 = h13 - h12, h14 - h13
    step = max(np.abs(d1).max(), np.abs(d2).max())
    if not physical:
        return step, 0.5 * rho, np.abs(d2 - d1).max(), step
    folded = np.abs(h12) > 0.05 * rho
    assert folded.sum() > 100, "no folds at the first frame"
    step_f = max(np.abs(d1[folded]).max(), np.abs(d2[folded]).max())
    return step, 0.25 * np.abs(h14).max(), np.abs(d2 - d1)[folded].max(), step_f


def check_smooth_in_time(ctx):
    for m, rho in MODES.items():
        h1, h12, h13, h14 = (_h(ctx, m + n) for n in ("elbow1", "elbow12", "elbow13", "elbow14"))
        assert np.abs(h1).max() < 1e-9, f"{m}: wrinkles at the rest frame"
        step, bound, curvature, ref_step = _smoothness(h12, h13, h14, bool(m), rho)
        mask = np.abs(h14) > 0.2 * rho
        r = np.corrcoef(h13[mask], h14[mask])[0, 1]
        print(f"  {m or 'artist_'}elbow12-14: step {step / rho:.3f} rho (bound {bound / rho:.3f}), 2nd difference "
              f"{curvature / ref_step:.3f} of the step, frame correlation {r:.3f} over {mask.sum()} px")
        assert step > 0, f"{m}: no wrinkles growing over frames 12-14"
        assert step < bound, f"{m}: height jumps {step:.3g} between frames (bound {bound:.3g})"
        assert curvature < 0.5 * ref_step, \
            f"{m}: frame-to-frame change is not smooth (2nd difference {curvature:.3g} vs {ref_step:.3g})"
        # the crests stay where they are: the frames are strongly correlated where wrinkles exist
        assert mask.sum() > 100 and r > 0.95, f"{m}: frames 13 and 14 correlate by {r:.3f}"


def check_subdivision_removes_faceting(ctx):
    def jump(c):
        return np.percentile(np.concatenate([np.abs(np.diff(c, axis=1)).ravel(), np.abs(np.diff(c, axis=0)).ravel()]), 99)

    # the strain that drives both response models (physical bakes included: the same analysis, any response)
    for m in MODES:
        smooth = jump(ctx.images[f"{m}elbow25.compression"][..., 0])
        cage = jump(ctx.images[f"{m}cage25.compression"][..., 0])
        print(f"  {m or 'artist_'}: 99th-percentile neighbour jump of eps_c: subdivided {smooth:.4f}, cage {cage:.4f}")
        # bound: Catmull-Clark (2 levels) brings the per-pixel strain jumps to under 1/3 of the cage's
        assert smooth < cage / 3, f"{m}: subdivision does not remove the faceting ({smooth:.4f} vs cage {cage:.4f})"
        assert cage > 0.01, "the cage should show faceting"


def check_filtering_fades_instead_of_aliasing(ctx):
    """The plane holds 25 wavelengths; bakes of 24, 12 and 6 pixels put 1, 2 and 4 wavelengths in a pixel.

    Cycles' bake differentials span half a pixel (Blender passes 0.5/area barycentric derivatives), so the
    footprint of a 6-pixel bake covers about two wavelengths: far beyond what it can resolve.
    """
    for m, rho in MODES.items():
        u = _h(ctx, m + "alias_unfiltered")
        stds = [_h(ctx, m + n).std() for n in ("alias_24", "alias_12", "alias_filtered")]
        print(f"  {m or 'artist_'}: std at 24/12/6 px: {', '.join(f'{s / rho:.3g}' for s in stds)} rho; "
              f"unfiltered at 6 px {u.std() / rho:.3g} rho")
        assert u.std() > 0.5 * rho, f"{m}: the unfiltered noise should alias at full amplitude"
        assert stds[0] > stds[1] > stds[2], f"{m}: variance does not fall as the footprint grows"
        assert stds[2] < 0.02 * rho, f"{m}: filtered height keeps {stds[2] / rho:.3f} rho at 4 wavelengths per pixel"


def check_render_at_distance_matches_supersampled_reference(ctx):
    """A 1-sample render, filtered, against a 256-sample render of the unfiltered noise (the pixel mean)."""
    for m in MODES:
        a = ["--preset", "skin_elbow" if m else "skin"]
        for res in (48, 24):
            sc = "plane_uniaxial_compress"
            ref = ctx.render(f"{m}ref{res}", sc, "height", [res, res], 256, {"filter_width": 0}, args=a)[..., 0]
            filt = ctx.render(f"{m}filt{res}", sc, "height", [res, res], 1, args=a)[..., 0]
            unf = ctx.render(f"{m}unf{res}", sc, "height", [res, res], 1, {"filter_width": 0}, args=a)[..., 0]
            cov = ref != 0  # pixels the plane covers
            rmse = lambda x: float(np.sqrt(np.mean((x[cov] - ref[cov]) ** 2)))  # noqa: E731
            ratio = rmse(filt) / rmse(unf)
            print(f"  {m or 'artist_'}{res}x{res} render: RMSE to 256-spp reference filtered {rmse(filt):.3g}, "
                  f"unfiltered {rmse(unf):.3g} (ratio {ratio:.2f})")
            assert ratio < 0.5, f"{m}: filtered 1-spp render is not clearly closer to the reference (ratio {ratio:.2f})"


def check_bump_normal(ctx):
    n = ctx.images["compress.bump_normal"].reshape(-1, 3).astype(np.float64)
    assert np.abs(np.linalg.norm(n, axis=1) - 1).max() < 1e-4
    # the slope: tilt ~ |grad h|; compare with finite differences of the baked height (rest = deformed in y,
    # compressed 0.7 in x: the deformed pixel size along x is 0.7 * 0.1/256)
    h = _h(ctx, "compress")
    gy, gx = np.gradient(h, PLANE / 256, 0.7 * PLANE / 256)
    fd = np.hypot(gx, gy).reshape(-1)
    tilt = np.hypot(n[:, 0], n[:, 1]) / np.abs(n[:, 2])
    inner = (slice(2, -2), slice(2, -2))
    mask = np.zeros(h.shape, bool)
    mask[inner] = True
    r = np.corrcoef(tilt[mask.ravel()], fd[mask.ravel()])[0, 1]
    assert r > 0.97, f"bump normal tilt does not follow the height's slope (r = {r:.3f})"
    ratio = np.median(tilt[mask.ravel()]) / np.median(fd[mask.ravel()])
    assert abs(ratio - 1) < 0.1, f"bump normal slope off by {ratio:.3f}"


def check_micro_movement(ctx):
    """Off by default (time changes nothing); when on, small and smooth in time."""
    h = _h(ctx, "compress")
    assert np.array_equal(_h(ctx, "time_off"), h), "frame_time moves the folds with micro_movement = 0"
    m0, m1, m2 = (_h(ctx, n) for n in ("micro0", "micro1", "micro2"))
    d01, d12 = np.abs(m1 - m0), np.abs(m2 - m1)
    assert d01.max() > 1e-3 * RHO, "micro-movement does nothing"
    # a tenth of a wavelength of drift: the pattern stays the same pattern
    assert np.corrcoef(m0.ravel(), h.ravel())[0, 1] > 0.8 and np.corrcoef(m0.ravel(), m2.ravel())[0, 1] > 0.8
    assert d01.mean() < 0.5 * RHO and d12.mean() < 0.5 * RHO


def check_base_height_adds(ctx):
    h, b = _h(ctx, "compress"), _h(ctx, "base")
    assert np.abs(b - (h + 0.001)).max() < 1e-7, "base_height is not added to the height"
    disp = ctx.images["base.displacement"].reshape(-1, 3)
    # the plane's deformed normal is +-Z: displacement = height along it
    np.testing.assert_allclose(np.abs(disp[:, 2]), np.abs(b.reshape(-1)), atol=1e-8)
    assert np.abs(disp[:, :2]).max() < 1e-8
