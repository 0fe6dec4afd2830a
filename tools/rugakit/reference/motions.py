# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""The analytic motions of Ruga's reference scenes (rugakit.author.scenes builds its meshes from them) and their
closed-form strains, written independently of :mod:`rugakit.reference.strain`, for tests.

- the affine planes: :data:`PLANE_MAPS` (x -> F x + t, rest to deformed) and :func:`plane_analytic`;
- the elbow (pure bending of a cylinder), the twist and the squashed sphere: their deformations and strains,
  which hold exactly at integer frames (the scenes sample ``points`` there and USD interpolates between);
- the compression sweep's and the bend rings' parameters and deformation.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

PLANE_SIDE = 0.1
CYL_RADIUS = 0.04
CYL_LENGTH = 0.4
ELBOW_MAX_ANGLE = 2.0 * math.pi / 3.0  # 120 degrees at the last frame
TWIST_MAX_RATE = (math.pi / 2.0) / CYL_LENGTH  # rad/m: a quarter turn over the length
ANIM_FRAMES = (1, 25)
SPHERE_RADIUS = 0.05
SPHERE_SQUASH = 0.6


def smoothstep(u: Any) -> Any:
    """3u² − 2u³ on [0, 1], clamped; scalars (a float back) and arrays alike (also facemask's)."""
    u = np.clip(u, 0.0, 1.0)
    return float(u * u * (3.0 - 2.0 * u)) if np.ndim(u) == 0 else u * u * (3.0 - 2.0 * u)


def anim_u(frame: float) -> float:
    """Normalised animation time: 0 at the first frame, 1 at the last."""
    f0, f1 = ANIM_FRAMES
    return (float(frame) - f0) / (f1 - f0)


def _rotation(axis: tuple[float, float, float], degrees: float) -> np.ndarray:
    """Rotation matrix (column vectors) about `axis` (Rodrigues)."""
    k = np.asarray(axis, dtype=np.float64)
    k = k / np.linalg.norm(k)
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    a = math.radians(degrees)
    return np.eye(3) + math.sin(a) * K + (1.0 - math.cos(a)) * (K @ K)


def _in_plane(F2: list[list[float]]) -> np.ndarray:
    """A 2×2 XY deformation gradient as a 3×3 map that leaves z alone."""
    F = np.eye(3)
    F[:2, :2] = F2
    return F


def _rot2(degrees: float) -> np.ndarray:
    """2×2 rotation."""
    a = math.radians(degrees)
    return np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])

# Affine maps x -> F x + t of the plane scenes (rest pose → deformed pose).
PLANE_MAPS: dict[str, tuple[np.ndarray, np.ndarray]] = {
    "plane_rest": (np.eye(3), np.zeros(3)),
    "plane_uniaxial_stretch": (_in_plane([[1.5, 0.0], [0.0, 1.0]]), np.zeros(3)),
    "plane_uniaxial_compress": (_in_plane([[0.7, 0.0], [0.0, 1.0]]), np.zeros(3)),
    "plane_biaxial": (_in_plane([[1.3, 0.0], [0.0, 0.8]]), np.zeros(3)),
    "plane_pure_shear": (_in_plane([[1.0, 0.3], [0.3, 1.0]]), np.zeros(3)),
    "plane_simple_shear": (_in_plane([[1.0, 0.4], [0.0, 1.0]]), np.zeros(3)),
    "plane_rigid": (_rotation((1.0, 2.0, 3.0), 37.0), np.array([0.3, -0.2, 0.5])),
    "plane_nonconformal": (
        _in_plane((_rot2(30.0) @ np.diag([0.6, 1.0]) @ _rot2(-30.0)).tolist()),
        np.zeros(3),
    ),
}


def _dir(degrees: float) -> np.ndarray:
    """Unit vector in the XY plane at `degrees` from +X."""
    a = math.radians(degrees)
    return np.array([math.cos(a), math.sin(a), 0.0])


def plane_analytic(name: str) -> dict[str, Any]:
    """Closed-form principal stretches of a plane scene: σ1 >= σ2 and rest-space principal directions.

    ``stretch_dir`` / ``compression_dir`` are unit XY vectors (sign irrelevant) or None where σ1 = σ2.

    - plane_rest, plane_rigid: σ = (1, 1).
    - plane_uniaxial_stretch: F = diag(1.5, 1): σ = (1.5, 1), stretch along x.
    - plane_uniaxial_compress: F = diag(0.7, 1): σ = (1, 0.7), compression along x.
    - plane_biaxial: F = diag(1.3, 0.8): σ = (1.3, 0.8), stretch along x.
    - plane_pure_shear: F = [[1, .3], [.3, 1]]: σ = (1.3, 0.7), stretch at 45°, compression at 135°.
    - plane_simple_shear: x' = x + k y, k = 0.4: σ = sqrt(1 + k²/4) ± k/2 (roots of σ² − kσ − 1); the
      rest-space stretch direction is at atan(σ1) ≈ 50.65° (it maps to atan(1/σ1) ≈ 39.35° when deformed).
    - plane_nonconformal: F = R(30°) diag(0.6, 1) R(−30°): σ = (1, 0.6), compression at 30°.
    """
    if name in ("plane_rest", "plane_rigid"):
        return {"sigma1": 1.0, "sigma2": 1.0, "stretch_dir": None, "compression_dir": None}
    if name == "plane_uniaxial_stretch":
        return {"sigma1": 1.5, "sigma2": 1.0, "stretch_dir": _dir(0), "compression_dir": _dir(90)}
    if name == "plane_uniaxial_compress":
        return {"sigma1": 1.0, "sigma2": 0.7, "stretch_dir": _dir(90), "compression_dir": _dir(0)}
    if name == "plane_biaxial":
        return {"sigma1": 1.3, "sigma2": 0.8, "stretch_dir": _dir(0), "compression_dir": _dir(90)}
    if name == "plane_pure_shear":
        return {"sigma1": 1.3, "sigma2": 0.7, "stretch_dir": _dir(45), "compression_dir": _dir(135)}
    if name == "plane_simple_shear":
        k = 0.4
        a = math.degrees(math.atan(math.sqrt(1 + k * k / 4) + k / 2))
        return {
            "sigma1": math.sqrt(1 + k * k / 4) + k / 2,
            "sigma2": math.sqrt(1 + k * k / 4) - k / 2,
            "stretch_dir": _dir(a),
            "compression_dir": _dir(a + 90),
        }
    if name == "plane_nonconformal":
        return {"sigma1": 1.0, "sigma2": 0.6, "stretch_dir": _dir(120), "compression_dir": _dir(30)}
    raise KeyError(name)


def elbow_angle(frame: float) -> float:
    """Bend angle (radians) at `frame`: 0 at frame 1 to 120° at frame 25, smoothstep in time."""
    return ELBOW_MAX_ANGLE * smoothstep(anim_u(frame))


def elbow_deform(rest: np.ndarray, frame: float) -> np.ndarray:
    """Pure bending of the rest cylinder about its centre (z = 0 fixed) into the XZ plane, towards +x.

    The centreline (neutral axis, arc length = z) becomes an arc of radius Rb = L/angle centred at
    (Rb, 0, 0); a cross-section point (x0, y0) at arc length z goes to c(z) + x0 N(z) + y0 ŷ, with
    c = (Rb (1 − cos z/Rb), 0, Rb sin z/Rb) and N = (cos z/Rb, 0, −sin z/Rb) the inward normal.
    """
    a = elbow_angle(frame)
    x0, y0, z = rest[:, 0], rest[:, 1], rest[:, 2]
    if a == 0.0:
        return rest.copy()
    rb = CYL_LENGTH / a
    ph = z / rb
    cx = 2.0 * rb * np.sin(0.5 * ph) ** 2  # Rb (1 − cos φ)
    return np.stack([cx + x0 * np.cos(ph), y0, rb * np.sin(ph) - x0 * np.sin(ph)], axis=1)


def elbow_strain(theta: np.ndarray, z: np.ndarray, frame: float) -> tuple[np.ndarray, np.ndarray]:
    """Analytic principal stretches of the elbow at rest angle θ (atan2(y, x)) and height z.

    A point at distance y = R cos θ from the neutral axis towards the inside of the bend (+x) has axial
    stretch (Rb − y)/Rb = 1 − R cos θ · angle/L; cross-sections are rigid, so the circumferential stretch
    is exactly 1 (and the two are the principal stretches: there is no shear). Independent of z.
    """
    theta, z = np.broadcast_arrays(np.asarray(theta, dtype=np.float64), np.asarray(z, dtype=np.float64))
    axial = 1.0 - CYL_RADIUS * np.cos(theta) * elbow_angle(frame) / CYL_LENGTH
    return axial, np.ones_like(axial)


def twist_rate(frame: float) -> float:
    """Twist rate κ (rad/m) at `frame`: 0 at frame 1 to (π/2)/L at frame 25, smoothstep in time."""
    return TWIST_MAX_RATE * smoothstep(anim_u(frame))


def twist_deform(rest: np.ndarray, frame: float) -> np.ndarray:
    """Rotate each cross-section about Z by φ(z) = κ (z − z0), z0 = 0 (the middle stays put)."""
    ph = twist_rate(frame) * rest[:, 2]
    c, s = np.cos(ph), np.sin(ph)
    return np.stack([c * rest[:, 0] - s * rest[:, 1], s * rest[:, 0] + c * rest[:, 1], rest[:, 2]], axis=1)


def twist_strain(theta: np.ndarray, z: np.ndarray, frame: float) -> tuple[np.ndarray, np.ndarray]:
    """Analytic principal stretches (σ1, σ2) of the twist, uniform over the surface.

    In arc-length coordinates (Rθ, z) the rest metric is G = I and the deformed one g = [[1, γ], [γ, 1 + γ²]]
    with γ = R κ: a simple shear of amount γ, so σ1,2 = sqrt(1 + γ²/4) ± γ/2 (σ1 σ2 = 1).
    """
    theta, z = np.broadcast_arrays(np.asarray(theta, dtype=np.float64), np.asarray(z, dtype=np.float64))
    gam = CYL_RADIUS * twist_rate(frame)
    root = math.sqrt(1.0 + 0.25 * gam * gam)
    return np.full(theta.shape, root + 0.5 * gam), np.full(theta.shape, root - 0.5 * gam)


def sphere_scale(frame: float) -> float:
    """z scale of the squash: 1 at frame 1, 0.6 at frame 2 (linear between, as USD interpolates)."""
    return 1.0 - (1.0 - SPHERE_SQUASH) * min(max(float(frame) - 1.0, 0.0), 1.0)


def sphere_strain(normal: np.ndarray, frame: float) -> tuple[np.ndarray, np.ndarray]:
    """Principal stretches (σ1, σ2) of A = diag(1, 1, a) restricted to the plane with unit normal n.

    The horizontal tangent n × ẑ is unchanged (stretch 1) and is an eigenvector of AᵀA; the other tangent
    has |z| component sqrt(1 − n_z²), so its stretch is sqrt(n_z² + a² (1 − n_z²)) <= 1.
    """
    n = np.asarray(normal, dtype=np.float64)
    n = n / np.linalg.norm(n, axis=-1, keepdims=True)
    a = sphere_scale(frame)
    nz2 = n[..., 2] ** 2
    return np.ones_like(nz2), np.sqrt(nz2 + a * a * (1.0 - nz2))

#: frame -> uniaxial shortening 1 - sigma2 along x of the compress_sweep scene (frames 1..9)
COMPRESS_SWEEP = (0.0, 0.01, 0.02, 0.03, 0.05, 0.1, 0.2, 0.3, 0.4)
SWEEP_SIDE = 0.2
#: bend_rings: the rest plane's side, the rings' centre below it (x = 0, y = -BEND_CENTRE) and the shortening
BEND_SIDE = 0.1
BEND_CENTRE = 0.1
BEND_SHORTENING = 0.3


def bend_deform(rest: np.ndarray, shortening: float = BEND_SHORTENING, centre: float = BEND_CENTRE) -> np.ndarray:
    """bend_rings's map: polar coordinates (rho, phi) about (0, -centre), rho -> centre + (1 - e)(rho - centre),
    phi kept. Radial and tangential directions stay principal (no shear): stretches 1 - e across the rings and
    rho'/rho along them."""
    x, y = rest[:, 0], rest[:, 1] + centre
    rho = np.hypot(x, y)
    scale = (centre + (1.0 - shortening) * (rho - centre)) / rho
    return np.stack([x * scale, y * scale - centre, rest[:, 2]], axis=1)
