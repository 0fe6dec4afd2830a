# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""The regression suite catches a changed shader output, reports it, and regenerates only what failed."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys

from clihelp import REPO

RUNNER = os.path.join(REPO, "tests", "runner.py")


def _copy(tmp_path, name, perturb=None):
    src = os.path.join(REPO, "tests", "regress", name)
    dst = tmp_path / "regress" / name
    shutil.copytree(src, dst)
    if perturb:
        toml = dst / "test.toml"
        toml.write_text(toml.read_text().replace('outputs = ["height"', f"params = {{ {perturb} }}\noutputs = [\"height\"", 1))
    return dst


def _run(path, **env):
    e = dict(os.environ, RUGA_TEST_OUT=str(path.parent.parent / "out"), **env)
    return subprocess.run([sys.executable, RUNNER, str(path)], capture_output=True, text=True, env=e)


def test_passes_on_committed_references(tmp_path):
    proc = _run(_copy(tmp_path, "wrinkles_plane"))
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "4 passed, 0 failed" in proc.stdout


def test_perturbed_parameter_fails_with_report(tmp_path):
    # the film 3% thicker: the height, roughness and bump change beyond tolerance; the tension map must not
    d = _copy(tmp_path, "wrinkles_plane", "film_thickness = 0.000206")
    proc = _run(d)
    assert proc.returncode == 1, proc.stdout
    assert "plane.height" in proc.stdout and "idiff" in proc.stdout
    assert "plane.tension vs" not in proc.stdout
    report = [ln.split("report: ", 1)[1] for ln in proc.stdout.splitlines() if "report: " in ln]
    assert report and os.path.isfile(report[0])
    html = open(report[0]).read()
    assert "plane.height.new.png" in html and "plane.height.diff.png" in html
    assert os.path.isfile(os.path.join(os.path.dirname(report[0]), "plane.height.diff.png"))


def test_update_regenerates_only_failing_references(tmp_path):
    d = _copy(tmp_path, "wrinkles_plane", "film_thickness = 0.000206")
    before = {f: (d / "ref" / f).read_bytes() for f in os.listdir(d / "ref")}
    proc = _run(d, RUGA_UPDATE_REFS="1")
    assert proc.returncode == 0, proc.stdout
    after = {f: (d / "ref" / f).read_bytes() for f in os.listdir(d / "ref")}
    assert after["tension.exr"] == before["tension.exr"], "a passing reference was rewritten"
    assert after["height.exr"] != before["height.exr"], "the failing reference was not regenerated"
    assert _run(d).returncode == 0


def test_reference_variants(tmp_path):
    """A reference that no longer matches passes when a variant ref/NAME*.EXT beside it matches (a renderer
    update adds a variant instead of rewriting the reference), and still fails when no variant matches."""
    d = _copy(tmp_path, "wrinkles_plane", "film_thickness = 0.000206")
    assert _run(d).returncode == 1
    # the perturbed output as an accepted variant of the height reference: only that comparison changes
    out = _run(d, RUGA_UPDATE_REFS="1")
    assert out.returncode == 0, out.stdout
    shutil.copyfile(d / "ref" / "height.exr", d / "ref" / "height.bpy-next.exr")
    shutil.copyfile(os.path.join(REPO, "tests", "regress", "wrinkles_plane", "ref", "height.exr"), d / "ref" / "height.exr")
    proc = _run(d)
    assert "plane.height vs" not in proc.stdout, proc.stdout
    # ...but a variant of another image does not rescue the height
    os.rename(d / "ref" / "height.bpy-next.exr", d / "ref" / "tension.bpy-next.exr")
    proc = _run(d)
    assert proc.returncode == 1 and "plane.height vs" in proc.stdout, proc.stdout


def test_loop_entries_expand():
    """`each = [...]` stands for one entry per item, placeholders filled with the item's values and types."""
    sys.path.insert(0, os.path.join(REPO, "tests"))
    from runner import expand

    got = expand([{"each": [{"case": "a", "mode": 0}, {"case": "b", "mode": 1}], "name": "{case}",
                   "params": {"mode": "{mode}", "label": "x{mode}"}, "outputs": ["h"]}, {"name": "plain"}])
    assert got == [{"name": "a", "params": {"mode": 0, "label": "x0"}, "outputs": ["h"]},
                   {"name": "b", "params": {"mode": 1, "label": "x1"}, "outputs": ["h"]}, {"name": "plain"}]
