# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""``ruga lint``: the shipped shaders are valid RenderMan OSL patterns; a bad probe trips every rule."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from clihelp import INCLUDE, REPO, ruga

TOOLS = os.path.join(REPO, "tools")

BAD_PROBE = r"""
// Violates every RenderMan pattern rule the lint knows (one per line, see RULES in tools/rugakit/emit/lint.py).
surface bad_probe(
    float k = 5 [[ float min = 0, float max = 1 ]],                     // metadata-missing, range
    string mode = "c" [[ string label = "Mode", string help = "h", string page = "P", string widget = "popup",
                         string options = "a|b" ]],                     // enum-options (default not an option)
    string plain = "x" [[ string label = "L", string help = "h", string page = "P..Q", string widget = "number",
                          string options = "x|y" ]],                    // page-format, widget-type, enum-options
    float f = 0 [[ string label = "F", string help = "h", string page = "P", string widget = "slider" ]],  // widget-unknown
    point Pref = P,                                                     // primvar-binding (no lockgeom = 0)
    float hid = 0 [[ string label = "H", string help = "h", string page = "P", string widget = "null" ]],  // hidden-input
    float sl = 0.5 [[ string label = "S", string help = "h", string page = "P", string widget = "number",
                      float min = 0, float max = 1, float slidermin = 0, float slidermax = 1 ]],  // slider
    int flg = 0 [[ string label = "F", string help = "h", string page = "P", string widget = "checkBox",
                   int connectable = 2 ]],                              // flag-value, settings-connectable
    output closure color bsdf = 0,                                      // closure-param
    output point pout = 0,                                              // output-type
    output int iout = 0)                                                // output-type
{
    float hit = trace(P, N);                                            // unsupported-op
    float m = 0;
    getmessage("trace", "x", m);                                        // unsupported-op
    setmessage("x", m);                                                 // unsupported-op
    int r = raytype("camera");                                          // unsupported-op
    float a = surfacearea();                                            // unsupported-op
    color e = environment("x.tx", I);                                   // unsupported-op
    N = normalize(N + vector(k));                                       // global-write
    bsdf = diffuse(N) * k;                                              // closure-op
    Ci = bsdf;                                                          // closure-op, global-write
    pout = Ps;                                                          // global-unknown
    iout = backfacing() + r;                                            // orientation (warning)
}
"""

GOOD_PROBE = r"""
shader good_probe
    [[
#ifdef RUGA_RFM_NODEID
       int rfm_nodeid = RUGA_RFM_NODEID, string rfm_classification = RFM_CLASS,
#endif
       string help = "A clean pattern." ]]
(
    point Pref = P [[ int lockgeom = 0, string label = "Rest", string help = "h", string page = "Geometry",
                      string widget = "number" ]],
    float gain = 1 [[ string label = "Gain", string help = "h", string page = "Main.Sub", string widget = "number",
                      float min = 0, float max = 2, float slidermin = 0, float slidermax = 1, int slider = 1 ]],
    string mode = "a" [[ int connectable = 0, string label = "Mode", string help = "h", string page = "Main",
                         string widget = "popup", string options = "a|b" ]],
    int flag = 1 [[ int connectable = 0, string label = "Flag", string help = "h", string page = "Main",
                    string widget = "checkBox" ]],
    output float height = 0 [[ string label = "Height", string help = "h" ]],
    output normal bump = N [[ string label = "Bump", string help = "h" ]])
{
    height = gain * Pref[0] * (mode == "a" ? 1 : 2) * flag;
    bump = normalize(N);
}
"""


def lint(*args: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=TOOLS)
    return subprocess.run([sys.executable, "-m", "rugakit.emit.lint", *args], capture_output=True, text=True, env=env)


def _probe(tmp_path, name: str, text: str, *defines: str) -> str:
    src, oso = tmp_path / f"{name}.osl", tmp_path / f"{name}.oso"
    src.write_text(text)
    proc = ruga("oslc", "-I", INCLUDE, *[f"-D{d}" for d in defines], "-o", str(oso), str(src))
    assert proc.returncode == 0, proc.stderr
    return str(oso)


def test_shipped_shaders_are_renderman_patterns():
    """Every built shader passes the strict lint: no errors, no warnings (the rfm_nodeid note is allowed)."""
    proc = lint("--json", "--strict")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    report = json.loads(proc.stdout)
    names = {r["shader"] for r in report}
    assert {"ruga_wrinkles", "ruga_microstructure"} <= names
    for r in report:
        assert {f["severity"] for f in r["findings"]} <= {"note"}, r
        assert [f["rule"] for f in r["findings"]] == ["rfm-nodeid"]


def test_bad_probe_trips_every_rule(tmp_path):
    oso = _probe(tmp_path, "bad_probe", BAD_PROBE)
    proc = lint("--json", oso)
    assert proc.returncode == 1, proc.stdout + proc.stderr
    findings = json.loads(proc.stdout)[0]["findings"]
    rules = {f["rule"] for f in findings}
    from rugakit.emit.lint import RULES

    # every rule but the one about a present rfm_nodeid's value (the probe has none: test_rfm_nodeid_values)
    want = set(RULES) - {"rfm-nodeid-value"}
    assert rules == want, f"rules not triggered: {sorted(want - rules)}; unexpected: {sorted(rules - want)}"
    msgs = "\n".join(f"{f['rule']}: {f['message']} @ {f['where']}" for f in findings)
    for op in ("trace", "getmessage", "setmessage", "raytype", "surfacearea", "environment"):
        assert f"calls {op}()" in msgs
    assert "constructs the closure diffuse()" in msgs
    assert "writes the global N" in msgs and "uses the global Ps" in msgs
    assert "output 'pout' is point" in msgs and "output 'iout' is int" in msgs
    assert "default 'c' is not one of its options a|b" in msgs
    # ops are located in the source
    trace_line = BAD_PROBE.splitlines().index("    float hit = trace(P, N);                                            // unsupported-op") + 1
    assert any(f["where"].endswith(f"bad_probe.osl:{trace_line}") and "trace" in f["message"] for f in findings), msgs
    for name, rule in (("hid", "hidden-input"), ("sl", "slider"), ("flg", "flag-value"), ("flg", "settings-connectable"),
                       ("mode", "settings-connectable")):
        assert any(f["rule"] == rule and f["where"].endswith(f":{name}") for f in findings), (name, rule, msgs)
    text = lint(oso)
    assert text.returncode == 1 and "error(s)" in text.stdout


def test_good_probe_passes_strict(tmp_path):
    oso = _probe(tmp_path, "good_probe", GOOD_PROBE)
    proc = lint("--strict", oso)
    assert proc.returncode == 0, proc.stdout
    assert "0 error(s), 0 warning(s), 1 note(s)" in proc.stdout


def test_warning_fails_only_when_strict(tmp_path):
    text = GOOD_PROBE.replace("bump = normalize(N);", "bump = backfacing() ? -normalize(N) : normalize(N);")
    oso = _probe(tmp_path, "warn_probe", text.replace("good_probe", "warn_probe"))
    assert lint(oso).returncode == 0
    proc = lint("--strict", oso)
    assert proc.returncode == 1 and "backfacing" in proc.stdout


def test_rules_listing_and_bad_input(tmp_path):
    proc = lint("--rules")
    assert proc.returncode == 0 and "RMAN-OSL" in proc.stdout and "unsupported-op" in proc.stdout
    bad = tmp_path / "junk.oso"
    bad.write_text("not bytecode\n")
    proc = lint(str(bad))
    assert proc.returncode == 1 and "junk.oso" in proc.stderr and len(proc.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize("nodeid, cls, ok", [("1234567", '"rendernode/RenderMan/pattern"', True),
                                             ("0x12D687", '"rendernode/RenderMan/pattern/ruga"', True),
                                             ("0", '"rendernode/RenderMan/pattern"', False),
                                             ("1234567", '"rendernode/RenderMan/bxdf"', False)])
def test_rfm_nodeid_values(tmp_path, nodeid, cls, ok):
    oso = _probe(tmp_path, "good_probe", GOOD_PROBE, f"RUGA_RFM_NODEID={nodeid}", f"RFM_CLASS={cls}")
    proc = lint("--json", "--strict", oso)
    rules = [f["rule"] for f in json.loads(proc.stdout)[0]["findings"]]
    assert (proc.returncode == 0 and rules == []) if ok else (proc.returncode == 1 and rules == ["rfm-nodeid-value"]), \
        proc.stdout


# ------------------------------------------------------------------------- the conventions, checked independently
# RenderMan for Maya (rmanwiki.pixar.com/display/RFM24/Installing+Custom+Nodes: "Node IDs for Patterns are embedded
# in the metadata", int rfm_nodeid with rfm_classification "rendernode/RenderMan/pattern") and the OSL UI metadata
# RfM implements (github.com/AcademySoftwareFoundation/OpenShadingLanguage/discussions/1836): widget "null" hides a
# parameter, int connectable = 0 removes its port, int slider = 1 draws a slider. Read from the compiled interface
# (oslquery), not through rugakit.emit.lint.
SHADERS = ("ruga_wrinkles", "ruga_microstructure", "ruga_wrinklemaps")


def _interface(name: str) -> list:
    proc = ruga("info", "--json", name)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


@pytest.mark.parametrize("shader", SHADERS)
def test_shipped_metadata_follows_rfm_conventions(shader):
    params = {p["name"]: p for p in _interface(shader) if not p["output"]}
    # what the docs tell users to bind or connect is visible and connectable
    for name in ("Pref", "st", "base_height", "base_gradient"):
        md = params[name]["metadata"]
        assert md.get("widget") != "null" and md.get("connectable", 1) == 1, (shader, name, md)
    assert params["Pref"]["metadata"]["lockgeom"] == 0 and params["st"]["metadata"]["lockgeom"] == 0
    for name, p in params.items():
        md = p["metadata"]
        assert md.get("widget") != "null", (shader, name)
        if p["type"] == "int" or md.get("widget") in ("popup", "mapper"):
            assert md.get("connectable") == 0, f"{shader}.{name}: a setting without int connectable = 0"
        if p["type"] in ("float", "int") and "slidermin" in md and "slidermax" in md:
            assert md.get("slider") == 1, f"{shader}.{name}: slider range without int slider = 1"
    settings = [n for n, p in params.items() if p["metadata"].get("connectable") == 0]
    procedural = {"seed", "noise_space"} if "seed" in params else {"map1_type", "map1_direction", "weight_mode"}
    assert procedural | {"pref_space", "uv_source"} <= set(settings), settings


@pytest.mark.parametrize("shader", SHADERS)
def test_rfm_nodeid_define(tmp_path, shader):
    """What -DRUGA_RFM_NODEIDS makes CMake pass to oslc (-DRUGA_RFM_NODEID=<id>) puts the id in the metadata."""
    oso = tmp_path / f"{shader}.oso"
    proc = ruga("oslc", "-I", INCLUDE, "-DRUGA_RFM_NODEID=1234567", "-o", str(oso),
                os.path.join(REPO, "shaders", f"{shader}.osl"))
    assert proc.returncode == 0, proc.stderr
    code = ("import json, sys; sys.path.insert(0, sys.argv[1]); from rugakit.contract.info import query; "
            "print(json.dumps(query(sys.argv[2])['shader_metadata']))")
    out = subprocess.run([sys.executable, "-c", code, TOOLS, str(oso)], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    md = json.loads(out.stdout.strip().splitlines()[-1])
    assert md["rfm_nodeid"] == 1234567 and md["rfm_classification"] == "rendernode/RenderMan/pattern", md
    assert lint("--strict", str(oso)).returncode == 0


RFM_SCRIPT = """
cmake_minimum_required(VERSION 3.25)
list(APPEND CMAKE_MODULE_PATH "{cmake}")
set(RUGA_RFM_NODEIDS "{ids}")
include(RugaRfM)
ruga_rfm_nodeid_check("ruga_wrinkles;ruga_microstructure")
ruga_rfm_nodeid_defines(ruga_wrinkles w)
ruga_rfm_nodeid_defines(ruga_microstructure m)
message("w=[${{w}}] m=[${{m}}]")
"""


@pytest.mark.parametrize("ids, expect", [
    ("", "w=[] m=[]"),
    ("ruga_wrinkles=1234567", "w=[RUGA_RFM_NODEID=1234567] m=[]"),
    ("ruga_wrinkles=0x12D687;ruga_microstructure=1234568", "w=[RUGA_RFM_NODEID=1234567] m=[RUGA_RFM_NODEID=1234568]"),
    ("ruga_nosuch=1", "no shader 'ruga_nosuch'"),
    ("ruga_wrinkles", "is not shader=id"),
    ("ruga_wrinkles=12ab", "is not shader=id"),
    ("ruga_wrinkles=0", "outside Maya's node id range"),
    ("ruga_wrinkles=4294967296", "outside Maya's node id range"),
    ("ruga_wrinkles=5;ruga_microstructure=5", "repeats a shader or an id"),
])
def test_cmake_rfm_nodeids(tmp_path, ids, expect):
    """The configure-time option: each shader's define, and a clear error for every malformed value."""
    script = tmp_path / "rfm.cmake"
    script.write_text(RFM_SCRIPT.format(cmake=os.path.join(REPO, "cmake"), ids=ids))
    proc = subprocess.run(["cmake", "-P", str(script)], capture_output=True, text=True)
    out = proc.stdout + proc.stderr
    assert expect in " ".join(out.split()), out
    assert (proc.returncode == 0) == expect.startswith("w="), out
