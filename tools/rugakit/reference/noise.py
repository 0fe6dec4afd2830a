# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""NumPy reference of include/ruga/core/hash.h (bit-exact), used by tests and tools.

All arithmetic is on uint32 arrays: wrapping multiplication and logical shifts, which is what the OSL
header computes with signed ints.
"""

from __future__ import annotations

import numpy as np

_M1 = np.uint32(0x7FEB352D)
_M2 = np.uint32(0x846CA68B)


def _u32(x) -> np.ndarray:
    return np.asarray(x).astype(np.int64).astype(np.uint32) if np.asarray(x).dtype != np.uint32 else np.asarray(x)


def hash1(x) -> np.ndarray:
    """lowbias32 of a 32-bit integer (array), as uint32."""
    h = _u32(x).copy()
    with np.errstate(over="ignore"):
        h ^= h >> np.uint32(16)
        h *= _M1
        h ^= h >> np.uint32(15)
        h *= _M2
        h ^= h >> np.uint32(16)
    return h


def hash_n(*args) -> np.ndarray:
    """ruga_hash(a, b, ...) = hash(a ^ hash(b ^ hash(c ...)))."""
    h = hash1(args[-1])
    for a in reversed(args[:-1]):
        h = hash1(_u32(a) ^ h)
    return h


def to_unit(h) -> np.ndarray:
    """ruga_hash_to_unit: top 24 bits as float in [0, 1) (float64 holding the exact float32 value)."""
    return (_u32(h) >> np.uint32(8)).astype(np.float64) / 16777216.0


def to_unit3(h) -> np.ndarray:
    """ruga_hash_to_unit3: bits 31-22, 21-12, 11-2 as floats in (0, 1), centred in their 1/1024 bins; (..., 3)."""
    h = _u32(h)
    fields = [(h >> np.uint32(s)) & np.uint32(1023) for s in (22, 12, 2)]
    return np.stack([f.astype(np.float64) / 1024.0 + 0.5 / 1024.0 for f in fields], -1)


class Stream:
    """ruga_test_rand (tests/shaders/include/ruga_test/helpers.h): a per-cell stream of uniform numbers."""

    def __init__(self, state) -> None:
        self.state = _u32(state).copy()

    def rand(self) -> np.ndarray:
        with np.errstate(over="ignore"):
            self.state = hash1(self.state + np.uint32(1013904223))
        return to_unit(self.state)


def cell_seed(ix, iy, iz, seed) -> np.ndarray:
    """ruga_cell_seed."""
    return hash_n(ix, iy, iz, seed)


# ------------------------------------------------------------------------------------------------ Worley
# Reference of include/ruga/noise/worley.h: the same feature points (same hash, same bits), distances by
# brute force over a cube of cells large enough for any of the metrics (docs/derivations/worley.md proves the bound).

METRICS = ("euclidean", "squared", "manhattan", "chebyshev", "minkowski")


def feature_points(cells, jitter: float, seed: int, dims: int = 3) -> np.ndarray:
    """Feature point of each integer cell (..., 3) (dims 2: z ignored, cells hashed as (ix, iy, 0)).

    OSL: u = ruga_hash_to_unit3(ruga_cell_seed(ix, iy, iz, seed)); point = cell + 0.5 + jitter * (u - 0.5)
    per axis (u's x, y in 2D).
    """
    c = np.asarray(cells, dtype=np.int64)
    iz = c[..., 2] if dims == 3 else np.zeros_like(c[..., 0])
    u = to_unit3(cell_seed(c[..., 0], c[..., 1], iz, seed))
    out = np.zeros(c.shape[:-1] + (3,), np.float64)
    j = np.float32(jitter)
    for k in range(dims):
        r = u[..., k].astype(np.float32)
        # float32 arithmetic, in the order the header evaluates it
        out[..., k] = (c[..., k].astype(np.float32) + np.float32(0.5) + j * (r - np.float32(0.5))).astype(np.float64)
    return out


def metric_distance(d, metric: str, exponent: float = 2.0) -> np.ndarray:
    """Distance of difference vectors d (..., 3) in one of METRICS (all three components, every metric)."""
    a = np.abs(np.asarray(d, dtype=np.float64))
    if metric == "euclidean":
        return np.sqrt((a * a).sum(-1))
    if metric == "squared":
        return (a * a).sum(-1)
    if metric == "manhattan":
        return a.sum(-1)
    if metric == "chebyshev":
        return a.max(-1)
    if metric == "minkowski":
        p = float(exponent)
        return (a ** p).sum(-1) ** (1.0 / p)
    raise ValueError(f"unknown metric {metric!r} (valid: {', '.join(METRICS)})")


def search_radius(metric: str, exponent: float = 2.0) -> int:
    """Cells (per axis, each side) a brute-force search needs: one more than worley.h's bound on f3.

    docs/derivations/worley.md proves f3 <= 3 for every metric with Minkowski exponent >= 1 (squared: f3 <= 3.5, reach
    sqrt(3.5)) and f3 <= 3^(1/p) below; a cell offset by k along an axis is at least k - 1 away along it.
    """
    if metric == "minkowski" and exponent < 1:
        return int(np.ceil(3.0 ** (1.0 / exponent))) + 1
    return 4


def worley(q, jitter: float = 1.0, metric: str = "euclidean", exponent: float = 2.0, seed: int = 0,
           dims: int = 3, radius: int | None = None, chunk: int | None = None,
           vectors: bool = False) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
    """f0 <= f1 <= f2 <= f3 at points q (N, 3) by brute force over the (2 radius + 1)^dims cells around each.

    The default radius (:func:`search_radius`) is provably enough; radius 1 is the plain 3x3x3 (3x3) search,
    to show what it misses. ``vectors``: also the four feature points' offsets p_k - q, (N, 4, 3).
    """
    if radius is None:
        radius = search_radius(metric, exponent)
    if chunk is None:
        chunk = max(16, 2_000_000 // (2 * radius + 1) ** dims)
    q = np.atleast_2d(np.asarray(q, dtype=np.float64))
    if dims == 2:
        q = q.copy()
        q[:, 2] = 0.0
    r = np.arange(-radius, radius + 1)
    if dims == 3:
        offs = np.stack(np.meshgrid(r, r, r, indexing="ij"), -1).reshape(-1, 3)
    else:
        o2 = np.stack(np.meshgrid(r, r, indexing="ij"), -1).reshape(-1, 2)
        offs = np.concatenate([o2, np.zeros((len(o2), 1), np.int64)], 1)
    out = np.empty((len(q), 4), np.float64)
    vec = np.empty((len(q), 4, 3), np.float64)
    for s in range(0, len(q), chunk):
        qc = q[s:s + chunk]
        base = np.floor(qc).astype(np.int64)
        if dims == 2:
            base[:, 2] = 0
        cells = base[:, None, :] + offs[None]
        pts = feature_points(cells, jitter, seed, dims)
        # the difference in float32, as the shader forms it (metrics with p < 1 amplify its rounding)
        diff = (pts.astype(np.float32) - qc[:, None, :].astype(np.float32)).astype(np.float64)
        d = metric_distance(diff, metric, exponent)
        order = np.argsort(d, axis=1, kind="stable")[:, :4]
        out[s:s + chunk] = np.take_along_axis(d, order, 1)
        vec[s:s + chunk] = np.take_along_axis(diff, order[..., None], 1)
    return (out, vec) if vectors else out


def furrow_x(f: np.ndarray, v: np.ndarray, metric: str, i: int, j: int, distance: bool) -> np.ndarray:
    """What one furrow's step of Eq. 6 thresholds (include/ruga/noise/micro.h): f_i - f_j (furrow_measure
    difference), or twice the distance to the bisector of the two feature points (distance; Euclidean: exact,
    (f_i^2 - f_j^2) / |p_i - p_j|; other metrics to first order, with grad f = -sign(p - q), Manhattan's).
    ``f`` and ``v`` are :func:`worley`'s distances and offsets (``vectors=True``)."""
    if not distance:
        return f[:, i] - f[:, j]
    if metric == "euclidean":
        return (f[:, i] ** 2 - f[:, j] ** 2) / np.linalg.norm(v[:, i] - v[:, j], axis=1)
    g = np.linalg.norm(-np.sign(v[:, i]) + np.sign(v[:, j]), axis=1)
    return np.where(g > 1e-6, 2 * (f[:, i] - f[:, j]) / np.maximum(g, 1e-6), f[:, i] - f[:, j])


def soft_step(edge: float | np.ndarray, x: np.ndarray, soft: float | np.ndarray, shape: str = "V") -> np.ndarray:
    """The unfiltered step of Eq. 6 (include/ruga/filter/aastep.h): hard (x >= edge) where soft is 0, else a ramp
    from edge - soft/2, 1/2 at the edge: linear and ``soft`` long (shape V), or the parabola s^2 over
    soft/sqrt(2) (U); edge and soft may vary per point."""
    x, edge, soft = (np.asarray(a, np.float64) for a in (x, edge, soft))
    safe = np.where(soft > 0, soft, 1.0)
    if shape == "U":
        ramp = np.clip((x - edge + 0.5 * safe) / (safe / np.sqrt(2.0)), 0.0, 1.0) ** 2
    else:
        ramp = np.clip((x - edge) / safe + 0.5, 0.0, 1.0)
    return np.where(soft > 0, ramp, (x >= edge).astype(np.float64))


def cells_eq6(f: np.ndarray, v: np.ndarray, metric: str, sigma_t: float, soft: float, distance: bool,
              shape: str = "V", edges: bool = False) -> np.ndarray:
    """One octave's plateau mask of Eq. 6 as ruga_micro_cells forms it (unfiltered, no strain): the product of the
    steps on f1 - f0, f2 - f1 and f3 - f1, or for the distance measure the steps on x10 and x21 (furrow_x), x21's
    blended to the difference measure's pair s(f2 - f1) s(f3 - f1) where the second and third points tie (weight
    smoothstep(0, sigma_t / 2, f3 - f2)); with ``edges`` the step on f1 - f0 (or x10) alone. ``shape``: the
    steps' ramp (soft_step)."""
    s10 = soft_step(sigma_t, furrow_x(f, v, metric, 1, 0, distance), soft, shape)
    if edges:
        return s10
    pair = soft_step(sigma_t, f[:, 2] - f[:, 1], soft, shape) * soft_step(sigma_t, f[:, 3] - f[:, 1], soft, shape)
    if not distance:
        return s10 * pair
    t = np.clip((f[:, 3] - f[:, 2]) / max(0.5 * sigma_t, 1e-6), 0.0, 1.0)
    w = t * t * (3 - 2 * t)
    return s10 * (pair + w * (soft_step(sigma_t, furrow_x(f, v, metric, 2, 1, True), soft, shape) - pair))
