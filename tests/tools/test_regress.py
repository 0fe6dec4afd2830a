# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""``ruga regress`` catches a changed shader output or reference, reports it as JUnit XML and an HTML page,
and regenerates only what failed."""

from __future__ import annotations

import os
import shutil
import sys
import xml.etree.ElementTree as ET

import numpy as np

from clihelp import REPO, ruga

sys.path.insert(0, os.path.join(REPO, "tools"))
from rugakit.io.exr import read_exr, write_exr  # noqa: E402
from rugakit.evaluate.regress import expand  # noqa: E402


def _copy(tmp_path, name, perturb=None):
    src = os.path.join(REPO, "tests", "regress", name)
    dst = tmp_path / "specs" / name
    shutil.copytree(src, dst)
    if perturb:
        toml = dst / "test.toml"
        toml.write_text(toml.read_text().replace('outputs = ["height"', f"params = {{ {perturb} }}\noutputs = [\"height\"", 1))
    return dst


def _regress(tmp_path, *specs, env_update=False, extra=()):
    out = tmp_path / "out"
    args = ["regress", *map(str, specs), "--out", str(out), *extra]
    if env_update:
        args.append("--update")
    return ruga(*args), out


def _junit(path) -> dict[str, str]:
    """The JUnit report parsed and checked against the schema CI systems read: a testsuites root whose counts
    add up over testsuite elements, each testcase with classname, name and time, a failure or error child
    with a message. Returns {case name: "ok" | "failure" | "error"}."""
    root = ET.parse(path).getroot()
    assert root.tag == "testsuites"
    cases, totals = {}, {"tests": 0, "failures": 0, "errors": 0}
    for suite in root:
        assert suite.tag == "testsuite" and suite.get("name")
        mine = list(suite)
        assert int(suite.get("tests")) == len(mine)
        for key in totals:
            totals[key] += int(suite.get(key))
        for tc in mine:
            assert tc.tag == "testcase" and tc.get("classname") and tc.get("name")
            float(tc.get("time"))
            kids = [k.tag for k in tc]
            assert kids in ([], ["failure"], ["error"]), kids
            if kids:
                assert tc[0].get("message"), "a failure without a message"
            cases[tc.get("name")] = kids[0] if kids else "ok"
        assert int(suite.get("failures")) == sum(k.find("failure") is not None for k in mine)
    assert {k: int(root.get(k)) for k in totals} == totals
    return cases


def test_passes_on_committed_references(tmp_path):
    proc, out = _regress(tmp_path, _copy(tmp_path, "wrinkles_plane"))
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "4 passed, 0 failed" in proc.stdout
    assert _junit(out / "junit.xml") == dict.fromkeys(
        ["plane.height", "plane.tension", "plane.roughness", "plane.bump_normal"], "ok")
    assert not (out / "report.html").exists()


def test_perturbed_reference_fails_with_junit_and_html(tmp_path):
    """A reference whose pixels moved by more than hardfail fails that comparison alone; the report names it,
    the JUnit XML carries the failure, and the HTML page shows result, reference and difference."""
    d = _copy(tmp_path, "wrinkles_plane")
    ref = read_exr(str(d / "ref" / "tension.exr"))
    ref[10:20, 10:20] += 0.5
    write_exr(str(d / "ref" / "tension.exr"), ref)
    proc, out = _regress(tmp_path, d)
    assert proc.returncode == 1, proc.stdout
    assert "FAIL wrinkles_plane: plane.tension" in proc.stderr and "idiff" in proc.stderr
    assert _junit(out / "junit.xml") == {"plane.height": "ok", "plane.tension": "failure",
                                         "plane.roughness": "ok", "plane.bump_normal": "ok"}
    html = (out / "report.html").read_text()
    for tag in ("new", "ref", "diff"):
        png = f"wrinkles_plane/plane.tension.{tag}.png"
        assert png in html and (out / png).is_file()


def test_perturbed_parameter_fails_only_what_changed(tmp_path):
    # the film 3% thicker: the height, roughness and bump change beyond tolerance; the tension map must not
    proc, out = _regress(tmp_path, _copy(tmp_path, "wrinkles_plane", "film_thickness = 0.000206"))
    assert proc.returncode == 1, proc.stdout
    cases = _junit(out / "junit.xml")
    assert cases["plane.height"] == "failure" and cases["plane.tension"] == "ok", cases


def test_update_regenerates_only_failing_references(tmp_path):
    d = _copy(tmp_path, "wrinkles_plane", "film_thickness = 0.000206")
    before = {f: (d / "ref" / f).read_bytes() for f in os.listdir(d / "ref")}
    proc, _ = _regress(tmp_path, d, env_update=True)
    assert proc.returncode == 0, proc.stdout
    after = {f: (d / "ref" / f).read_bytes() for f in os.listdir(d / "ref")}
    assert after["tension.exr"] == before["tension.exr"], "a passing reference was rewritten"
    assert after["height.exr"] != before["height.exr"], "the failing reference was not regenerated"
    assert _regress(tmp_path, d)[0].returncode == 0


def test_reference_variants(tmp_path):
    """A reference that no longer matches passes when a variant ref/NAME*.EXT beside it matches (a renderer
    update adds a variant instead of rewriting the reference), and still fails when no variant matches."""
    d = _copy(tmp_path, "wrinkles_plane", "film_thickness = 0.000206")
    assert _regress(tmp_path, d)[0].returncode == 1
    assert _regress(tmp_path, d, env_update=True)[0].returncode == 0
    shutil.copyfile(d / "ref" / "height.exr", d / "ref" / "height.bpy-next.exr")
    shutil.copyfile(os.path.join(REPO, "tests", "regress", "wrinkles_plane", "ref", "height.exr"), d / "ref" / "height.exr")
    proc, out = _regress(tmp_path, d)
    assert _junit(out / "junit.xml")["plane.height"] == "ok", proc.stdout
    # ...but a variant of another image does not rescue the height
    os.rename(d / "ref" / "height.bpy-next.exr", d / "ref" / "tension.bpy-next.exr")
    proc, out = _regress(tmp_path, d)
    assert proc.returncode == 1 and _junit(out / "junit.xml")["plane.height"] == "failure", proc.stdout


def test_folder_of_specs_and_a_spec_that_cannot_render(tmp_path):
    """A folder is searched one level down; a spec whose scene is missing is a JUnit error, the others run."""
    _copy(tmp_path, "wrinkles_plane")
    broken = _copy(tmp_path, "micro_plane")
    (broken / "patch_1cm.usda").unlink()
    proc, out = _regress(tmp_path, tmp_path / "specs")
    assert proc.returncode == 1, proc.stdout
    root = ET.parse(out / "junit.xml").getroot()
    assert [s.get("name") for s in root] == ["micro_plane", "wrinkles_plane"]
    assert _junit(out / "junit.xml")["render"] == "error"
    assert root.get("errors") == "1" and root.get("failures") == "0"
    assert "patch_1cm.usda" in (out / "report.html").read_text()


def test_bad_input_is_one_line_and_writes_nothing(tmp_path):
    d = _copy(tmp_path, "wrinkles_plane")
    (d / "test.toml").write_text("[[compare]\nimage = 1\n")
    for args, needle in (((str(d),), "not valid TOML"), ((str(tmp_path / "nope"),), "no such folder"),
                         ((str(tmp_path),), "no render specs"),
                         ((os.path.join(REPO, "tests", "regress", "wrinkles_plane"), "--junit", str(tmp_path / "no" / "j.xml")),
                          "does not exist")):
        proc, out = _regress(tmp_path / "x", *args)
        assert proc.returncode == 1, (args, proc.stdout)
        err = proc.stderr.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("ruga regress: error:") and needle in err[0], proc.stderr
        assert not out.exists(), f"{args}: wrote {out}"


def test_loop_entries_expand():
    """`each = [...]` stands for one entry per item, placeholders filled with the item's values and types."""
    got = expand([{"each": [{"case": "a", "mode": 0}, {"case": "b", "mode": 1}], "name": "{case}",
                   "params": {"mode": "{mode}", "label": "x{mode}"}, "outputs": ["h"]}, {"name": "plain"}])
    assert got == [{"name": "a", "params": {"mode": 0, "label": "x0"}, "outputs": ["h"]},
                   {"name": "b", "params": {"mode": 1, "label": "x1"}, "outputs": ["h"]}, {"name": "plain"}]
