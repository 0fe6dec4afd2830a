# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""Camera control for the commands that render through a camera (``render``, ``sweep``, ``contact``).

A scene's cameras are its named views: ``--camera NAME`` picks one (the prim's name or path; the first camera
on the stage by default). Ruga's scenes keep their views as ``UsdGeomCamera`` prims under ``/World/Cameras``
(rugakit.author.scenes), each with the frame it is meant for in its customData (``ruga:frame``), which a render
without ``--frame`` takes. ``--look-at EYE TARGET`` places a camera instead (Z up), ``--fov`` sets the
horizontal field of view, ``--ortho`` an orthographic width, and ``--crop`` renders a region of the frame.
"""

from __future__ import annotations

import argparse
import math
import sys
from typing import Any

from ..site.errors import RugaError


def add_camera_arguments(p: argparse.ArgumentParser) -> None:
    """The camera options, shared by every command that renders through a camera."""
    g = p.add_argument_group("camera")
    g.add_argument("--camera", metavar="NAME",
                   help="a camera of the scene by prim name or path: its named views (default: the first camera; "
                        "a view's own frame is used when --frame is not given)")
    g.add_argument("--look-at", nargs=2, metavar=("EYE", "TARGET"),
                   help="a camera at EYE looking at TARGET instead, each x,y,z in scene units, Z up")
    g.add_argument("--fov", type=float, metavar="DEG", help="horizontal field of view in degrees (perspective)")
    g.add_argument("--ortho", type=float, metavar="WIDTH", help="orthographic view this many scene units wide")
    g.add_argument("--crop", type=float, nargs=4, metavar=("X0", "Y0", "X1", "Y1"),
                   help="render only this region of the frame, fractions 0-1 from the top-left corner, at the "
                        "full frame's pixel scale (the image is the region)")


def _vec3(text: str, what: str) -> tuple[float, float, float]:
    try:
        v = tuple(float(x) for x in text.replace(",", " ").split())
    except ValueError:
        v = ()
    if len(v) != 3 or not all(math.isfinite(x) for x in v):
        raise RugaError(f"{what} {text}: expected x,y,z (three finite numbers)")
    return v  # type: ignore[return-value]


def check_camera_args(args: argparse.Namespace) -> None:
    """Refuse impossible camera options before anything renders (one line each)."""
    if args.fov is not None and not 0.0 < args.fov < 180.0:
        raise RugaError(f"--fov {args.fov:g}: a field of view is between 0 and 180 degrees")
    if args.ortho is not None and not (math.isfinite(args.ortho) and args.ortho > 0.0):
        raise RugaError(f"--ortho {args.ortho:g}: the width must be a positive number of scene units")
    if args.fov is not None and args.ortho is not None:
        raise RugaError("--fov and --ortho: a camera is perspective or orthographic, not both")
    if args.camera and args.look_at:
        raise RugaError(f"--camera {args.camera} and --look-at: pick a scene camera or place one, not both")
    if args.crop is not None:
        x0, y0, x1, y1 = args.crop
        if not (0.0 <= x0 < x1 <= 1.0 and 0.0 <= y0 < y1 <= 1.0):
            raise RugaError(f"--crop {' '.join(f'{c:g}' for c in args.crop)}: expected 0 <= X0 < X1 <= 1 and "
                            "0 <= Y0 < Y1 <= 1")
    if args.look_at:
        eye, target = (_vec3(t, "--look-at") for t in args.look_at)
        if eye == target:
            raise RugaError(f"--look-at {args.look_at[0]} {args.look_at[1]}: the eye and the target coincide")


def pick_camera(cameras: list[dict[str, Any]], name: str | None, scene: str) -> dict[str, Any] | None:
    """The camera named ``name`` (prim name or path), the first one without a name, None when there is none."""
    if not name:
        return cameras[0] if cameras else None
    for cam in cameras:
        if name in (cam["name"], cam["path"]):
            return cam
    known = ", ".join(c["name"] for c in cameras) or "none"
    raise RugaError(f"--camera {name}: {scene} has no camera of that name (cameras: {known})")


def view_frame(args: argparse.Namespace, stage: Any, scene: str) -> bool:
    """With ``--camera NAME`` and no ``--frame``, take the view's own frame (``ruga:frame``); return whether the
    frame changed (the stage must then be read again at it)."""
    if not getattr(args, "camera", None) or args.frame is not None:
        return False
    cam = pick_camera(stage.cameras, args.camera, scene)
    if cam is None or cam.get("frame") is None:
        return False
    args.frame = cam["frame"]
    print(f"ruga: note: camera {cam['name']} is meant for frame {args.frame:g}; rendering that frame "
          "(--frame overrides)", file=sys.stderr)
    return True


def apply_camera(session: Any, stage: Any, args: argparse.Namespace, width: int, height: int) -> None:
    """Set the session's camera from the options: a scene camera or a look-at, then field of view, ortho, crop."""
    if args.look_at:
        eye, target = (_vec3(t, "--look-at") for t in args.look_at)
        session.look_at(eye, target, width, height)
    else:
        session.set_camera(pick_camera(stage.cameras, args.camera, stage.path), width, height)
    session.frame_camera(args.fov, args.ortho, tuple(args.crop) if args.crop else None)
