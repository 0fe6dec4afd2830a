# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""The upstream OSL tools (``oslc``, ``oslinfo``, ``testshade``), when there are any.

Looked up in this order, per tool:

1. the environment: ``RUGA_OSLC``, ``RUGA_OSLINFO``, ``RUGA_TESTSHADE`` (a path; an empty value means "none",
   which forces the OSL embedded in bpy);
2. ``<build>/ruga-toolchain.json``, written by CMake when it built upstream OSL (``-DRUGA_OSL_UPSTREAM=ON``,
   cmake/RugaUpstreamOSL.cmake), which also names the folder of the shaders that OSL's oslc compiled;
3. ``PATH``.

None found means the tool is not present and ``ruga oslc`` / ``ruga info`` use the OSL embedded in bpy.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
from typing import Any

from .errors import RugaError
from .paths import build_dir

TOOLS = ("oslc", "oslinfo", "testshade")


def toolchain_file() -> str:
    """Path of the build's toolchain record (it may not exist)."""
    return os.path.join(build_dir(), "ruga-toolchain.json")


def _record() -> dict[str, Any]:
    path = toolchain_file()
    if not os.path.isfile(path):
        return {}
    try:
        with open(path, encoding="utf-8") as fh:
            data = json.load(fh)
    except (OSError, ValueError) as exc:
        raise RugaError(f"{path}: unreadable toolchain record ({exc}); re-run cmake") from exc
    return data if isinstance(data, dict) else {}


def find_tool(name: str) -> str | None:
    """The path of upstream ``oslc``/``oslinfo``/``testshade``, or None when there is none."""
    if name not in TOOLS:
        raise ValueError(name)
    env = f"RUGA_{name.upper()}"
    if env in os.environ:
        value = os.environ[env]
        if not value:
            return None
        if not (os.path.isfile(value) and os.access(value, os.X_OK)):
            raise RugaError(f"{env}={value}: not an executable file")
        return value
    recorded = _record().get(name)
    if recorded:
        if not os.path.isfile(recorded):
            raise RugaError(f"{toolchain_file()} names {recorded}, which no longer exists; re-run cmake "
                            "(the OSL build cache may have been removed)")
        return recorded
    return shutil.which(name)


def upstream_shader_dir() -> str | None:
    """Folder of the project's shaders compiled by the build's upstream oslc (None without one)."""
    return _record().get("shaders")


def version(tool: str) -> str:
    """The OSL version of an upstream tool, from its ``--help`` (oslc has no ``--version``)."""
    path = find_tool(tool)
    if path is None:
        raise RugaError(f"no upstream {tool} (see README: building with upstream OSL)")
    proc = subprocess.run([path, "--help"], capture_output=True, text=True)
    m = re.search(r"\b(\d+\.\d+\.\d+(?:\.\d+)?)\b", proc.stdout + proc.stderr)
    if not m:
        raise RugaError(f"{path} --help names no version")
    return m.group(1)
