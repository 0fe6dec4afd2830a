# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""File-descriptor level capture of what the embedded C++ libraries print (OSL, OIIO, Blender).

Those libraries write to fd 1/2 directly, past ``sys.stdout``; the tools capture that text to turn it into
their own one-line messages, or hide Blender's banners.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import sys
import tempfile
from typing import Iterator


def _flush_c_stdio() -> None:
    try:
        ctypes.CDLL(None).fflush(None)
    except (OSError, AttributeError):
        pass


@contextlib.contextmanager
def captured_fds() -> Iterator[list[str]]:
    """Capture fd 1 and 2; the yielded list is filled with the captured lines when the block exits."""
    lines: list[str] = []
    sys.stdout.flush()
    sys.stderr.flush()
    saved = os.dup(1), os.dup(2)
    with tempfile.TemporaryFile(mode="w+b") as cap:
        os.dup2(cap.fileno(), 1)
        os.dup2(cap.fileno(), 2)
        try:
            yield lines
        finally:
            _flush_c_stdio()  # C libraries buffer stdio: flush into the capture, not after it
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            os.close(saved[0])
            os.close(saved[1])
            cap.seek(0)
            lines.extend(cap.read().decode("utf-8", "replace").splitlines())


@contextlib.contextmanager
def captured_streams() -> Iterator[dict[str, str]]:
    """Capture fd 1 and fd 2 apart (Python's own streams flushed into them); the yielded dict holds their text as
    ``stdout`` and ``stderr`` when the block exits."""
    out: dict[str, str] = {}
    sys.stdout.flush()
    sys.stderr.flush()
    saved = os.dup(1), os.dup(2)
    with tempfile.TemporaryFile(mode="w+b") as cap1, tempfile.TemporaryFile(mode="w+b") as cap2:
        os.dup2(cap1.fileno(), 1)
        os.dup2(cap2.fileno(), 2)
        try:
            yield out
        finally:
            sys.stdout.flush()
            sys.stderr.flush()
            _flush_c_stdio()
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            os.close(saved[0])
            os.close(saved[1])
            for name, cap in (("stdout", cap1), ("stderr", cap2)):
                cap.seek(0)
                out[name] = cap.read().decode("utf-8", "replace")


@contextlib.contextmanager
def silenced(quiet: bool = True) -> Iterator[None]:
    """Discard what the libraries print inside the block (when ``quiet``)."""
    if not quiet:
        yield
        return
    with captured_fds():
        yield
