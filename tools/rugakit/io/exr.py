# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""EXR reading and writing with the OpenImageIO embedded in bpy (its site-packages is put first on sys.path
when a function runs, not when this module is imported: see rugakit.site.bpyenv)."""

from __future__ import annotations

import os

import numpy as np

from ..site.bpyenv import ensure_bpy_site
from ..site.errors import RugaError
from .atomic import atomic_output


def write_exr(path: str, data: np.ndarray, metadata: dict[str, str] | None = None) -> None:
    """Write (H, W, C) float32 as a 32-bit float EXR (C=1: channel ``Y``; C=3: ``R,G,B``), atomically."""
    ensure_bpy_site()
    import OpenImageIO as oiio  # bpy's own library: on the path once site.bpyenv puts bpy's site first

    data = np.ascontiguousarray(data, dtype=np.float32)
    h, w, c = data.shape
    spec = oiio.ImageSpec(w, h, c, oiio.FLOAT)
    spec.channelnames = ("Y",) if c == 1 else ("R", "G", "B") if c == 3 else tuple(f"c{i}" for i in range(c))
    spec.attribute("compression", "zip")
    spec.attribute("DateTime", "")  # an empty value stops OpenEXR stamping the time: same command, same bytes
    for k, v in (metadata or {}).items():
        if isinstance(v, tuple):  # a float array, e.g. the OpenEXR standard chromaticities (float[8])
            spec.attribute(k, oiio.TypeDesc(f"float[{len(v)}]"), tuple(float(x) for x in v))
        else:
            spec.attribute(k, str(v))
    with atomic_output(path) as tmp:
        out = oiio.ImageOutput.create(tmp)
        if out is None:
            raise RugaError(f"{path}: cannot create an EXR writer: {oiio.geterror()}")
        ok = out.open(tmp, spec) and out.write_image(data)
        err = out.geterror()
        out.close()
        if not ok:
            raise RugaError(f"{path}: cannot write: {err or oiio.geterror()}")


def read_exr(path: str, subimage: int = 0) -> np.ndarray:
    """Read an image as (H, W, C) float32, row 0 at the top of the file."""
    ensure_bpy_site()
    import OpenImageIO as oiio  # bpy's own library: on the path once site.bpyenv puts bpy's site first

    if not os.path.isfile(path):
        raise RugaError(f"{path}: no such file")
    inp = oiio.ImageInput.open(path)
    if inp is None:
        raise RugaError(f"{path}: cannot read image: {oiio.geterror().strip()}")
    try:
        if subimage and not inp.seek_subimage(subimage, 0):
            raise RugaError(f"{path}: no subimage {subimage}")
        data = inp.read_image(format=oiio.FLOAT)
        if data is None:
            raise RugaError(f"{path}: cannot read image: {inp.geterror().strip()}")
    finally:
        inp.close()
    data = np.asarray(data, dtype=np.float32)
    if data.ndim == 2:
        data = data[..., None]
    return data
