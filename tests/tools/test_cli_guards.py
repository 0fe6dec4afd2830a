# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""What the CLI says before anything renders: values the parameters' metadata forbids are refused (one line, a
non-zero exit, nothing written), a parameter the chosen mode does not read is named once, a rest-pose frame is
called out with the frames that deform, and ``ruga presets`` lists every preset's mode."""

from __future__ import annotations

import os
import sys

import numpy as np
import pytest

from clihelp import REPO, SCENES, ruga

sys.path.insert(0, os.path.join(REPO, "tools"))
from rugakit.io.exr import read_exr  # noqa: E402
from rugakit.contract.presets import load_presets  # noqa: E402

PLANE = os.path.join(SCENES, "plane_uniaxial_compress.usda")
ELBOW = os.path.join(SCENES, "elbow.usda")


def _bake(tmp_path, *args, scene=PLANE):
    out = tmp_path / "h.exr"
    return ruga("bake", scene, "--shader", "ruga_wrinkles", "--res", "8", *args, "-o", f"height={out}"), out


@pytest.mark.parametrize("param, words", [
    ("response_model=physcal", ("response_model=physcal", "physical, artist")),
    ("rho=-1", ("rho=-1", "[0, 1]")),
    ("omega=1e9", ("omega=1e9", "100000")),
    ("bandwidth=nan", ("bandwidth=nan", "min and max")),
    ("fold_noise=perlin", ("fold_noise=perlin", "phasor, gabor")),
])
def test_metadata_is_enforced(tmp_path, param, words):
    proc, out = _bake(tmp_path, "--param", param)
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert proc.returncode == 1 and len(lines) == 1, proc.stderr
    assert all(w in lines[0] for w in words), lines[0]
    assert not out.exists() and os.listdir(tmp_path) == []


def test_no_param_check_passes_the_value_to_the_shader(tmp_path):
    proc, out = _bake(tmp_path, "--param", "response_model=physcal", "--no-param-check")
    assert proc.returncode == 0 and out.exists(), proc.stderr


def test_sweep_axes_are_checked(tmp_path):
    out = tmp_path / "s.png"
    proc = ruga("sweep", PLANE, "--x", "rho=0.0003,-2", "--y", "omega=100,250", "--bake", "-o", str(out))
    assert proc.returncode == 1 and "--x rho=-2" in proc.stderr, proc.stderr
    assert os.listdir(tmp_path) == []


def test_a_parameter_the_mode_does_not_read_is_named(tmp_path):
    proc, _ = _bake(tmp_path, "--param", "rho=0.001")
    assert proc.returncode == 0
    assert proc.stderr.count("reads rho only when response_model=artist, not physical") == 1, proc.stderr
    proc, _ = _bake(tmp_path, "--param", "rho=0.001", "--param", "response_model=artist")
    assert "has no effect" not in proc.stderr, proc.stderr
    # a switch that is off at 0: the domain distortion's scale is read only where the distortion is not 0
    micro = ("--shader", "ruga_microstructure")
    proc, _ = _bake(tmp_path, *micro, "--param", "distortion_scale=0.2")
    assert proc.returncode == 0
    assert proc.stderr.count("reads distortion_scale only when distortion is not 0, and it is 0.0") == 1, proc.stderr
    proc, _ = _bake(tmp_path, *micro, "--param", "distortion_scale=0.2", "--param", "distortion=0.3")
    assert "has no effect" not in proc.stderr, proc.stderr


def test_the_rest_frame_is_called_out(tmp_path):
    proc, out = _bake(tmp_path, scene=ELBOW)  # the start, frame 1, is the rest pose
    assert proc.returncode == 0 and out.exists()
    assert "frame 1 is the rest pose" in proc.stderr and "deform at frames 2-25 (--frame)" in proc.stderr, proc.stderr
    proc, _ = _bake(tmp_path, "--frame", "12", "--force", scene=ELBOW)
    assert "rest pose" not in proc.stderr, proc.stderr
    proc, _ = _bake(tmp_path, "--force", scene=os.path.join(SCENES, "plane_rigid.usda"))  # moved, not deformed
    assert "is the rest pose" in proc.stderr, proc.stderr


def test_the_rest_frames_of_a_sequence_are_called_out(tmp_path):
    """With --frames the warning is about the frames baked, not the start: the rest frame named where it is one
    of them, nothing said where none is."""
    def frames(spec):
        return ruga("bake", ELBOW, "--shader", "ruga_wrinkles", "--res", "8", "--frames", spec, "--force",
                    "-o", f"height={tmp_path}/h_####.exr")
    proc = frames("1:3")
    assert proc.returncode == 0, proc.stderr
    assert "1 of the 3 frames baked is the rest pose" in proc.stderr and "frame 1" in proc.stderr, proc.stderr
    proc = frames("10:11")
    assert proc.returncode == 0 and "rest pose" not in proc.stderr, proc.stderr


def test_presets_lists_every_preset_with_its_mode():
    presets = load_presets()
    proc = ruga("presets")
    assert proc.returncode == 0, proc.stderr
    rows = {ln.split()[0]: ln for ln in proc.stdout.splitlines() if ln and not ln.startswith(("`", " "))}
    assert set(rows) == set(presets)
    for name, p in presets.items():
        w = p["ruga_wrinkles"]
        assert f"{w.get('response_model', 'physical')}, {w.get('fold_noise', 'phasor')} folds" in rows[name], rows[name]


def test_presets_name_shows_values_and_what_the_mode_does_not_read():
    proc = ruga("presets", "skin")
    assert proc.returncode == 0, proc.stderr
    assert 'film_thickness = 0.0002' in proc.stdout and "ignored in this mode" not in proc.stdout
    idle = next(ln for ln in proc.stdout.splitlines() if "not read in this mode" in ln)
    assert all(k in idle for k in ("rho", "omega", "response_gamma", "compression_threshold"))
    for name in load_presets():  # no preset carries a value its mode ignores
        out = ruga("presets", name).stdout
        assert "ignored in this mode" not in out, out
    proc = ruga("presets", "skinn")
    assert proc.returncode == 1 and "unknown preset 'skinn'" in proc.stderr


@pytest.mark.parametrize("cmd", [
    ["bake", PLANE, "--shader", "ruga_wrinkles", "-o", "height={out}"],
    ["render", PLANE, "--shader", "ruga_wrinkles", "--output", "height", "-o", "{out}"],
    ["render", PLANE, "--beauty", "-o", "{png}"],
    ["sweep", PLANE, "--bake", "-o", "{png}"],
])
def test_a_missing_output_directory_is_refused_before_rendering(tmp_path, cmd):
    missing = tmp_path / "no" / "such"
    args = [a.format(out=missing / "h.exr", png=missing / "s.png") for a in cmd]
    proc = ruga(*args)
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert proc.returncode == 1 and len(lines) == 1 and "does not exist" in lines[0], proc.stderr
    assert os.listdir(tmp_path) == []


def test_res_is_w_or_w_h_everywhere(tmp_path):
    out = tmp_path / "r.exr"
    proc = ruga("render", PLANE, "--shader", "ruga_wrinkles", "--output", "height", "--res", "16", "--spp", "1",
                "-o", str(out))
    assert proc.returncode == 0 and out.exists(), proc.stderr
    proc = ruga("render", PLANE, "--shader", "ruga_wrinkles", "--output", "height", "--res", "16", "16", "16",
                "-o", str(out))
    assert proc.returncode == 1 and "expected W [H]" in proc.stderr, proc.stderr


@pytest.mark.parametrize("args, needle", [
    (["--micro", "--param", "micro.rho=1"], "shader ruga_microstructure has no parameter 'rho'"),
    (["--micro", "--param", "skin.rho=1"], "this render has no layer 'skin' (layers: ruga_wrinkles, ruga_microstructure)"),
    (["--micro", "--param", "nope=1"], "no layer of this render (ruga_wrinkles, ruga_microstructure) has a parameter 'nope'"),
    (["--param", "cell_density=100"], "shader ruga_wrinkles has no parameter 'cell_density'"),
    (["--micro", "--param", "micro.cell_density=-5"], "parameter cell_density must lie in"),
])
def test_layer_parameters_are_checked(tmp_path, args, needle):
    out = tmp_path / "b.png"
    proc = ruga("render", ELBOW, "--beauty", "--res", "8", *args, "-o", str(out))
    err = proc.stderr.strip().splitlines()
    assert proc.returncode == 1 and len(err) == 1 and needle in err[0], proc.stderr
    assert os.listdir(tmp_path) == []


def test_each_layer_of_a_beauty_render_is_tunable(tmp_path):
    """--param reaches the microstructure layer of `render --beauty --micro`, by name or as micro.NAME, and
    LAYER.NAME reaches that layer only: cell_density changes the picture, the same value for the wrinkles'
    (absent) parameter is refused above."""
    def beauty(name, *params):
        out = tmp_path / f"{name}.png"
        cmd = ["render", ELBOW, "--beauty", "--micro", "--camera", "inside_close", "--res", "48", "--spp", "1",
               "--no-denoise"]
        for p in params:
            cmd += ["--param", p]
        proc = ruga(*cmd, "-o", str(out))
        assert proc.returncode == 0, proc.stderr
        return read_exr(str(out.with_suffix(".exr")))

    base = beauty("base", "micro.cell_density=300")
    same = np.abs(beauty("plain", "cell_density=300") - base).max()  # the unqualified name reaches that layer
    changed = np.abs(beauty("dense", "micro.cell_density=3000") - base).max()
    assert same < 1e-6 < 1e-2 < changed, (same, changed)


@pytest.mark.parametrize("command", ["bake", "render", "sweep", "contact", "regress", "demo", "fit", "usdshade"])
def test_help_shows_every_default(command):
    """`ruga COMMAND --help` names the default of every option that has one."""
    import argparse
    import importlib

    from rugakit.cli import COMMANDS
    from rugakit.contract.command import HelpFormatter

    module = importlib.import_module(f"rugakit.{COMMANDS[command][0]}")
    p = argparse.ArgumentParser(prog=f"ruga {command}", formatter_class=HelpFormatter)
    module.build_parser(p)
    fmt = HelpFormatter(f"ruga {command}")
    for action in p._actions:
        if action.option_strings and action.default not in (None, False, [], argparse.SUPPRESS) and action.help:
            assert "default" in fmt._get_help_string(action).lower(), (command, action.option_strings)
    proc = ruga(command, "--help")
    assert proc.returncode == 0 and "default" in proc.stdout
    if command == "render":
        assert "default: 512)" in " ".join(proc.stdout.split())
