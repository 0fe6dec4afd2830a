# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""Where things are: the source tree, the build tree and the compiled shaders.

The build tree is ``$RUGA_BUILD_DIR`` if set, else ``<repo>/build`` (the directory every CMake preset and the
README's plain ``cmake -S . -B build`` use). ``tools/ruga`` works from any directory because every path here is
derived from this file's location, never from the current directory.
"""

from __future__ import annotations

import os

from .errors import RugaError

REPO_ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
#: the ``tools/ruga`` command (what a tool runs in a process of its own)
RUGA_COMMAND = os.path.join(REPO_ROOT, "tools", "ruga")
SHADER_SOURCE_DIR = os.path.join(REPO_ROOT, "shaders")
INCLUDE_DIR = os.path.join(REPO_ROOT, "include")
#: the real exemplars, the ICT face and the fit records the tools and the demo use (data/README.md)
DATA_DIR = os.path.join(REPO_ROOT, "data")
SCENES_DIR = os.path.join(REPO_ROOT, "scenes")
#: the token a file name holds for its UDIM tile number (Mari's convention: 1001 + u + 10 v)
UDIM_TOKEN = "<UDIM>"


def build_dir() -> str:
    """The build tree (``$RUGA_BUILD_DIR`` or ``<repo>/build``)."""
    return os.path.abspath(os.environ.get("RUGA_BUILD_DIR") or os.path.join(REPO_ROOT, "build"))


def shader_build_dir() -> str:
    """Directory of the compiled ``.oso`` files."""
    return os.path.join(build_dir(), "shaders")


def oiio_tool(name: str) -> str:
    """Path of an OpenImageIO command-line tool (maketx, oiiotool, idiff) from build/venv-oiio."""
    path = os.path.join(build_dir(), "venv-oiio", "bin", name)
    if not os.path.isfile(path):
        raise RugaError(f"{name} not found at {path}; run 'cmake -S . -B build' to create build/venv-oiio")
    return path


def available_shaders() -> list[str]:
    """Names of the shaders built by the project (``build/shaders/*.oso``)."""
    d = shader_build_dir()
    if not os.path.isdir(d):
        return []
    return sorted(f[:-4] for f in os.listdir(d) if f.endswith(".oso"))


def resolve_shader(name_or_path: str) -> str:
    """Map a shader name (``ruga_wrinkles``) or a path to a ``.oso`` file onto an existing ``.oso`` path."""
    if name_or_path.endswith(".oso") or os.sep in name_or_path:
        if not os.path.isfile(name_or_path):
            raise RugaError(f"{name_or_path}: no such compiled shader (.oso) file")
        return os.path.abspath(name_or_path)
    candidate = os.path.join(shader_build_dir(), name_or_path + ".oso")
    if os.path.isfile(candidate):
        return candidate
    known = available_shaders()
    hint = ", ".join(known) if known else "none built yet: run 'cmake --build build'"
    raise RugaError(f"unknown shader '{name_or_path}' (built shaders: {hint})")


def resolve_scene(name_or_path: str) -> str:
    """A scene path as given, or a bare name looked up in ``scenes/`` (``elbow`` -> ``scenes/elbow.usda``)."""
    if os.path.exists(name_or_path):
        return os.path.abspath(name_or_path)
    for cand in (os.path.join(SCENES_DIR, name_or_path), os.path.join(SCENES_DIR, name_or_path + ".usda")):
        if os.path.isfile(cand):
            return cand
    raise RugaError(f"{name_or_path}: no such scene file")
