# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""Authored maps on a real face, made without sculpting: `ruga wrinklemap face --frame 7` (surprise, the direction
taken over the rest-of-face mask, B of ict_face_regions) and `--frame 30` (smile, over the periorbital mask, R),
then blended by ruga_wrinklemaps with direction "map" and the same masks. The regions are found independently of
the shader: the forehead from the rest positions (the probe shader's Pref bake: above the eyes, within 3.5 cm of
the midline), the eye corners from the painted mask, lateral of the eye (data/ict_face's facemask record)."""

from __future__ import annotations

import json
import os
import subprocess

import numpy as np

from rugakit.site.bpyenv import ensure_bpy_site

REGIONS = os.path.join("data", "ict_face", "ict_face_regions.1001.png")
RES = 128
FRAMES = (1, 4, 5, 6, 7, 8, 9, 10, 30)


def _setup(ctx):
    if "maps" in ctx.logs:
        return
    regions = os.path.join(ctx.repo, REGIONS)
    maps = {}
    for name, frame, channel in (("forehead", 7, 2), ("crows", 30, 0)):
        out = os.path.join(ctx.out_dir, f"{name}.tx")
        proc = subprocess.run([ctx.ruga, "wrinklemap", "face", "--frame", str(frame), "--res", "256", "--mask",
                               regions, "--mask-channel", str(channel), "-o", out], capture_output=True, text=True)
        assert proc.returncode == 0, proc.stderr
        maps[name] = out
    params = {"map1": maps["forehead"], "map1_direction": "map", "map1_mask": regions, "map1_mask_channel": 2,
              "map1_onset": 0.02, "map1_full": 0.1,
              "map2": maps["crows"], "map2_direction": "map", "map2_mask": regions, "map2_mask_channel": 0,
              "map2_onset": 0.02, "map2_full": 0.1}
    ctx.bake_frames("f", "face", ["weight1", "weight2", "height", "bump_normal", "coverage"], FRAMES, [RES], params)
    probe = ctx.compile(os.path.join("..", "..", "tools", "data", "probe.osl"), "cycles")
    ctx.bake("rest", "face", ["pref_out"], [RES], shader=probe)
    ctx.logs["maps"] = "made"


def _regions(ctx):
    ensure_bpy_site()
    import OpenImageIO as oiio
    from pxr import Sdf

    layer = Sdf.Layer.FindOrOpen(os.path.join(ctx.repo, "data", "ict_face", "ict_face_regions.usda"))
    eye = json.loads(layer.customLayerData["ruga:facemask"])["eye"]
    mask = oiio.ImageBuf(os.path.join(ctx.repo, REGIONS)).get_pixels(oiio.FLOAT)
    idx = np.minimum(((np.arange(RES) + 0.5) / RES * mask.shape[0]).astype(int), mask.shape[0] - 1)
    mask = mask[np.ix_(idx, idx)]
    p = ctx.images["rest.pref_out"]
    cov = ctx.images["f1.coverage"][..., 0] > 0
    forehead = cov & (p[..., 2] > eye["z"] + 0.02) & (np.abs(p[..., 0]) < 0.035) & (mask[..., 2] > 0.5)
    corner = cov & (mask[..., 0] > 0.5) & (p[..., 0] > eye["x"] + 0.3 * eye["width"])
    assert forehead.sum() > 200 and corner.sum() > 50, (forehead.sum(), corner.sum())
    return cov, forehead, corner


def check_forehead_answers_at_surprise_not_at_rest(ctx):
    _setup(ctx)
    cov, forehead, _ = _regions(ctx)
    w7, w1 = ctx.images["f7.weight1"][..., 0], ctx.images["f1.weight1"][..., 0]
    assert np.median(w7[forehead]) > 0.8 and (w7[forehead] > 0.8).mean() > 0.5, (np.median(w7[forehead]),
                                                                                  (w7[forehead] > 0.8).mean())
    assert w1[cov].max() < 0.05
    assert np.all(ctx.images["f1.height"][..., 0][cov] == 0.0)  # rest: exactly the base


def check_crows_feet_answer_at_the_smile_not_at_surprise(ctx):
    _setup(ctx)
    _, _, corner = _regions(ctx)
    w30, w7 = ctx.images["f30.weight2"][..., 0], ctx.images["f7.weight2"][..., 0]
    assert w30[corner].mean() > 0.5 and w7[corner].mean() < 0.05, (w30[corner].mean(), w7[corner].mean())


def check_smooth_in_time_and_finite(ctx):
    """Around the surprise key (frame 7; the expressions blend by smoothstep between keys) the forehead map's mean
    weight on the forehead rises to the key and falls after it, frame by frame, with no jump (under 0.5 a frame);
    every output finite on every frame."""
    _setup(ctx)
    _, forehead, _ = _regions(ctx)
    for f in FRAMES:
        for out in ("weight1", "weight2", "height", "bump_normal"):
            assert np.isfinite(ctx.images[f"f{f}.{out}"]).all(), (f, out)
    around = [f for f in FRAMES if 4 <= f <= 10]
    mean = np.array([ctx.images[f"f{f}.weight1"][..., 0][forehead].mean() for f in around])
    peak = around.index(7)
    steps = np.diff(mean)
    assert np.abs(steps).max() < 0.5, dict(zip(around, mean.round(3)))
    assert (steps[:peak] > -0.02).all() and (steps[peak:] < 0.02).all(), dict(zip(around, mean.round(3)))
