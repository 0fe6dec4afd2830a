# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""An X display for OpenGL: MaterialX's GLSL renderer and texture baker open a GLX context on Linux, which needs
one even to draw off-screen.

Where ``$DISPLAY`` is set (a desktop, a GPU with its driver) that display is used as it is. Elsewhere a private
Xvfb server is started for the duration of a ``with ruga_display():`` block; Mesa then draws through its
software rasteriser (llvmpipe). ``tools/install-gl-deps`` installs Xvfb and Mesa from Debian's packages.
"""

from __future__ import annotations

import contextlib
import os
import select
import shutil
import subprocess
import tempfile
import time
from typing import Any, Iterator

from .errors import RugaError

#: the X server started where no display is set
XVFB = "Xvfb"
#: seconds to wait for Xvfb to report its display
XVFB_START_TIMEOUT = 20.0
#: libraries a GLX context needs (Debian 12 names: libgl1/libglx0 with Mesa's GLX vendor library)
GL_LIBRARIES = ("libGL.so.1", "libGLX_mesa.so.0")
#: where Debian installs them
LIBRARY_DIRS = ("/usr/lib/x86_64-linux-gnu", "/usr/lib/aarch64-linux-gnu", "/usr/lib64", "/usr/lib")


def ruga_gl_missing() -> str | None:
    """Why no OpenGL context can be had here, or None when one can (a display is set, or Xvfb and Mesa are
    installed)."""
    if os.environ.get("DISPLAY"):
        return None
    if shutil.which(XVFB) is None:
        return f"no $DISPLAY and no {XVFB} on PATH (run tools/install-gl-deps to install Xvfb and Mesa)"
    for lib in GL_LIBRARIES:
        if not any(os.path.exists(os.path.join(d, lib)) for d in LIBRARY_DIRS):
            return f"no {lib} (Mesa's OpenGL; run tools/install-gl-deps)"
    return None


def _read_display(proc: subprocess.Popen, fd: int, log: Any) -> str:
    """The display number Xvfb writes to ``fd`` once it accepts connections (``-displayfd``)."""
    deadline = time.monotonic() + XVFB_START_TIMEOUT
    text = b""
    while not text.endswith(b"\n"):
        left = deadline - time.monotonic()
        if left <= 0 or proc.poll() is not None:
            break
        ready, _, _ = select.select([fd], [], [], left)
        if ready:
            chunk = os.read(fd, 64)
            if not chunk:
                break
            text += chunk
    if not text.strip().isdigit():
        proc.kill()
        proc.wait()
        log.seek(0)
        err = log.read().decode(errors="replace").strip().splitlines()
        raise RugaError(f"{XVFB} did not start: {err[-1] if err else 'no display reported'}")
    return ":" + text.strip().decode()


@contextlib.contextmanager
def ruga_display() -> Iterator[str]:
    """Yield an X display name for GLX, with ``$DISPLAY`` set to it inside the block: the one already set, else
    a private Xvfb server (24-bit screen, no TCP), stopped when the block ends."""
    current = os.environ.get("DISPLAY")
    if current:
        yield current
        return
    reason = ruga_gl_missing()
    if reason:
        raise RugaError(f"no OpenGL display: {reason}")
    read_fd, write_fd = os.pipe()
    log = tempfile.TemporaryFile(prefix="ruga-xvfb-")  # the server's messages, read back only if it fails
    proc = subprocess.Popen([XVFB, "-displayfd", str(write_fd), "-screen", "0", "640x480x24", "-nolisten", "tcp",
                             "-noreset"], pass_fds=(write_fd,), stdin=subprocess.DEVNULL,
                            stdout=subprocess.DEVNULL, stderr=log)
    os.close(write_fd)
    try:
        name = _read_display(proc, read_fd, log)
        os.environ["DISPLAY"] = name
        yield name
    finally:
        os.close(read_fd)
        log.close()
        os.environ.pop("DISPLAY", None)
        if proc.poll() is None:
            proc.terminate()
            try:
                proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
