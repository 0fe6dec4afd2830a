# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""Close (256 px, folds ~3 px apart... resolved) vs far (8 px: the whole 0.1 m patch in 8 pixels, 25 folds per
pixel row: unresolved) renders of plane_uniaxial_compress as a rough metal under a sun and no environment, for
three sun directions. Mean radiance over the image, far / close:
- with bump-to-roughness the folds' slopes move into the roughness and the ratio stays within 30% of 1;
- plain bump (roughness fixed at the base value) loses them and misses by more than 45%.
"""

from __future__ import annotations

import os
import subprocess

import numpy as np

from rugakit.io.exr import read_exr
from rugakit.site.paths import REPO_ROOT as REPO

RUGA = os.path.join(REPO, "tools", "ruga")
SUNS = ("0.45,0,-1", "0.3,0.2,-1", "0.8,0.3,-1")


def _mean(ctx, name, res, spp, sun, b2r):
    out = os.path.join(ctx.out_dir, f"{name}.png")
    cmd = [RUGA, "render", "plane_uniaxial_compress", "--beauty", "--res", str(res), str(res), "--spp", str(spp),
           "--param", "rho=0.0001", "--param", "base_roughness=0.2", "--material", "metallic=1",
           "--material", "base_color=0.9,0.9,0.9", "--material", "roughness=0.2", "--env-strength", "0",
           "--sun", sun, "--view", "Standard", "--no-denoise", "-o", out]
    if not b2r:
        cmd.append("--no-b2r")
    proc = subprocess.run(cmd, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    return float(read_exr(out[:-4] + ".exr").mean())


def check_appearance_holds_across_scale(ctx):
    for i, sun in enumerate(SUNS):
        ratios = {}
        for b2r in (True, False):
            close = _mean(ctx, f"close{i}_{b2r}", 256, 16, sun, b2r)
            far = _mean(ctx, f"far{i}_{b2r}", 8, 1024, sun, b2r)
            ratios[b2r] = far / close
        print(f"  sun {sun}: far/close mean radiance with b2r {ratios[True]:.3f}, plain bump {ratios[False]:.3f}")
        assert abs(ratios[True] - 1) < 0.3, f"sun {sun}: b2r far/close {ratios[True]:.3f} (tolerance 30%)"
        assert abs(ratios[False] - 1) > 0.45, f"sun {sun}: plain bump unexpectedly holds ({ratios[False]:.3f})"
        assert abs(ratios[True] - 1) < abs(ratios[False] - 1)
