# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""Running ``tools/ruga`` as a user would, from tests."""

from __future__ import annotations

import os
import subprocess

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
