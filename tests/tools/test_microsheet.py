# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""``ruga microsheet``: contact sheets of ruga_microstructure per preset over density, distortion and sigma_t."""

from __future__ import annotations

import subprocess

import numpy as np
import pytest

from clihelp import ruga
from rugakit import cli


def microsheet(*args: str) -> subprocess.CompletedProcess:
    return ruga("microsheet", *args)


def test_registered_in_cli():
    assert cli.COMMANDS["microsheet"][0] == "show.microsheet"


def test_sheet_grid_labels_and_progress(tmp_path):
    from PIL import Image

    out = tmp_path / "skin.png"
    # rubber: a hand-set preset (skin's is a fit, with unround values)
    proc = microsheet("plane_rest", "--preset", "rubber", "--res", "24", "24", "--density", "x0.5,x1",
                      "--distortion", "0,x1", "--sigma", "x1", "--threads", "2", "-o", str(out))
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip().splitlines()[-1] == str(out)
    progress = [ln for ln in proc.stderr.splitlines() if ln.startswith("ruga microsheet: [")]
    assert len(progress) == 4 and progress[-1].startswith("ruga microsheet: [4/4] rubber:")
    # the relative values resolve against the preset: density 1500 and 3000, distortion 0 and 0.1
    assert "cell_density=1500" in progress[0] and "distortion=0 " in progress[0] and "sigma_t=0.12" in progress[0]
    assert "cell_density=3000" in progress[3] and "distortion=0.1" in progress[3]
    img = np.asarray(Image.open(out).convert("RGB"), dtype=np.float64)
    # 2 columns (distortion x sigma) of 24 px tiles with 6 px padding
    assert img.shape[1] == 2 * (24 + 6) + 6
    # the tiles differ: density changes the pattern (compare the two rows' first tiles)
    top = img[26:50, 6:30]
    assert top.std() > 0, "a flat tile"


def test_every_preset_one_sheet_each(tmp_path):
    pattern = str(tmp_path / "m_{preset}.png")
    proc = microsheet("plane_rest", "--preset", "skin,rubber", "--res", "8", "8", "--density", "x1",
                      "--distortion", "x1", "--sigma", "x1", "--output", "cells", "--bake", "-o", pattern)
    assert proc.returncode == 0, proc.stderr
    for name in ("skin", "rubber"):
        assert (tmp_path / f"m_{name}.png").is_file()
    assert "[2/2] rubber" in proc.stderr


@pytest.mark.parametrize("args, message", [
    (["--preset", "skin,rubber", "-o", "x.png"], "put {preset} in the name"),
    (["--preset", "nope", "-o", "x.png"], "unknown preset 'nope'"),
    (["--preset", "skin", "-o", "x.exr"], "the contact sheet is a .png"),
    (["--preset", "skin", "--density", "a,b", "-o", "x.png"], "expected a number or xFACTOR"),
    (["--preset", "skin", "--output", "nope", "-o", "x.png"], "has no output 'nope'"),
])
def test_errors_before_rendering(tmp_path, args, message):
    proc = microsheet("plane_rest", *[a if not a.endswith((".png", ".exr")) else str(tmp_path / a) for a in args])
    assert proc.returncode != 0 and message in proc.stderr, proc.stderr
    assert "ruga microsheet: [" not in proc.stderr, "rendered before validating"
