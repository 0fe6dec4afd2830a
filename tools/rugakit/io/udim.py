# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""UDIM tiles: the tile numbering of UV space beyond the unit square (1001 + u + 10 v)."""

from __future__ import annotations

import numpy as np

from ..site.errors import RugaError


def udim_offset(tile: int) -> tuple[int, int]:
    """(u, v) offset of a UDIM tile: 1001 + u + 10 v, u in 0..9."""
    if not 1001 <= tile <= 1001 + 10 * 999 + 9:
        raise RugaError(f"UDIM tile {tile} is outside 1001..10999")
    k = tile - 1001
    return k % 10, k // 10


def udim_tiles(st: np.ndarray) -> list[int]:
    """The UDIM tiles that (K, 2) UV coordinates touch (non-finite values ignored)."""
    st = np.asarray(st, dtype=np.float64).reshape(-1, 2)
    st = st[np.isfinite(st).all(axis=1)]
    if st.size == 0:
        return []
    # a coordinate exactly on a tile's upper edge belongs to the tile below it (u = 1.0 is tile 1001's edge)
    iu = np.clip(np.ceil(st[:, 0]) - 1, 0, 9).astype(np.int64)  # (0 itself: ceil - 1 = -1, clipped to 0)
    iv = np.maximum(np.ceil(st[:, 1]) - 1, 0).astype(np.int64)
    return sorted({int(1001 + a + 10 * b) for a, b in zip(iu, iv)})
