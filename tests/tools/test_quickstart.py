# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""The README's quickstart, followed literally on the built tree: its commands run as written, and the close-up
they end with shows wrinkles where the face compresses (and none at the rest pose)."""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys

import numpy as np

from clihelp import REPO

sys.path.insert(0, os.path.join(REPO, "tools"))
from rugakit.io.exr import read_exr  # noqa: E402
from rugakit.contract.presets import load_presets  # noqa: E402


def quickstart() -> list[list[str]]:
    """The commands of the README's Quickstart block, comments stripped."""
    text = open(os.path.join(REPO, "README.md"), encoding="utf-8").read()
    block = re.search(r"## Quickstart\s+```sh\n(.*?)```", text, re.S)
    assert block, "the README has no Quickstart code block"
    return [shlex.split(line, comments=True) for line in block.group(1).splitlines() if line.strip()]


def _run(cmd: list[str], cwd) -> subprocess.CompletedProcess:
    exe = os.path.join(REPO, cmd[0]) if cmd[0].startswith("tools/") else cmd[0]
    return subprocess.run([exe, *cmd[1:]], capture_output=True, text=True, cwd=cwd)


def test_quickstart_is_three_commands_ending_in_a_close_up():
    cmds = quickstart()
    assert len(cmds) == 3, cmds
    assert cmds[0][:3] == ["cmake", "--workflow", "--preset"]  # the set-up this test's build already did
    assert cmds[2][:3] == ["tools/ruga", "render", "face"] and "--camera" in cmds[2]


def test_quickstart_runs_and_its_close_up_shows_wrinkles(tmp_path):
    _, presets, render = quickstart()
    proc = _run(presets, tmp_path)
    assert proc.returncode == 0, proc.stderr
    for name in load_presets():
        assert re.search(rf"^{name}\s", proc.stdout, re.M), name
    proc = _run(render, tmp_path)
    assert proc.returncode == 0, proc.stderr
    out = tmp_path / render[render.index("-o") + 1]
    beauty = read_exr(str(out.with_suffix(".exr")))
    assert out.is_file() and beauty.shape[2] == 3 and np.isfinite(beauty).all()
    # the same framing as data: wrinkle_amount over the close-up, at the command's frame and at the rest pose
    data = [a for a in render if a != "--beauty"]
    data[data.index("-o") + 1] = "amount.exr"
    data += ["--output", "wrinkle_amount", "--res", "128"]
    amount = {}
    for frame, extra in (("view", []), ("rest", ["--frame", "1"])):
        proc = _run(data + extra, tmp_path)
        assert proc.returncode == 0, proc.stderr
        amount[frame] = read_exr(str(tmp_path / "amount.exr"))[..., 0]
    folded = (amount["view"] > 0.05).mean()
    assert folded > 0.05, f"only {folded:.1%} of the close-up folds"
    assert (amount["rest"] > 0.05).mean() < 0.002, "the rest pose folds"
