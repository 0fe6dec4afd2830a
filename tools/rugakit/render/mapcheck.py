# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""The texture files a render names, checked before anything renders (rugakit.render.bake.prepare).

Every ``widget = "filename"`` parameter set to a file: the file exists (each UDIM tile the UV map touches,
for a name holding ``<UDIM>``) and is an image; a ruga_wrinklemaps map (``mapN``) has the channels its
``mapN_type`` needs: a height map one, or six (bump slopes, tools/ruga b2r), a normal map three or more.
"""

from __future__ import annotations

import os
import re
from typing import Any

import numpy as np

from ..io.udim import udim_tiles
from ..site.bpyenv import ensure_bpy_site
from ..site.errors import RugaError
from ..site.paths import UDIM_TOKEN


def _open_image(path: str) -> Any:
    """An OpenImageIO ImageInput of the file, None when it cannot be read as an image."""
    ensure_bpy_site()
    import OpenImageIO as oiio  # bpy's own library: on the path once site.bpyenv puts bpy's site first

    inp = oiio.ImageInput.open(path)
    if inp is None:
        oiio.geterror()
    return inp


def image_channels(path: str) -> int | None:
    """Channel count of an image file, None when it cannot be read as one."""
    inp = _open_image(path)
    if inp is None:
        return None
    n = inp.spec().nchannels
    inp.close()
    return n


def read_texture(path: str, attribute: str) -> tuple[np.ndarray, float | None]:
    """A texture file's full-resolution level as float32 (height, width, channels), row 0 the top row, and its
    float metadata ``attribute`` (None where it has none or it is not finite)."""
    inp = _open_image(path)
    if inp is None:
        raise RugaError(f"{path} is not a readable image")
    try:
        spec = inp.spec()
        pixels = inp.read_image(0, 0, 0, spec.nchannels, "float")
        value = spec.getattribute(attribute)
    finally:
        inp.close()
    if pixels is None:
        raise RugaError(f"{path}: its pixels cannot be read")
    pixels = np.asarray(pixels, dtype=np.float32).reshape(spec.height, spec.width, spec.nchannels)
    recorded = float(value) if isinstance(value, (int, float)) and np.isfinite(value) else None
    return pixels, recorded


def files_of(path: str, st: np.ndarray) -> list[str]:
    """The files a map name stands for: itself, or one per UDIM tile the UV map touches."""
    if UDIM_TOKEN not in path:
        return [path]

    return [path.replace(UDIM_TOKEN, str(t)) for t in udim_tiles(st)]


def check_maps(iface: Any, params: dict[str, Any], stage: Any) -> None:
    """Refuse, in one line naming the parameter and the file, a map or mask the render cannot read."""
    named = [n for n, p in iface.inputs.items() if p.get("metadata", {}).get("widget") == "filename" and params.get(n)]
    if not named:
        return
    st = np.concatenate([np.asarray(md.st, dtype=np.float64).reshape(-1, 2) for md in stage.meshes])
    for name in named:
        value = str(params[name])
        kind = params.get(f"{name}_type", iface.inputs.get(f"{name}_type", {}).get("default")) \
            if re.fullmatch(r"map\d+", name) else None
        for f in files_of(value, st):
            if not os.path.isfile(f):
                raise RugaError(f"--param {name}={value}: no such {'UDIM tile' if f != value else 'file'} {f}")
            n = image_channels(f)
            if n is None:
                raise RugaError(f"--param {name}={value}: {f} is not a readable image")
            if kind == "height" and n != 1 and n < 6:
                raise RugaError(f"--param {name}={value}: {f} has {n} channels; a height map has 1, or 6 (bump "
                                "slopes: tools/ruga b2r)")
            if kind == "normal" and n < 3:
                raise RugaError(f"--param {name}={value}: {f} has {n} channels; a normal map has 3 (RGB)")
