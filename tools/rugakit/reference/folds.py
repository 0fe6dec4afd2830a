# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""NumPy/SciPy references for the fold mechanics and morphology (include/ruga/response/film.h,
include/ruga/noise/folds.h, the elongated kernel of include/ruga/noise/gabor.h), written from the formulas,
not from the shader code: exact elliptic integrals where the shader uses Ramanujan's approximation and
bisection, Gauss-Hermite quadrature where the header quotes constants, direct 2D integrals of the kernel.
"""

from __future__ import annotations

import numpy as np


def wavelength(h: float, r: float) -> float:
    """Stiff film on a compliant foundation (Chen & Hutchinson 2004, Eq. 3): 2 pi h (r/3)^(1/3)."""
    return 2.0 * np.pi * h * (r / 3.0) ** (1.0 / 3.0)


def critical_strain(r: float) -> float:
    """(1/4) (3/r)^(2/3) (Chen & Hutchinson 2004, Eq. 2)."""
    return 0.25 * (3.0 / r) ** (2.0 / 3.0)


def sqrt_law_amplitude(eps, h: float, r: float):
    """Classical post-buckling amplitude h sqrt(eps/eps_cr - 1) (Chen & Hutchinson 2004, Eq. 6), 0 below."""
    e = np.asarray(eps, dtype=np.float64)
    return h * np.sqrt(np.maximum(e / critical_strain(r) - 1.0, 0.0))


def _solve_amplitudes(eps, h: float, r: float, mean_arc_minus_one, lo: float) -> np.ndarray:
    """For each eps: 0 at or below eps_cr, else kappa (1 - eps_cr) lambda / (2 pi) with kappa the root in
    [lo, 4] of mean_arc_minus_one(c, kappa) = 0, c = (1 - eps) / (1 - eps_cr) (brentq)."""
    from scipy.optimize import brentq  # an evaluation dependency (requirements/eval.txt)

    lam, ecr = wavelength(h, r), critical_strain(r)
    out = []
    for e in np.atleast_1d(np.asarray(eps, dtype=np.float64)):
        if e <= ecr:
            out.append(0.0)
            continue
        c = (1.0 - e) / (1.0 - ecr)
        k = brentq(lambda kk: mean_arc_minus_one(c, kk), lo, 4.0)
        out.append(k * (1.0 - ecr) * lam / (2.0 * np.pi))
    return np.array(out)


def inextensible_amplitude(eps, h: float, r: float):
    """Amplitude A of the sinusoid whose arc over a rest wavelength is (1 - eps_cr) of it while it spans
    (1 - eps) of it: mean_theta sqrt(c^2 + kappa^2 sin^2) = 1, solved with SciPy's complete elliptic
    integral E(m) (mean = (2/pi) sqrt(c^2 + kappa^2) E(kappa^2/(c^2 + kappa^2))) and brentq."""
    from scipy.special import ellipe  # an evaluation dependency (requirements/eval.txt)

    def F(c, k):
        a2 = c * c + k * k
        return 2.0 / np.pi * np.sqrt(a2) * ellipe(k * k / a2) - 1.0

    return _solve_amplitudes(eps, h, r, F, 0.0)


def _gauss_hermite(n: int = 200):
    from numpy.polynomial.hermite_e import hermegauss  # NumPy's submodule, loaded where it is used

    x, w = hermegauss(n)
    return x, w / w.sum()


def profile_constants() -> tuple[float, float]:
    """C1 = E[sqrt(1 + n^2)] and 2 - C1^2 for n ~ N(0, 1)."""
    x, w = _gauss_hermite()
    c1 = float((w * np.sqrt(1 + x * x)).sum())
    return c1, 2.0 - c1 * c1


def profile(n, s: float):
    """y(n) = (n - s (sqrt(1 + n^2) - C1)) / sqrt(1 + s^2 (2 - C1^2)) and dy/dn."""
    c1, v2 = profile_constants()
    n = np.asarray(n, dtype=np.float64)
    S = np.sqrt(1 + v2 * s * s)
    q = np.sqrt(1 + n * n)
    return (n - s * (q - c1)) / S, (1 - s * n / q) / S


def profile_moments(s: float) -> tuple[float, float, float]:
    """Mean, variance and skewness of y(n) for Gaussian n."""
    x, w = _gauss_hermite()
    y, _ = profile(x, s)
    m = float((w * y).sum())
    v = float((w * (y - m) ** 2).sum())
    return m, v, float((w * (y - m) ** 3).sum() / v ** 1.5)


def _windowed_kernel(bandwidth: float, L: float, f: float, n: int):
    """The shader's windowed, elongated 2D Gabor kernel (include/ruga/noise/gabor.h) sampled on an n x n grid
    over its support: (grid spacing across the crests, radius r, g(tau): the kernel shifted by tau along them;
    the grid spacing along them is L times the first)."""
    t = 2.0 ** bandwidth
    a = f * (t - 1) / (t + 1) * np.sqrt(np.pi / np.log(2))
    r = np.sqrt(-np.log(0.05) / np.pi) / a
    x = np.linspace(-r, r, n)
    X, T = np.meshgrid(x, x * L)

    def g(tau: float = 0.0) -> np.ndarray:
        Q = X ** 2 + (T + tau) ** 2 / L ** 2
        return np.exp(-np.pi * a * a * Q) * np.clip(1 - Q / r ** 2, 0, None) ** 2 * np.cos(2 * np.pi * f * X)

    return x[1] - x[0], r, g


def kernel_crest_half(bandwidth: float, L: float, f: float = 1.0, n: int = 601) -> float:
    """Lag along the crests (perpendicular to the frequency direction) at which the autocorrelation of the
    windowed, elongated 2D Gabor kernel falls to one half, by direct 2D integration (domain units)."""
    _, r, g = _windowed_kernel(bandwidth, L, f, n)
    g0 = g()
    norm = (g0 * g0).sum()
    lo, hi = 0.0, 2.0 * r * L
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if (g0 * g(mid)).sum() / norm > 0.5:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def kernel_rms_wavelength(bandwidth: float, L: float, n: int = 801) -> float:
    """rms wavelength of a fold field over its carrier wavelength, 2 pi sqrt(E h^2 / E |grad h|^2) f: a sparse
    convolution's power spectrum is its kernel's, so this is the windowed, elongated 2D Gabor kernel's
    2 pi sqrt(Int g^2 / Int |grad g|^2) at f = 1, by direct integration (np.gradient on a fine grid). 1 for a
    narrow band; a broad band (bandwidth 1: envelope spread a = 0.71 f) spreads power to higher |k|."""
    dx, _, g = _windowed_kernel(bandwidth, L, 1.0, n)
    g0 = g()
    gt, gx = np.gradient(g0, dx * L, dx)
    return float(2 * np.pi * np.sqrt((g0 * g0).sum() / (gx * gx + gt * gt).sum()))


def gaussian_fold_rms(eps, h: float, r: float):
    """rms height of a Gaussian fold field (rest wavelength lambda) whose mean arc over the rest length is the
    film's (1 - eps_cr) while spanning (1 - eps): E sqrt(c^2 + kappa^2 Z^2) = 1 by SciPy's quad and brentq,
    rms = kappa (1 - eps_cr) lambda / (2 pi)."""
    from scipy.integrate import quad  # an evaluation dependency (requirements/eval.txt)

    def F(c, k):
        f = lambda z: np.sqrt(c * c + k * k * z * z) * np.exp(-0.5 * z * z)  # noqa: E731
        return 2.0 * quad(f, 0, np.inf)[0] / np.sqrt(2 * np.pi) - 1.0

    return _solve_amplitudes(eps, h, r, F, 1e-9)


def _gh_newton_step(c: float, k: float, x: np.ndarray, w: np.ndarray) -> float:
    q = np.sqrt(c * c + k * k * x * x)
    return max(k - ((w * q).sum() - 1.0) / (w * k * x * x / q).sum(), 1e-9)


def _gh_root(c: float, x: np.ndarray, w: np.ndarray) -> float:
    k = np.sqrt(max(2 * c * (1 - c), 1e-12))
    for _ in range(30):
        k = _gh_newton_step(c, k, x, w)
    return k


def fold_rms_start_fit(deg: int = 5, nodes: int = 12) -> np.ndarray:
    """Coefficients (highest power first) of the least-squares polynomial P with k(c) ~ sqrt(1 - c^2) P(c), k the
    root of the `nodes`-point Gauss-Hermite arc E sqrt(c^2 + k^2 Z^2) = 1, at 500 points of c in [0.001, 0.999]:
    the start of film.h's one Newton step."""
    x, w = _gauss_hermite(nodes)
    cs = np.linspace(0.001, 0.999, 500)
    g = np.array([_gh_root(c, x, w) for c in cs]) / np.sqrt(1 - cs * cs)
    return np.polyfit(cs, g, deg)


def fold_rms_newton_error(eps, eps_cr: float, steps: int = 1, start: np.ndarray | None = None,
                          nodes: int = 12) -> np.ndarray:
    """Relative error, per shortening eps, of `steps` Newton steps on the `nodes`-point Gauss-Hermite arc from
    the start sqrt(1 - c^2) P(c) (P: `start`'s coefficients, default fold_rms_start_fit()) or, with start = [],
    from the first-order k = sqrt(2 c (1 - c)), against the converged root of the same quadrature."""
    x, w = _gauss_hermite(nodes)
    coeffs = fold_rms_start_fit(nodes=nodes) if start is None else np.asarray(start, dtype=np.float64)
    out = []
    for e in np.atleast_1d(np.asarray(eps, dtype=np.float64)):
        c = (1.0 - e) / (1.0 - eps_cr)
        k = np.sqrt(1 - c * c) * np.polyval(coeffs, c) if len(coeffs) else np.sqrt(2 * c * (1 - c))
        for _ in range(steps):
            k = _gh_newton_step(c, k, x, w)
        out.append(abs(k / _gh_root(c, x, w) - 1.0))
    return np.array(out)


def gauss_hermite_fold_rms(eps, h: float, r: float, nodes: int = 12) -> np.ndarray:
    """gaussian_fold_rms with the arc integral replaced by the `nodes`-point Gauss-Hermite rule the shader uses,
    solved to convergence (30 Newton steps): what film.h's start + one step should reproduce to float
    rounding."""
    x, w = _gauss_hermite(nodes)
    lam, ecr = wavelength(h, r), critical_strain(r)
    out = []
    for e in np.atleast_1d(np.asarray(eps, dtype=np.float64)):
        if not ecr < e < 1.0:
            out.append(0.0)
            continue
        out.append(_gh_root((1.0 - e) / (1.0 - ecr), x, w) * (1.0 - ecr) * lam / (2.0 * np.pi))
    return np.array(out)


def jiang_wavelength(h: float, r: float, eps_pre):
    """Finite-strain wavelength on the released substrate (Jiang et al. 2007, PNAS 104, 15607, Eq. 3):
    lambda0 / ((1 + eps_pre) (1 + xi)^(1/3)), xi = 5 eps_pre (1 + eps_pre) / 32, lambda0 = wavelength(h, r)."""
    e = np.asarray(eps_pre, dtype=np.float64)
    xi = 5.0 * e * (1.0 + e) / 32.0
    return wavelength(h, r) / ((1.0 + e) * (1.0 + xi) ** (1.0 / 3.0))


def jiang_rest_wavelength(h: float, r: float, eps_c):
    """jiang_wavelength carried back to the rest pose (the bonding state): the released substrate is the deformed
    pose, shortened by sigma2 = 1 / (1 + eps_pre), so eps_pre = eps_c and lambda_rest = lambda_def (1 + eps_c)."""
    e = np.maximum(np.asarray(eps_c, dtype=np.float64), 0.0)
    return jiang_wavelength(h, r, e) * (1.0 + e)


def vortex_keep(a: np.ndarray, b: np.ndarray, share: float, what: str) -> np.ndarray:
    """The pixels to compare an analytic slope `a` with its central differences `b` on: all but those where either
    exceeds 6 times its standard deviation, a phasor field's vortex cores (phasor.h), far below a pixel, where the
    exact gradient peaks and central differences over two pixels cannot follow. AssertionError when more than
    `share` of the pixels are set aside (a gradient that is wrong and large everywhere cannot hide there)."""
    keep = (np.abs(a) <= 6.0 * a.std()) & (np.abs(b) <= 6.0 * b.std())
    assert 1.0 - keep.mean() <= share, f"{what}: {1.0 - keep.mean():.2%} of pixels have outlying slopes"
    return keep


def st_gradient_agreement(h: np.ndarray, g: np.ndarray, vortex_share: float = 0.0) -> list[tuple[str, float, float]]:
    """A baked height (H, W) over st in [0, 1]^2 (row 0 at t near 1) against its baked analytic gradient
    (H, W, >= 2: d/ds, d/dt): for each axis (name, correlation with central differences, 99th-percentile error as
    a share of the central differences' range).

    vortex_share > 0 sets aside, from the correlation only, a phasor field's vortex cores (vortex_keep, at most
    that share of the pixels); the 99th-percentile error is over all pixels."""
    n = h.shape[0]
    dhds = (h[:, 2:] - h[:, :-2]) * (n / 2.0)
    dhdt = -(h[2:, :] - h[:-2, :]) * (n / 2.0)  # rows go down, t goes up
    out = []
    for name, a, b in (("d/ds", g[:, 1:-1, 0], dhds), ("d/dt", g[1:-1, :, 1], dhdt)):
        keep = vortex_keep(a, b, vortex_share, name) if vortex_share > 0.0 else np.ones(a.shape, dtype=bool)
        r = float(np.corrcoef(a[keep], b[keep])[0, 1])
        out.append((name, r, float(np.percentile(np.abs(a - b), 99) / np.abs(b).max())))
    return out


def assert_st_gradient(h: np.ndarray, g: np.ndarray, min_r: float = 0.995, max_err: float = 0.05,
                       vortex_share: float = 0.0) -> None:
    """The checks' form of :func:`st_gradient_agreement`: print both axes, fail (AssertionError) below min_r or
    above max_err."""
    for axis, r, err in st_gradient_agreement(h, g, vortex_share):
        print(f"    {axis}: correlation with central differences {r:.5f}, 99th percentile error {err:.3g} of range")
        assert r > min_r and err < max_err, f"{axis}: analytic gradient off the height's ({r:.5f}, {err:.3g})"


def assert_filter_fades(filtered: np.ndarray, unfiltered: np.ndarray, eps: float, h: float, r: float) -> None:
    """The footprint filter fades folds the pixel cannot resolve: the unfiltered bake carries folds (std above 0.3
    of the square-root law's rms at shortening eps) and the filtered one keeps under 5 % of its std."""
    u, f = unfiltered.std(), filtered.std()
    assert u > 0.3 * sqrt_law_amplitude(eps, h, r) / np.sqrt(2), "unfiltered folds missing"
    assert f < 0.05 * u, f"filtered std {f:.3g} vs unfiltered {u:.3g}"


def facet_seams(h: np.ndarray, face_index: np.ndarray) -> float:
    """Height jumps where the baked UV image crosses an edge between mesh triangles, as a share of the height's
    rms: the mean |5-point Laplacian| of the pixels with a 4-neighbour in another triangle, less that of the pixels
    whose 5 x 5 neighbourhood lies in one triangle, over the height's standard deviation. A jump J across an edge
    adds about |J| to the stencil of the pixels beside it, so this is roughly the mean jump over the rms; smooth
    folds give ~0 (the strain, hence the fold direction, is constant per triangle: any change of direction
    between triangles shows here). face_index: (H, W) triangle of each pixel (-1 outside), as
    rugakit.reference.strain.rasterize_uv returns it for the triangulation the renderer used."""
    from scipy.ndimage import minimum_filter, maximum_filter  # an evaluation dependency (requirements/eval.txt)

    lap = np.zeros_like(h)
    lap[1:-1, 1:-1] = np.abs(h[1:-1, 2:] + h[1:-1, :-2] + h[2:, 1:-1] + h[:-2, 1:-1] - 4.0 * h[1:-1, 1:-1])
    f = face_index
    inner = np.zeros(f.shape, dtype=bool)
    inner[1:-1, 1:-1] = True

    def spread(footprint: np.ndarray) -> tuple[np.ndarray, np.ndarray]:  # min and max face over a footprint
        return minimum_filter(f, footprint=footprint), maximum_filter(f, footprint=footprint)

    lo, hi = spread(np.array([[0, 1, 0], [1, 1, 1], [0, 1, 0]], dtype=bool))  # the Laplacian's stencil
    on = (lo != hi) & (lo >= 0) & inner  # beside an edge, every stencil pixel inside the mesh
    lo, hi = spread(np.ones((5, 5), dtype=bool))
    same = (lo == hi) & (lo >= 0) & inner
    return float((lap[on].mean() - lap[same].mean()) / h[f >= 0].std())


def ring_resample(h: np.ndarray, side: float, centre: tuple[float, float], rho0: float, rho1: float,
                  phi1: float = 0.3, nr: int = 720, nphi: int = 600) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A square bake h of a plane `side` across (centred on the origin, row 0 at the top) resampled on rings about
    `centre` (x, y): rows at polar angles in [-phi1, phi1] (from +y), columns at radii in [rho0, rho1] (bilinear).
    Returns (samples (nphi, nr), radii, angles)."""
    from scipy.ndimage import map_coordinates  # an evaluation dependency (requirements/eval.txt)

    n = h.shape[0]
    rho, phi = np.linspace(rho0, rho1, nr), np.linspace(-phi1, phi1, nphi)
    Rr, F = np.meshgrid(rho, phi)
    x, y = centre[0] + Rr * np.sin(F), centre[1] + Rr * np.cos(F)
    col, row = (x / side + 0.5) * n - 0.5, (0.5 - y / side) * n - 0.5
    return map_coordinates(h, [row, col], order=1), rho, phi


def half_correlation_lag(p: np.ndarray, dx: float, axis: int = 0) -> float:
    """Lag (in the units of dx) at which the autocorrelation of p along `axis` (each line's mean removed,
    overlap-normalised, averaged over the other axis) first falls below 1/2: the crests' coherence length."""
    p = np.moveaxis(p, axis, 0)
    n = p.shape[0]
    pc = p - p.mean(axis=0, keepdims=True)
    A = np.fft.fft(pc, 2 * n, axis=0)
    c = np.fft.ifft(np.abs(A) ** 2, axis=0).real[:n].mean(axis=1) / np.arange(n, 0, -1)
    c /= c[0]
    return float(np.argmax(c < 0.5) * dx)


def spectral_peak_wavelength(p: np.ndarray, dx: float) -> float:
    """Wavelength of the power-spectrum peak along the rows of p (each row's mean removed, Hann window, 8x zero
    padding, the rows' spectra averaged; the zero frequency skipped)."""
    n = p.shape[1]
    pc = p - p.mean(axis=1, keepdims=True)
    F = np.abs(np.fft.rfft(pc * np.hanning(n)[None, :], n=8 * n, axis=1)) ** 2
    k = np.fft.rfftfreq(8 * n, d=dx)
    return float(1.0 / k[np.argmax(F.mean(axis=0)[1:]) + 1])


def ring_crest_angles(g: np.ndarray, side: float, centre: tuple[float, float], tiles: int = 8) -> list[float]:
    """Per tile of a tiles x tiles grid over a square bake of a plane `side` across (centred on the origin, row 0 at
    the top), the angle (degrees) between the crests and the rings about `centre`: of the structure tensor of the
    height's gradient g (n, n, 2) in the radial / tangential frame, or of several realisations' (k, n, n, 2) pooled
    (a phasor field's dislocations tilt one realisation's tile by a few degrees). Tiles without gradient are left
    out."""
    g = g[None] if g.ndim == 3 else g
    n = g.shape[1]
    c = (np.arange(n) + 0.5) / n
    x, y = np.meshgrid((c - 0.5) * side - centre[0], (0.5 - c) * side - centre[1])
    r = np.hypot(x, y)
    ux, uy = x / r, y / r
    a, b = g[..., 0] * ux + g[..., 1] * uy, -g[..., 0] * uy + g[..., 1] * ux
    angles = []
    for i in range(tiles):
        for j in range(tiles):
            sl = (slice(None), slice(i * n // tiles, (i + 1) * n // tiles), slice(j * n // tiles, (j + 1) * n // tiles))
            A, B = a[sl], b[sl]
            if (A * A + B * B).sum() > 0:
                angles.append(abs(0.5 * float(np.degrees(np.arctan2(2 * (A * B).sum(), (A * A - B * B).sum())))))
    return angles


# The phasor fold field (include/ruga/noise/phasor.h; response/film.h (7)).

PHASOR_HARMONICS = 4


def phasor_profile(phi, r: float, gain: float = 1.0) -> np.ndarray:
    """The crease profile -sum_{n=1..4} r^(n-1) gain^(n^2) cos(n phi) over its unfiltered rms, written from the
    series (each harmonic at n f, filtered by the Gaussian footprint's exp(-2 pi^2 v (n f)^2) = gain^(n^2))."""
    phi = np.asarray(phi, dtype=np.float64)
    n = np.arange(1, PHASOR_HARMONICS + 1)
    c = r ** (n - 1.0)
    p = -(c[:, None] * gain ** (n[:, None] ** 2.0) * np.cos(n[:, None] * phi.ravel()[None, :])).sum(axis=0)
    return p.reshape(phi.shape) / np.sqrt(0.5 * (c * c).sum())


def phasor_profile_moments(r: float, samples: int = 1 << 16) -> tuple[float, float, float]:
    """Mean, variance and skewness of phasor_profile over a uniform phase (sampled densely)."""
    p = phasor_profile(np.linspace(0.0, 2.0 * np.pi, samples, endpoint=False), r)
    m, v = float(p.mean()), float(p.var())
    return m, v, float(((p - m) ** 3).mean() / v ** 1.5)


def crease_ratio(eps, eps_cr: float, eps_k: float, crease: float) -> np.ndarray:
    """The profile's ratio as the folds develop: crease sqrt((eps - eps_cr) / (eps_k - eps_cr)), clamped to
    [0, 1] inside the root and crease to [0, 0.5]."""
    t = np.clip((np.asarray(eps, dtype=np.float64) - eps_cr) / (eps_k - eps_cr), 0.0, 1.0)
    return min(max(crease, 0.0), 0.5) * np.sqrt(t)


def profile_fold_rms(eps, h: float, ratio: float, r: float, samples: int = 20001) -> np.ndarray:
    """rms height of the phasor field under the length condition: the profile's amplitude A (the first
    harmonic's) such that mean_phi sqrt(c^2 + kappa^2 p'(phi)^2) = 1, kappa = 2 pi f A / (1 - eps_cr), by
    Simpson's rule on `samples` points and brentq, times the profile's rms."""
    from scipy.integrate import simpson  # an evaluation dependency (requirements/eval.txt)

    phi = np.linspace(0.0, np.pi, samples)
    n = np.arange(1, PHASOR_HARMONICS + 1)[:, None]
    dp = (n * r ** (n - 1.0) * np.sin(n * phi[None, :])).sum(axis=0)
    rms = np.sqrt(0.5 * (r ** (2.0 * (n.ravel() - 1.0))).sum())

    def F(c, k):
        return simpson(np.sqrt(c * c + k * k * dp * dp), x=phi) / np.pi - 1.0

    return _solve_amplitudes(eps, h, ratio, F, 0.0) * rms


def dominant_frequency(h: np.ndarray) -> float:
    """Frequency (cycles per pixel) of the power-spectrum peak along the rows (rows' spectra averaged)."""
    hc = h - h.mean()
    p = (np.abs(np.fft.rfft(hc, axis=1)) ** 2).mean(axis=0)
    return float(np.fft.rfftfreq(h.shape[1])[np.argmax(p[1:]) + 1])


def envelope_cv(h: np.ndarray, crop: float = 0.125) -> float:
    """Coefficient of variation of the fold band's envelope: the height's 2D spectrum kept on the half plane of
    positive frequencies along the rows (the folds' direction, so the result is the analytic signal) within
    0.5-1.5 times the dominant frequency (dominant_frequency), transformed back; its modulus is the envelope of
    the fundamental. std / mean over the interior (a `crop` fraction off each side, away from the wrap-around).
    A narrow-band Gaussian field gives the Rayleigh value sqrt(4/pi - 1) = 0.523, a sinusoid 0."""
    n0, n1 = h.shape
    f0 = dominant_frequency(h)
    ky = np.fft.fftfreq(n0)[:, None]
    kx = np.fft.fftfreq(n1)[None, :]
    kr = np.hypot(kx, ky)
    band = (kx > 0) & (kr > 0.5 * f0) & (kr < 1.5 * f0)
    env = np.abs(np.fft.ifft2(np.fft.fft2(h - h.mean()) * band))
    c0, c1 = int(n0 * crop), int(n1 * crop)
    env = env[c0:n0 - c0, c1:n1 - c1]
    return float(env.std() / env.mean())


def box_downsample(h: np.ndarray, n: int) -> np.ndarray:
    """h averaged over n x n equal blocks (a box filter to n x n pixels)."""
    b0, b1 = h.shape[0] // n, h.shape[1] // n
    return h[:b0 * n, :b1 * n].reshape(n, b0, n, b1).mean(axis=(1, 3))
