# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""Upstream OSL beside the embedded one: ``ruga oslc`` and ``ruga info`` use the real oslc and
oslinfo when present, and ``info --json`` read through oslinfo equals the record read through bpy's oslquery
for every parameter, type, default and metadata.

Needs upstream OSL (``-DRUGA_OSL_UPSTREAM=ON``, or ``RUGA_OSLC``/``RUGA_OSLINFO`` in the environment); without
it the module is skipped, saying so. CI builds it, so there these tests run.
"""

from __future__ import annotations

import glob
import json
import os
import subprocess
import sys

import pytest

from clihelp import DATA, INCLUDE, REPO, ruga

sys.path.insert(0, os.path.join(REPO, "tools"))
from rugakit.site.paths import shader_build_dir  # noqa: E402
from rugakit.site.toolchain import find_tool, upstream_shader_dir, version  # noqa: E402

OSLC, OSLINFO = find_tool("oslc"), find_tool("oslinfo")
pytestmark = pytest.mark.skipif(not (OSLC and OSLINFO), reason="no upstream oslc/oslinfo (-DRUGA_OSL_UPSTREAM=ON)")
SHADERS = sorted(os.path.basename(p)[:-4] for p in glob.glob(os.path.join(REPO, "shaders", "*.osl")))


def _wrapper(tmp_path, real: str, name: str) -> tuple[str, str]:
    """A script that records its arguments in a log and then runs ``real`` with them."""
    log = tmp_path / f"{name}.log"
    script = tmp_path / name
    script.write_text(f'#!/bin/sh\nprintf "%s\\n" "$@" >> "{log}"\nexec "{real}" "$@"\n')
    script.chmod(0o755)
    return str(script), str(log)


def _run(env: dict[str, str], *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([os.path.join(REPO, "tools", "ruga"), *args], capture_output=True, text=True,
                          env={**os.environ, **env})


def test_ruga_oslc_runs_the_real_oslc_with_the_same_arguments(tmp_path):
    fake, log = _wrapper(tmp_path, OSLC, "oslc")
    out = tmp_path / "probe.oso"
    src = os.path.join(DATA, "probe.osl")
    proc = _run({"RUGA_OSLC": fake}, "oslc", "-Werror", f"-I{INCLUDE}", "-o", str(out), src)
    assert proc.returncode == 0, proc.stderr
    assert open(log).read().split("\n")[:-1] == ["-Werror", f"-I{INCLUDE}", "-o", str(out), src]
    assert f"# Compiled by oslc {version('oslc')}" in open(out).read(), "not written by the upstream oslc"
    # the real oslc's own diagnostics come through, with its exit status
    proc = _run({"RUGA_OSLC": fake}, "oslc", "-o", str(tmp_path / "bad.oso"), os.path.join(DATA, "syntax_error.osl"))
    assert proc.returncode != 0 and "syntax_error.osl" in proc.stdout + proc.stderr


def test_embedded_flag_bypasses_the_real_oslc(tmp_path):
    fake, log = _wrapper(tmp_path, OSLC, "oslc")
    out = tmp_path / "probe.oso"
    proc = _run({"RUGA_OSLC": fake}, "oslc", "--embedded", "-I", INCLUDE, "-o", str(out),
                os.path.join(DATA, "probe.osl"))
    assert proc.returncode == 0, proc.stderr
    assert not os.path.exists(log), "--embedded must not run the upstream oslc"
    assert out.stat().st_size > 0


def test_ruga_info_runs_oslinfo(tmp_path):
    fake, log = _wrapper(tmp_path, OSLINFO, "oslinfo")
    oso = tmp_path / "interface.oso"
    subprocess.run([OSLC, "-o", str(oso), os.path.join(DATA, "interface.osl")], check=True, capture_output=True)
    proc = _run({"RUGA_OSLINFO": fake}, "info", "--json", str(oso))
    assert proc.returncode == 0, proc.stderr
    assert open(log).read().split("\n")[:-1] == ["-v", str(oso)]
    proc = _run({"RUGA_OSLINFO": "/nonexistent/oslinfo"}, "info", str(oso))
    assert proc.returncode != 0 and "RUGA_OSLINFO=/nonexistent/oslinfo: not an executable file" in proc.stderr


def _both(path: str) -> tuple[list, list]:
    a = _run({}, "info", "--json", path)
    b = _run({}, "info", "--json", "--embedded", path)
    assert a.returncode == 0 and b.returncode == 0, a.stderr + b.stderr
    return json.loads(a.stdout), json.loads(b.stdout)


def _oso_files(tmp_path) -> list[str]:
    """Each project shader as compiled for Cycles (embedded oslc) and by the upstream oslc, and the interface
    probe (every type, array shape and metadata type; quotes, tabs and backslashes in strings)."""
    files = []
    for s in SHADERS:
        files.append(os.path.join(shader_build_dir(), f"{s}.oso"))
        up = upstream_shader_dir()
        if up:
            files.append(os.path.join(up, f"{s}.oso"))
    probe = tmp_path / "interface.oso"
    subprocess.run([OSLC, "-o", str(probe), os.path.join(DATA, "interface.osl")], check=True, capture_output=True)
    return files + [str(probe)]


def test_oslinfo_and_oslquery_agree_on_every_parameter(tmp_path):
    files = _oso_files(tmp_path)
    assert len(files) >= 2 * len(SHADERS), f"expected the Cycles and the upstream builds of {SHADERS}: {files}"
    for path in files:
        assert os.path.isfile(path), f"{path} not built"
        via_oslinfo, via_oslquery = _both(path)
        assert [p["name"] for p in via_oslinfo] == [p["name"] for p in via_oslquery], path
        for a, b in zip(via_oslinfo, via_oslquery):
            for key in ("type", "default", "output", "metadata"):
                assert a[key] == b[key], f"{os.path.basename(path)}.{a['name']}: {key} {a[key]!r} (oslinfo) != {b[key]!r} (oslquery)"
        assert via_oslinfo == via_oslquery


def test_interface_probe_values_are_the_source_values(tmp_path):
    """The probe's defaults as written in interface.osl (float32), so agreement is not agreement on garbage."""
    oso = tmp_path / "interface.oso"
    subprocess.run([OSLC, "-o", str(oso), os.path.join(DATA, "interface.osl")], check=True, capture_output=True)
    recs = {p["name"]: p for p in _both(str(oso))[0]}
    import numpy as np

    f32 = lambda x: float(np.float32(x))  # noqa: E731
    assert recs["f"]["default"] == f32(0.1) and recs["f"]["metadata"] == {"min": -1.5, "max": 1e6, "label": "F",
                                                                          "widget": "number"}
    assert recs["i"]["default"] == -7 and recs["i"]["metadata"]["options"] == "a|b|c"
    assert recs["s"]["default"] == 'say "hi"' and recs["s"]["metadata"]["help"] == "tab\there"
    assert recs["vec"]["default"] == [-1.0, 0.0, f32(1e-3)] and recs["vec"]["type"] == "vector"
    assert recs["m"]["default"] == [float(k) for k in range(1, 17)] and recs["m"]["type"] == "matrix"
    assert recs["sa"]["default"] == ["x", "y z"] and recs["sa"]["type"] == "string[2]"
    assert recs["ca"]["default"] == [1.0, 0.0, 0.0, 0.0, 1.0, 0.0] and recs["ca"]["type"] == "color[2]"
    assert recs["computed"]["default"] == [0.0, 0.0, 0.0] and recs["computed"]["metadata"] == {"lockgeom": 0}
    assert recs["out_c"]["output"] and recs["out_c"]["default"] == [1.0, 1.0, 1.0]
