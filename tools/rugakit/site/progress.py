# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""Progress of the long steps (frames, tiles, fit generations, demo figures, regression specs).

On a terminal it is a tqdm bar with the current step's label; where stderr is not a terminal (CI logs, pipes,
tests) each step is one line ``ruga <command>: [i/n] <label>``, which reads well in a log and can be grepped.
Messages printed during a loop go through :func:`note`, so they never break the bar.
"""

from __future__ import annotations

import sys
from typing import Callable, Iterable, Iterator, TypeVar

from tqdm import tqdm

T = TypeVar("T")


def _tty() -> bool:
    return bool(getattr(sys.stderr, "isatty", lambda: False)())


def note(command: str, msg: str) -> None:
    """One line ``ruga <command>: <msg>`` on stderr, above the bar if one is drawn."""
    tqdm.write(f"ruga {command}: {msg}", file=sys.stderr)


def track(items: Iterable[T], command: str, unit: str, label: Callable[[T], str] = str,
          total: int | None = None) -> Iterator[T]:
    """Yield ``items``, showing which one is being worked on and how many are left."""
    items = list(items) if total is None else items
    n = len(items) if total is None else total  # type: ignore[arg-type]
    if not _tty():
        for i, item in enumerate(items, 1):
            print(f"ruga {command}: [{i}/{n}] {label(item)}", file=sys.stderr, flush=True)
            yield item
        return
    with tqdm(items, total=n, desc=f"ruga {command}", unit=unit, file=sys.stderr, dynamic_ncols=True) as bar:
        for item in bar:
            bar.set_postfix_str(label(item), refresh=True)
            yield item
