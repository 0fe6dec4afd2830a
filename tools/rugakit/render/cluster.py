# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""Work spread over a Dask cluster (``--scheduler ADDRESS`` of ``bake --frames``, ``sweep``, ``regress`` and ``fit``;
docs/cluster.md).

The head process connects to a running ``dask.distributed`` scheduler, submits plain functions of picklable data
and collects their results as they finish; it alone writes logs, resume state and the progress bar. Each task
runs in a worker process that keeps its renderer session between tasks and runs one task at a time
(process.run_task, under process.TASK_LOCK whatever ``--nthreads`` the worker was started with: a process's
Blender must not run two bakes at once). A task whose worker dies is retried on another one by the
scheduler (``distributed.scheduler.allowed-failures``); outputs are written atomically (atomic.py), and the head
removes the temporary files a killed worker may leave (:func:`remove_stale`).
"""

from __future__ import annotations

import glob
import logging
import os
from concurrent.futures import CancelledError
from typing import Any, Callable, Iterable, Iterator

from distributed import Client, as_completed

from ..site.errors import RugaError

#: Where rugakit lives: the scheduler (which unpickles the tasks) and the workers need it on their PYTHONPATH.
TOOLS_DIR = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
#: How long the head waits for the scheduler before it gives up (seconds).
CONNECT_TIMEOUT = 10.0


def connect(address: str) -> Client:
    """A client of the scheduler at ``address`` (``tcp://host:8786``), or a RugaError saying why not."""
    # the head reports what goes wrong itself, in one line: distributed's own tracebacks (a lost connection's
    # reconnection attempts) would bury it
    for name in ["distributed", *logging.root.manager.loggerDict]:
        if name.split(".")[0] in ("distributed", "tornado", "asyncio"):
            logging.getLogger(name).setLevel(logging.CRITICAL)
    try:
        return Client(address, timeout=CONNECT_TIMEOUT, set_as_default=False)
    except (OSError, TimeoutError, ValueError) as exc:
        raise RugaError(f"--scheduler {address}: cannot reach a Dask scheduler there ({exc}); start one with "
                        "'dask scheduler' and workers with 'dask worker ADDRESS --nthreads 1' (docs/cluster.md)") \
            from None


def map_unordered(client: Client, func: Callable[[Any], Any], tasks: list[Any]) -> Iterator[Any]:
    """``func(task)`` for every task on the cluster, yielded as each finishes (any order).

    A task that raises re-raises its exception here; a scheduler that goes away raises a RugaError. Tasks not
    yet yielded are cancelled when the caller stops early, so nothing runs on after the head has given up."""
    address = client.scheduler.address
    futures = client.map(func, tasks, pure=False)
    try:
        for future in as_completed(futures, loop=client.loop):
            try:
                yield future.result()
            except (ModuleNotFoundError, RuntimeError) as exc:
                if not _cannot_unpickle(exc):
                    raise
                raise RugaError(f"the Dask cluster at {address} cannot unpickle Ruga's tasks: start its scheduler "
                                f"and workers from this build with PYTHONPATH={TOOLS_DIR} (docs/cluster.md)") from None
            except (OSError, TimeoutError, CancelledError) as exc:
                why = getattr(exc, "reason", None) or type(exc).__name__
                raise RugaError(f"the Dask scheduler at {address} went away ({why}); what was finished is kept, "
                                "rerun to go on") from None
    finally:
        try:
            client.cancel([f for f in futures if not f.done()])
        except (OSError, TimeoutError, CancelledError):
            pass  # the scheduler is gone: nothing left to cancel


def _cannot_unpickle(exc: BaseException) -> bool:
    """Whether ``exc`` (or what caused it) says the scheduler or a worker could not import rugakit or unpickle
    the task graph: a cluster started without PYTHONPATH, or from another environment."""
    while exc is not None:
        text = str(exc)
        if "No module named 'rugakit'" in text or "deserialization of the task graph" in text:
            return True
        exc = exc.__cause__ or exc.__context__
    return False


class DaskPool:
    """``imap_unordered`` on a Dask cluster, the interface of :class:`fit_workers.Pool`: what every ``--scheduler`` uses
    (a context manager that closes its client)."""

    def __init__(self, address: str) -> None:
        self.client = connect(address)

    def __enter__(self) -> "DaskPool":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def imap_unordered(self, func: Callable[[Any], Any], tasks: list[Any]) -> Iterable[Any]:
        return map_unordered(self.client, func, tasks) if tasks else iter(())

    def close(self) -> None:
        self.client.close()


def remove_stale(paths: Iterable[str]) -> list[str]:
    """Remove the temporary files that atomic.atomic_output names for ``paths`` (``.NAME.*.tmp*`` beside each),
    which a worker killed while writing leaves behind; returns what was removed. Call it when no task that writes
    these paths is still running."""
    removed = []
    for path in paths:
        directory, name = os.path.split(os.path.abspath(path))
        for tmp in glob.glob(os.path.join(glob.escape(directory), "." + glob.escape(name) + ".*.tmp*")):
            try:
                os.unlink(tmp)
                removed.append(tmp)
            except FileNotFoundError:
                pass
    return removed
