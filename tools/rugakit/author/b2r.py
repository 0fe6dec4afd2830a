# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""``ruga b2r``: bake the slope moments of a height map into a mip-mapped, tiled texture (the baked half of
bump-to-roughness, Hery, Kass & Ling 2014).

Runs OpenImageIO's ``maketx --bumpslopes`` (from build/venv-oiio) on a one-channel height EXR (e.g. a
``ruga bake ... -o height=h.exr``). The texture has OpenImageIO's bumpslopes layout, six channels::

    0 h    1 dh/du    2 dh/dv    3 (dh/du)^2    4 (dh/dv)^2    5 dh/du * dh/dv

Conventions: derivatives are per UV unit (``--uvslopes_scale 1``, central differences), with u = s to the right
and v pointing DOWN the image (OIIO's texture t, i.e. v = 1 - st.t); heights are in the height map's units
(scene units for Ruga's bakes) times ``--scale``. Mip filtering averages the moments, so at any footprint
Cov[dh] = E[dh dh^T] - E[dh] E[dh]^T is the slope covariance the footprint did not resolve; the shaders read it
with ``ruga_moments_lookup`` (include/ruga/shading/maps.h).
"""

from __future__ import annotations

import argparse
import os
import subprocess
from typing import Any

from ..io.atomic import atomic_output
from ..site.errors import RugaError
from ..site.paths import oiio_tool


def build_parser(p: argparse.ArgumentParser) -> argparse.ArgumentParser:
    p.description = __doc__.splitlines()[0].split(": ", 1)[1]
    p.add_argument("height", help="one-channel height map (EXR, TIFF, ...)")
    p.add_argument("-o", dest="out", required=True, help="output texture (.tx / .exr, tiled and mip-mapped)")
    p.add_argument("--scale", type=float, default=1.0, help="height scale applied before differentiating")
    return p


def _first_error(proc: subprocess.CompletedProcess) -> str:
    """The most telling line of a failed OpenImageIO tool run."""
    lines = [ln.strip() for ln in (proc.stderr + "\n" + proc.stdout).splitlines() if ln.strip()]
    for ln in lines:
        if "rror" in ln and not ln.startswith(">"):
            return ln
    return lines[-1] if lines else f"exit status {proc.returncode}"


def make_moments(height: str, out: str, scale: float = 1.0, attributes: dict[str, Any] | None = None) -> None:
    """Write the bumpslopes texture of `height` to `out` (atomically), with extra metadata `attributes` (floats
    stay floats: texture lookups read them with gettextureinfo)."""
    if not os.path.isfile(height):
        raise RugaError(f"{height}: no such file")
    if os.path.getsize(height) == 0:
        raise RugaError(f"{height}: empty file")
    probe = subprocess.run([oiio_tool("oiiotool"), "--info", height], capture_output=True, text=True)
    if probe.returncode != 0:
        raise RugaError(f"{height}: not a readable image ({_first_error(probe)})")
    with atomic_output(out) as tmp:
        cmd = [oiio_tool("maketx"), "--bumpslopes", "--bumpformat", "height", "--slopefilter", "centraldiff",
               "--uvslopes_scale", "1", "--bumpscale", repr(float(scale)), "--wrap", "periodic",
               "--filter", "box", "-o", tmp, height]
        if attributes:  # a TIFF .tx cannot hold named metadata: a tiled, mip-mapped OpenEXR can (same reader)
            cmd[-3:-3] = ["--format", "openexr"]
        for k, v in (attributes or {}).items():
            cmd[-3:-3] = ["--attrib" if isinstance(v, (int, float)) else "--sattrib", k, str(v)]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            raise RugaError(f"{height}: maketx failed: {_first_error(proc)}")


def run(args: argparse.Namespace) -> int:
    make_moments(args.height, args.out, args.scale)
    print(args.out)
    return 0
