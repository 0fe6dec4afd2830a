# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""Headless OpenGL: the PyPI MaterialX wheel's GLSL renderer draws standard-library nodes off-screen (Xvfb and
Mesa's llvmpipe where no display is set; tools/install-gl-deps installs them), exactly, and the display helper
cleans up after itself and says clearly why it cannot start. Skipped, saying why, where no OpenGL can be had."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from clihelp import REPO
from rugakit.site.display import ruga_display, ruga_gl_missing
from rugakit.site.errors import RugaError

TOOLS = os.path.join(REPO, "tools")
GL_MISSING = ruga_gl_missing()
needs_gl = pytest.mark.skipif(GL_MISSING is not None, reason=f"no OpenGL here: {GL_MISSING}")


def _probe(*args: str) -> subprocess.CompletedProcess:
    # its own process: the PyPI MaterialX wheel, not bpy's (which this test process puts first on sys.path)
    env = dict(os.environ, PYTHONPATH=TOOLS)
    return subprocess.run([sys.executable, "-m", "rugakit.site.glsl", *args], capture_output=True, text=True,
                          env=env, timeout=120)


@needs_gl
def test_stdlib_ramps_render_exactly_headless():
    proc = _probe("--probe", "--size", "128")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    report = json.loads(proc.stdout)
    # every pixel centre of a float framebuffer holds the ramp's exact value, along u and along v
    assert report["ramplr_max_error"] == 0.0, report
    assert report["ramptb_max_error"] == 0.0, report
    if not os.environ.get("DISPLAY"):
        # Mesa's software rasteriser drew it (no GPU driver is loaded under Xvfb)
        assert any(d.endswith("swrast_dri.so") for d in report["dri_drivers"]), report


@needs_gl
def test_private_display_is_stopped(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    with ruga_display() as name:
        assert os.environ["DISPLAY"] == name
        number = name.lstrip(":")
        assert os.path.exists(f"/tmp/.X11-unix/X{number}")
    assert "DISPLAY" not in os.environ
    # the server is gone once the block ends (its socket with it)
    for _ in range(50):
        if not os.path.exists(f"/tmp/.X11-unix/X{number}"):
            break
        subprocess.run(["sleep", "0.1"], check=True)
    assert not os.path.exists(f"/tmp/.X11-unix/X{number}")


def test_missing_xvfb_is_a_clear_error(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.setenv("PATH", "/nonexistent")
    assert "install-gl-deps" in (ruga_gl_missing() or "")
    with pytest.raises(RugaError, match="no OpenGL display: .*Xvfb"):
        with ruga_display():
            pass


def test_probe_rejects_a_bad_size():
    proc = _probe("--probe", "--size", "0")
    assert proc.returncode == 2 and "--size" in proc.stderr


def test_install_script_names_its_packages():
    proc = subprocess.run([os.path.join(REPO, "tools", "install-gl-deps"), "--dry-run"], capture_output=True,
                          text=True, check=True)
    for pkg in ("xvfb", "libgl1-mesa-dri", "libglx-mesa0"):
        assert pkg in proc.stdout.split()
