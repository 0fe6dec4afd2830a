# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""Colour management of beauty renders, and the colour-space tags of every EXR the tools write.

The OpenColorIO config is ``--ocio CONFIG``, else ``$OCIO`` (a studio's), else Blender's own; which one is used
is reported. The PNG is the display-referred image of the config's ``--display`` (default: its default display)
through ``--view``: AgX by default, else the config's first ACES view, else its default view; an unknown display
or view is an error naming the ones it has. The beauty EXR stays scene-linear and carries the Color Interop
Forum's ``colorInteropID`` of the config's ``scene_linear`` role (``lin_rec709_scene`` for Blender's) and, for
linear Rec.709, the OpenEXR standard ``chromaticities``; data EXRs (bakes, data renders) carry
``colorInteropID = "data"``, so no viewer converts them.
"""

from __future__ import annotations

import argparse
import glob
import os
import sys
from dataclasses import dataclass
from typing import Any

from ..site.bpyenv import bpy_package_dir, ensure_bpy_site
from ..site.errors import RugaError

#: Color Interop Forum identifiers of common scene-linear spaces, by the names and aliases configs give them
INTEROP_IDS = {"linear rec.709": "lin_rec709_scene", "lin_rec709": "lin_rec709_scene", "lin_srgb": "lin_rec709_scene",
               "acescg": "lin_ap1_scene", "lin_ap1": "lin_ap1_scene", "aces2065-1": "lin_ap0_scene",
               "lin_ap0": "lin_ap0_scene", "linear rec.2020": "lin_rec2020_scene", "lin_rec2020": "lin_rec2020_scene",
               "linear p3-d65": "lin_p3d65_scene", "lin_p3d65": "lin_p3d65_scene"}
#: OpenEXR ``chromaticities`` (red, green, blue, white CIE xy) of Rec.709 / sRGB primaries, D65 white
REC709_CHROMATICITIES = (0.64, 0.33, 0.30, 0.60, 0.15, 0.06, 0.3127, 0.3290)
#: the tags of a data EXR
DATA_TAGS: dict[str, Any] = {"colorInteropID": "data"}


@dataclass
class ColourSetup:
    """What a beauty render's colour management resolved to."""

    config: str  # the config file
    source: str  # where it came from: --ocio, $OCIO or Blender
    display: str
    view: str
    scene_linear: str  # the scene_linear role's colour space

    def exr_tags(self) -> dict[str, Any]:
        """The beauty EXR's colour tags."""
        ident = interop_id(self.scene_linear)
        tags: dict[str, Any] = {"colorInteropID": ident, "ruga:ocioConfig": os.path.basename(self.config),
                                "ruga:ocioView": f"{self.display} / {self.view}"}
        if ident == "lin_rec709_scene":
            tags["chromaticities"] = REC709_CHROMATICITIES
        return tags

    def describe(self) -> str:
        return (f"colour: OpenColorIO config {self.config} ({self.source}), display {self.display}, view "
                f"{self.view}; the EXR is scene-linear {self.scene_linear} ({interop_id(self.scene_linear)})")


def add_colour_arguments(p: argparse.ArgumentParser) -> None:
    """The colour options of beauty renders."""
    g = p.add_argument_group("colour (beauty)")
    g.add_argument("--ocio", metavar="CONFIG", help="OpenColorIO config for the PNG (default: $OCIO, else Blender's)")
    g.add_argument("--display", help="the config's display for the PNG (default: its default display)")
    g.add_argument("--view", help="the display's view transform (default: AgX, else the config's first ACES view, "
                                  "else its default view)")


def blender_config() -> str:
    """Blender's own OpenColorIO config (in the bpy wheel)."""
    hits = sorted(glob.glob(os.path.join(bpy_package_dir(), "*", "datafiles", "colormanagement", "config.ocio")))
    if not hits:
        raise RugaError(f"Blender's OpenColorIO config not found under {bpy_package_dir()}")
    return hits[-1]


def interop_id(colour_space: str) -> str:
    """The Color Interop Forum identifier of a scene-linear space by its name (or the name itself if unknown)."""
    return INTEROP_IDS.get(colour_space.strip().lower(), colour_space)


def _pick_view(views: list[str], default: str) -> str:
    if "AgX" in views:
        return "AgX"
    aces = [v for v in views if "ACES" in v.upper()]
    return aces[0] if aces else default


def resolve(args: argparse.Namespace) -> ColourSetup:
    """The config, display, view and scene-linear space a beauty render uses; refuse an unknown one (one line)."""
    ensure_bpy_site()
    import PyOpenColorIO as ocio  # bpy's own library: on the path once site.bpyenv puts bpy's site first

    if args.ocio:
        path, source = os.path.abspath(args.ocio), "--ocio"
    elif os.environ.get("OCIO"):
        path, source = os.environ["OCIO"], "$OCIO"
    else:
        path, source = blender_config(), "Blender's"
    if not os.path.isfile(path):
        raise RugaError(f"{'--ocio' if args.ocio else '$OCIO'} {path}: no such OpenColorIO config")
    try:
        cfg = ocio.Config.CreateFromFile(path)
    except ocio.Exception as exc:
        raise RugaError(f"{path}: not a valid OpenColorIO config ({str(exc).splitlines()[0]})") from None
    displays = list(cfg.getDisplays())
    display = args.display or cfg.getDefaultDisplay()
    if display not in displays:
        raise RugaError(f"--display {display}: {path} has no such display (displays: {', '.join(displays)})")
    views = list(cfg.getViews(display))
    view = args.view or _pick_view(views, cfg.getDefaultView(display))
    if view not in views:
        raise RugaError(f"--view {view}: display {display} of {path} has no such view (views: {', '.join(views)})")
    linear = cfg.getColorSpace("scene_linear")
    return ColourSetup(path, source, display, view, linear.getName() if linear else "scene_linear")


def use_config(setup: ColourSetup) -> None:
    """Make Blender read ``setup``'s config: ``$OCIO``, before bpy is first imported (Blender reads it then)."""
    if setup.source == "--ocio":
        if "bpy" in sys.modules and os.environ.get("OCIO") != setup.config:
            raise RugaError("--ocio must be chosen before the renderer starts")
        os.environ["OCIO"] = setup.config
