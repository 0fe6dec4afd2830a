# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""The one exception type the tools raise for user-facing problems.

A :class:`RugaError` is printed by the CLI as one line, ``ruga <command>: error: <message>``, and the
process exits with :attr:`RugaError.exit_code`. Messages name the file (or parameter) and the cause.
"""

from __future__ import annotations


class RugaError(Exception):
    """A problem with the user's input or environment, reported as one line and a non-zero exit."""

    def __init__(self, message: str, exit_code: int = 1) -> None:
        super().__init__(message)
        self.exit_code = exit_code
