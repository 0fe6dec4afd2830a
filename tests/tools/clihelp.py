# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""Running ``tools/ruga`` as a user would, from tests."""

from __future__ import annotations

import os
import subprocess

from rugakit.render.commands import CommandWorker

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
RUGA = os.path.join(REPO, "tools", "ruga")
DATA = os.path.join(os.path.dirname(os.path.abspath(__file__)), "data")
INCLUDE = os.path.join(REPO, "include")
SCENES = os.path.join(REPO, "scenes")


#: bakes run in one kept process (rugakit.worker), as the shader tests' do; RUGA_WORKER=0: one process each
_WORKER = CommandWorker()


def ruga(*args: str, cwd: str | None = None) -> subprocess.CompletedProcess:
    """Run ``tools/ruga ARGS``; return the completed process (text output). A bake runs in the kept process,
    with this process's environment and ``cwd``: the same answer as its own process, without the start-up."""
    if args[:1] == ("bake",) and "--scheduler" not in args and os.environ.get("RUGA_WORKER") != "0":
        return _WORKER.run(list(args), cwd)
    return subprocess.run([RUGA, *args], capture_output=True, text=True, cwd=cwd)


def compile_probe(tmp_path, name: str = "probe") -> str:
    """Compile tests/tools/data/<name>.osl into tmp_path; return the .oso path."""
    oso = os.path.join(str(tmp_path), f"{name}.oso")
    proc = ruga("oslc", "-I", INCLUDE, "-o", oso, os.path.join(DATA, f"{name}.osl"))
    assert proc.returncode == 0, proc.stderr
    return oso
