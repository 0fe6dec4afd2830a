# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""Commands of ``tools/ruga`` run in one kept process (rugakit.worker) instead of one process each: what the shader
tests' runner and ``ruga regress`` bake through, paying Python's and Blender's start-up once."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile

from ..site.paths import REPO_ROOT, RUGA_COMMAND, build_dir


class CommandWorker:
    """The caller's side of a worker process: :meth:`run` is ``subprocess.run(["tools/ruga", *argv])`` with its
    output captured, run in the kept process. A process that dies (a crash of Blender itself) answers its command
    with its exit status and the end of its output, and the next command starts a fresh one."""

    def __init__(self) -> None:
        self._proc: subprocess.Popen | None = None
        self._err = None  # the process's own stderr (what it prints between commands, or as it dies)

    def _start(self) -> subprocess.Popen:
        env = dict(os.environ, RUGA_BUILD_DIR=build_dir(),
                   PYTHONPATH=os.pathsep.join(filter(None, [os.path.join(REPO_ROOT, "tools"),
                                                            os.environ.get("PYTHONPATH")])))
        self._err = tempfile.TemporaryFile(mode="w+")
        return subprocess.Popen([sys.executable, "-m", "rugakit.worker"], stdin=subprocess.PIPE,
                                stdout=subprocess.PIPE, stderr=self._err, text=True, env=env)

    def run(self, argv: list[str], cwd: str | None = None) -> subprocess.CompletedProcess:
        """``tools/ruga ARGV`` in the kept process, in ``cwd`` (default this one's) and this process's environment
        as it is now."""
        if self._proc is None or self._proc.poll() is not None:
            self._proc = self._start()
        proc = self._proc
        try:
            proc.stdin.write(json.dumps({"argv": argv, "cwd": os.path.abspath(cwd or os.getcwd()),
                                         "env": dict(os.environ)}) + "\n")
            proc.stdin.flush()
            answer = proc.stdout.readline()
        except BrokenPipeError:
            answer = ""
        if not answer:  # the process died on this command
            code = proc.wait() or -1
            self._err.seek(0)
            err = self._err.read()
            self._proc = None
            return subprocess.CompletedProcess(argv, code, "", f"the ruga worker died: {err[-4000:]}")
        a = json.loads(answer)
        return subprocess.CompletedProcess(argv, a["returncode"], a["stdout"], a["stderr"])

    def close(self) -> None:
        if self._proc is not None and self._proc.poll() is None:
            self._proc.stdin.close()
            self._proc.wait()
        self._proc = None


#: the kept process the bakes of this process run in
_WORKER = CommandWorker()


def run_ruga(argv: list[str], cwd: str | None = None) -> subprocess.CompletedProcess:
    """``tools/ruga ARGV``, its output captured: a bake in the kept process (unless RUGA_WORKER=0, or with
    ``--scheduler``, whose cluster holds the renderers), any other command in a process of its own."""
    if argv[:1] == ["bake"] and "--scheduler" not in argv and os.environ.get("RUGA_WORKER") != "0":
        return _WORKER.run(argv, cwd)
    return subprocess.run([RUGA_COMMAND, *argv], capture_output=True, text=True, cwd=cwd)
