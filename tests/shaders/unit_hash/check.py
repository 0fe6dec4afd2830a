# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""hash.h against rugakit.reference.noise, bit for bit."""

from __future__ import annotations

import numpy as np

from rugakit.reference import noise as N


def check_bit_exact(ctx):
    for name, seed in (("seed0", 0), ("seed7", 7)):
        cell = ctx.images[f"{name}.cell"].reshape(-1, 3).astype(np.int64)
        ix, iy, iz = cell[:, 0], cell[:, 1], cell[:, 2]
        assert np.array_equal(iz, ix ^ iy), "the test shader's integer inputs did not round-trip"
        assert ix.min() < 0 < ix.max(), "inputs should cover negative and positive integers"
        h1, h2, h3 = N.hash1(ix), N.hash_n(ix, iy), N.cell_seed(ix, iy, iz, seed)
        got = ctx.images[f"{name}.h"].reshape(-1, 3).astype(np.float64)
        for k, href in enumerate((h1, h2, h3)):
            assert np.array_equal(got[:, k], N.to_unit(href)), f"{name}: hash {k} differs from NumPy"
        lo = ctx.images[f"{name}.low8"].reshape(-1, 3).astype(np.int64)
        for k, href in enumerate((h1, h2, h3)):
            assert np.array_equal(lo[:, k], (href & np.uint32(255)).astype(np.int64)), f"{name}: low bits of hash {k}"
        stream = N.Stream(h3)
        r = ctx.images[f"{name}.r"].reshape(-1, 3).astype(np.float64)
        for k in range(3):
            assert np.array_equal(r[:, k], stream.rand()), f"{name}: random number {k} differs"
        u3 = ctx.images[f"{name}.u3"].reshape(-1, 3).astype(np.float64)
        assert np.array_equal(u3, N.to_unit3(h3)), f"{name}: ruga_hash_to_unit3 differs from NumPy"


def check_uniformity(ctx):
    for out in ("r", "u3"):
        r = ctx.images[f"seed0.{out}"].reshape(-1).astype(np.float64)
        hist, _ = np.histogram(r, bins=16, range=(0, 1))
        expected = r.size / 16
        chi2 = ((hist - expected) ** 2 / expected).sum()
        assert chi2 < 40, f"{out}: random numbers not uniform (chi2 = {chi2:.1f} on 15 dof)"
    assert not np.array_equal(ctx.images["seed0.r"], ctx.images["seed7.r"]), "seed has no effect"
