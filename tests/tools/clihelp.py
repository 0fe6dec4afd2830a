# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""Running ``tools/ruga`` as a user would, from tests."""

from __future__ import annotations

import os
import subprocess

import numpy as np

from rugakit.io.usdmesh import read_stage
from rugakit.render.commands import run_ruga

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
RUGA = os.path.join(REPO, "tools", "ruga")
DATA = os.path.join(os.path.dirname(os.path.abspath(__file__)), "data")
INCLUDE = os.path.join(REPO, "include")
SCENES = os.path.join(REPO, "scenes")


def ruga(*args: str, cwd: str | None = None) -> subprocess.CompletedProcess:
    """Run ``tools/ruga ARGS``; return the completed process (text output). A bake runs in the kept process,
    with this process's environment and ``cwd``: the same answer as its own process, without the start-up."""
    return run_ruga(list(args), cwd)


def compile_probe(tmp_path, name: str = "probe") -> str:
    """Compile tests/tools/data/<name>.osl into tmp_path; return the .oso path."""
    oso = os.path.join(str(tmp_path), f"{name}.oso")
    proc = ruga("oslc", "-I", INCLUDE, "-o", oso, os.path.join(DATA, f"{name}.osl"))
    assert proc.returncode == 0, proc.stderr
    return oso


def painted_layer(scene: str, masks, path) -> str:
    """A layer over ``scene`` (its first mesh) at ``path`` holding vertex float primvars: ``masks(unit)`` gives
    {name: values per point} from the rest points in the unit square of their bounding box, (N, 3) in [0, 1]; values
    of shape (N, 2) are texture coordinates (``st`` overrides the UV map)."""
    md = read_stage(scene).meshes[0]
    lo, hi = md.rest.min(axis=0), md.rest.max(axis=0)
    values = masks((md.rest - lo) / np.maximum(hi - lo, 1e-30))
    parts = md.path.strip("/").split("/")
    text = f"#usda 1.0\n(\n    subLayers = [@{scene}@]\n)\n"
    for depth, prim in enumerate(parts):
        text += "    " * depth + f'over "{prim}"\n' + "    " * depth + "{\n"
    for name, v in values.items():
        if np.ndim(v) == 2:  # texture coordinates
            kind, items = "texCoord2f", ", ".join(f"({a:.6g}, {b:.6g})" for a, b in v)
        else:
            kind, items = "float", ", ".join(f"{x:.6g}" for x in v)
        text += "    " * len(parts) + f'{kind}[] primvars:{name} = [{items}] (interpolation = "vertex")\n'
    for depth in reversed(range(len(parts))):
        text += "    " * depth + "}\n"
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(text)
    return str(path)
