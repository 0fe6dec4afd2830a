# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""Write-then-rename output files, so a failed or interrupted run never leaves a half-written file."""

from __future__ import annotations

import contextlib
import os
import tempfile
from typing import Iterator

from ..site.errors import RugaError


@contextlib.contextmanager
def atomic_output(path: str, suffix: str | None = None) -> Iterator[str]:
    """Yield a temporary path in ``path``'s directory; on success rename it onto ``path``.

    On any exception the temporary file is removed and an existing ``path`` is left untouched.
    ``suffix`` defaults to ``path``'s extension, so writers that pick a format by extension work.
    """
    directory = os.path.dirname(os.path.abspath(path)) or "."
    if not os.path.isdir(directory):
        raise RugaError(f"{path}: cannot write: directory {directory} does not exist")
    if suffix is None:
        suffix = os.path.splitext(path)[1]
    try:
        fd, tmp = tempfile.mkstemp(prefix="." + os.path.basename(path) + ".", suffix=".tmp" + suffix, dir=directory)
    except OSError as exc:
        raise RugaError(f"{path}: cannot write: {exc.strerror}") from exc
    os.close(fd)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)  # mkstemp creates 0600; give the file the permissions open() would
    try:
        yield tmp
        if not os.path.exists(tmp) or os.path.getsize(tmp) == 0:
            raise RugaError(f"{path}: nothing was written")
        os.replace(tmp, path)
    except OSError as exc:
        raise RugaError(f"{path}: cannot write: {exc.strerror or exc}") from exc
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
