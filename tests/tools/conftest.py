# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""Make ``rugakit`` (under <repo>/tools) and bpy's embedded ``pxr`` importable for the tool tests."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
TOOLS = REPO / "tools"
if str(TOOLS) not in sys.path:
    sys.path.insert(0, str(TOOLS))

from rugakit.site.bpyenv import ensure_bpy_site  # noqa: E402

ensure_bpy_site()


@pytest.fixture(scope="session")
def repo() -> Path:
    """The repository root."""
    return REPO
