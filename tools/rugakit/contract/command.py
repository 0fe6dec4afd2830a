# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""What every ``ruga`` subcommand shares: its help format (every default shown) and how a subcommand module runs on
its own (``python -m rugakit.<wing>.<module>``): a RugaError as one line ``ruga <command>: error: ...`` and its
exit status, as ``tools/ruga <command>`` does."""

from __future__ import annotations

import argparse
import sys
from typing import Any, Callable

from ..site.errors import RugaError


class HelpFormatter(argparse.HelpFormatter):
    """Every option's default in ``--help`` (``(default: X)``), unless its help already names it or it has none
    worth showing (None, False, an empty list)."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        default = action.default
        if ("default" in text.lower() or default is None or default is False or default == argparse.SUPPRESS
                or default == [] or not action.option_strings):
            return text
        shown = " ".join(map(str, default)) if isinstance(default, (list, tuple)) else default
        return f"{text} (default: {shown})"


def module_main(command: str, build_parser_fn: Callable[[argparse.ArgumentParser], Any],
                run_fn: Callable[[argparse.Namespace], Any], argv: list[str] | None = None) -> int:
    """``python -m rugakit.<module>`` for a subcommand module: its parser and ``run``, a RugaError as one line
    ``ruga <command>: error: ...`` and its exit status (what ``tools/ruga <command>`` does too)."""
    p = argparse.ArgumentParser(prog=f"ruga {command}", formatter_class=HelpFormatter)
    build_parser_fn(p)
    try:
        return int(run_fn(p.parse_args(argv)) or 0)
    except RugaError as exc:
        print(f"ruga {command}: error: {exc}", file=sys.stderr)
        return exc.exit_code
