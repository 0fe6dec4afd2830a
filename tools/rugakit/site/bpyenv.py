# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""Access to the libraries embedded in PyPI ``bpy``: OSL (oslquery), OpenImageIO, USD (pxr), OpenColorIO.

The wheel carries its own Python packages in ``bpy/<ver>/python/lib/python3.11/site-packages``. They must
come FIRST on ``sys.path``: a PyPI OpenImageIO imported earlier breaks ``oslquery`` (pybind TypeDesc
mismatch between the two OpenImageIO builds). Importing ``bpy`` itself is not needed for pxr/OIIO/oslquery.
"""

from __future__ import annotations

import glob
import importlib.util
import os
import sys

from .errors import RugaError


def bpy_package_dir() -> str:
    """Directory of the installed ``bpy`` package, without importing it (importing costs ~0.5 s)."""
    spec = importlib.util.find_spec("bpy")
    if spec is None or not spec.submodule_search_locations:
        raise RugaError(
            "the Python module 'bpy' is not installed in this interpreter "
            f"({sys.executable}); run 'cmake -S . -B build' to create Ruga's environment"
        )
    return list(spec.submodule_search_locations)[0]


def bpy_site_packages() -> str:
    """The site-packages directory embedded in the bpy wheel (oslquery, OpenImageIO, pxr, MaterialX)."""
    hits = sorted(glob.glob(os.path.join(bpy_package_dir(), "*", "python", "lib", "python3*", "site-packages")))
    if not hits:
        raise RugaError(f"no embedded site-packages found under {bpy_package_dir()}")
    return hits[-1]


def ensure_bpy_site() -> str:
    """Put bpy's embedded site-packages first on ``sys.path`` (idempotent) and return it."""
    site = bpy_site_packages()
    if not sys.path or sys.path[0] != site:
        if site in sys.path:
            sys.path.remove(site)
        sys.path.insert(0, site)
    return site

