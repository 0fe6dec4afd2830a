# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""A ``ruga`` command process kept for many commands, so a caller that runs many short bakes (the shader tests'
runner, ``ruga regress``) pays Python's and Blender's start-up once instead of once a bake.

``python -m rugakit.worker`` reads one JSON object per line on stdin, ``{"argv", "cwd", "env"}``: a command's
arguments as ``tools/ruga`` takes them (``["bake", "elbow", ...]``), the directory and environment it runs in; it
runs it as ``tools/ruga`` would (:func:`rugakit.cli.main`: every session
starts from Blender's factory settings, so one command leaves nothing to the next) and answers one JSON line on
stdout, ``{"returncode", "stdout", "stderr"}``: what the command printed at the file-descriptor level (Blender's
and OSL's own lines included). Its stdout carries nothing else; it exits at the end of its input. The caller's
side is rugakit.render.commands.CommandWorker.
"""

from __future__ import annotations

import json
import os
import sys
import traceback
from typing import Any

from .cli import main as ruga_main
from .site.fdio import captured_streams


def serve(commands: Any, reply: Any) -> None:
    """Run each command line of ``commands`` (JSON objects) and write its answer to ``reply``."""
    for line in commands:
        if not line.strip():
            continue
        command = json.loads(line)
        argv = command["argv"]
        os.chdir(command.get("cwd") or os.getcwd())
        if "env" in command:
            os.environ.clear()
            os.environ.update(command["env"])
        with captured_streams() as streams:
            try:
                code = int(ruga_main(argv) or 0)
            except SystemExit as exc:  # argparse: a usage error or --help
                code = exc.code if isinstance(exc.code, int) else 1
            except BaseException:  # a crash of the command is its answer, not the worker's end
                traceback.print_exc()
                code = 1
        reply.write(json.dumps({"returncode": code, **streams}) + "\n")
        reply.flush()


def main() -> int:
    """The worker: answers on a duplicate of its stdout, whose own descriptor each command's capture takes."""
    reply = os.fdopen(os.dup(1), "w")
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)  # what is printed between commands (Blender's exit lines) reaches no answer
    serve(sys.stdin, reply)
    return 0


if __name__ == "__main__":
    sys.exit(main())
