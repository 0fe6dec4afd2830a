# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""What one renderer process holds beside its Blender: the Ctrl-C flag every render checks, and the lock and cache
of the tasks a process pool or a cluster worker runs (bpy is one per process)."""

from __future__ import annotations

import signal
import threading
from typing import Any, Callable

_INTERRUPTED = False


#: Held by a task that uses this process's Blender (bpy is one per process): a cluster worker started with several
#: threads still runs one bake or fit evaluation at a time (rugakit.render.cluster).
TASK_LOCK = threading.Lock()
_TASK_HOLDERS: dict[str, tuple[str, Any]] = {}


def run_task(kind: str, setup: str, make: Callable[[], Any], work: Callable[[Any], Any]) -> Any:
    """``work(holder)`` as this process's one task at a time (TASK_LOCK), on its renderer holder of ``kind``
    (``make()``: a bake job's, a sweep's or a fit's session) for ``setup``, a key of what the holder depends on:
    kept for the next task of the same setup, made anew when the setup changes. The shared step of the tasks a
    process pool or a cluster worker runs (bake.bake_task, sweep.sweep_task, fit_workers.evaluate_task)."""
    with TASK_LOCK:
        held = _TASK_HOLDERS.get(kind)
        if held is None or held[0] != setup:
            held = _TASK_HOLDERS[kind] = (setup, make())
        return work(held[1])


def python_sigint() -> None:
    """Ctrl-C handling that survives Blender: Blender installs its own SIGINT handler, and a KeyboardInterrupt
    raised inside one of Cycles' Python callbacks is swallowed. So the handler only sets a flag, and every
    render or bake checks it when it returns (check_interrupt): a long run stops at its next step, and its
    atomic writes roll back. Only a main thread can install it: a session in a cluster worker's task thread
    leaves signals to the worker."""

    def handler(signum: int, frame: Any) -> None:
        global _INTERRUPTED
        _INTERRUPTED = True

    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, handler)


def check_interrupt() -> None:
    """Raise KeyboardInterrupt if Ctrl-C arrived since the last check."""
    if _INTERRUPTED:
        raise KeyboardInterrupt
