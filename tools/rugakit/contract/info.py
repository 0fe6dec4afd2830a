# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""``ruga info``: the interface of a compiled shader (an oslinfo analogue, from OSL's oslquery).

With a real ``oslinfo`` present (:mod:`rugakit.site.toolchain`: ``RUGA_OSLINFO``, the build's upstream OSL, or
PATH) ``ruga info`` reads the interface from ``oslinfo -v``'s text; otherwise (or with ``--embedded``) from the
OSL query library embedded in bpy (which :func:`query` uses by default, for the harness and generators). Both give the same records (tests/tools/test_upstream_osl.py tests it): floats are the shader's
float32 values, and a default that oslinfo calls unknown (an expression such as ``Pref = P``, evaluated at
shading time) is reported as zeros, the value oslquery stores for it.

``--json`` prints a list with one record per parameter::

    {"name": "rho", "type": "float", "default": 0.0003, "default_known": true, "output": false,
     "metadata": {"label": "Amplitude (rho)", "min": 0.0, ...}}

followed by nothing else, so scripts and tests can ``json.loads`` it. The shader's own metadata (``help``)
is printed in the text form and available from :func:`query` as ``shader_metadata``. ``default_known`` is
false where the default is an expression the shader evaluates (``bump_normal = N``): the .oso marks such
parameters ``%initexpr`` and oslinfo prints "Unknown default value"; ``default`` then holds zeros.
"""

from __future__ import annotations

import argparse
import json
import re
import struct
import subprocess
import sys
from typing import Any

from ..site.bpyenv import ensure_bpy_site
from ..site.errors import RugaError
from ..site.fdio import captured_fds
from ..site.paths import resolve_shader
from ..site.toolchain import find_tool


def _value(v: Any) -> Any:
    if isinstance(v, tuple):
        return [_value(x) for x in v]
    if isinstance(v, float) and v != v:
        return None
    return v


def _typename(p: Any) -> str:
    t = str(p.type)
    if p.isclosure:
        t = "closure " + t
    if p.isstruct:
        t = "struct " + (p.structname or t)
    return t


def _initexpr_parameters(path: str) -> set[str]:
    """Names of the parameters whose default is computed by init ops (the .oso's ``%initexpr`` hint on their
    ``param``/``oparam`` line; bpy's oslquery binding does not expose OSLQuery's ``validdefault``)."""
    names = set()
    with open(path, encoding="utf-8", errors="replace") as fh:
        for line in fh:
            if line.startswith(("param\t", "oparam\t")) and "%initexpr" in line:
                names.add(line.split("\t")[2])
    return names


def query(shader: str, prefer_oslinfo: bool = False) -> dict[str, Any]:
    """Return ``{"name", "type", "shader_metadata", "parameters": [...]}`` for a shader name or .oso path,
    from bpy's oslquery, or with ``prefer_oslinfo`` from a real oslinfo when there is one (the library's
    callers, the harness and the generators, keep to oslquery; ``ruga info`` prefers oslinfo)."""
    path = resolve_shader(shader)
    if prefer_oslinfo:
        oslinfo = find_tool("oslinfo")
        if oslinfo is not None:
            return query_oslinfo(path, oslinfo)

    ensure_bpy_site()
    import oslquery  # bpy's own library: on the path once site.bpyenv puts bpy's site first

    q = oslquery.OSLQuery()
    with captured_fds() as printed:
        ok = q.open(path)
    if not ok:
        detail = (q.geterror() or "").strip() or " ".join(l.replace("ERROR: ", "") for l in printed if "Failed" in l)
        raise RugaError(f"{path}: not a valid compiled OSL shader ({detail or 'unreadable'})")
    params = []
    computed = _initexpr_parameters(path)
    for p in q.parameters:
        params.append(
            {
                "name": p.name,
                "type": _typename(p),
                "default": _value(p.value),
                "default_known": p.name not in computed,
                "output": bool(p.isoutput),
                "metadata": {m.name: _value(m.value) for m in p.metadata},
            }
        )
    meta = {m.name: _value(m.value) for m in q.metadata}
    return {"name": q.shadername(), "type": q.shadertype(), "path": path, "shader_metadata": meta, "parameters": params}


_OSLINFO_SHADER_RE = re.compile(r'^(\w+) "([^"]*)"$')
_OSLINFO_PARAM_RE = re.compile(r'^    "([^"]+)" "(.+)"$')
_OSLINFO_META_RE = re.compile(r"^\t\tmetadata: (\S+) (\w+) = (.*)$")
_AGGREGATES = {"color": 3, "point": 3, "vector": 3, "normal": 3, "matrix": 16}


def _f32(x: float) -> float:
    """x rounded to float32 (what the .oso holds), as a Python float."""
    return struct.unpack("f", struct.pack("f", x))[0]


def _parse_oslinfo_value(text: str, typename: str) -> Any:
    """One value as oslinfo prints it: 0.5, 3, "text", or [ a b c ] for aggregates and arrays."""
    base = typename.split("[")[0]
    text = text.strip()
    if text.startswith('"'):
        if not text.endswith('"') or len(text) < 2:
            raise RugaError(f"oslinfo: unterminated string {text!r}")
        return text[1:-1].encode("latin-1", "backslashreplace").decode("unicode_escape")
    if text.startswith("["):
        inner = text.strip("[] ")
        if base == "string":
            return [s for s in re.findall(r'"((?:[^"\\]|\\.)*)"', inner)]
        return [_parse_oslinfo_value(t, base) for t in inner.split()]
    if base == "int":
        return int(text)
    return _f32(float(text))


def query_oslinfo(path: str, oslinfo: str) -> dict[str, Any]:
    """The same record as :func:`query`, from ``oslinfo -v PATH``'s text."""
    proc = subprocess.run([oslinfo, "-v", path], capture_output=True, text=True)
    lines = proc.stdout.splitlines()
    if proc.returncode != 0 or not lines or not _OSLINFO_SHADER_RE.match(lines[0]):
        detail = (proc.stderr or proc.stdout).strip().splitlines()
        raise RugaError(f"{path}: not a valid compiled OSL shader ({detail[0] if detail else 'unreadable'})")
    m = _OSLINFO_SHADER_RE.match(lines[0])
    info: dict[str, Any] = {"name": m.group(2), "type": m.group(1), "path": path, "shader_metadata": {},
                            "parameters": []}
    current: dict[str, Any] | None = None
    for line in lines[1:]:
        pm = _OSLINFO_PARAM_RE.match(line)
        if pm:
            t = pm.group(2)
            output = t.startswith("output ")
            t = t[len("output "):] if output else t
            current = {"name": pm.group(1), "type": t, "default": None, "default_known": True, "output": output,
                       "metadata": {}}
            info["parameters"].append(current)
            continue
        mm = _OSLINFO_META_RE.match(line)
        if mm:
            target = current["metadata"] if current is not None else info["shader_metadata"]
            target[mm.group(2)] = _parse_oslinfo_value(mm.group(3), mm.group(1))
            continue
        stripped = line.strip()
        if current is not None and stripped.startswith("Default value:"):
            value = _parse_oslinfo_value(stripped[len("Default value:"):], current["type"])
            if current["type"].startswith("string["):  # one line per element
                current["default"] = (current["default"] or []) + [value]
            else:
                current["default"] = value
        elif current is not None and stripped == "Unknown default value":
            base = current["type"].split("[")[0]
            n = _AGGREGATES.get(base, 1)
            zero: Any = 0 if base == "int" else ("" if base == "string" else 0.0)
            current["default"] = [0.0] * n if n > 1 else zero
            current["default_known"] = False
        elif stripped:
            raise RugaError(f"oslinfo {path}: unexpected line {line!r}")
    return info


def format_text(info: dict[str, Any]) -> str:
    """oslinfo -v style text."""
    lines = [f'{info["type"]} "{info["name"]}"    ({info["path"]})']
    for k, v in info["shader_metadata"].items():
        lines.append(f"    metadata: {k} = {json.dumps(v)}")
    for p in info["parameters"]:
        kind = "output " if p["output"] else ""
        lines.append(f'    "{p["name"]}" "{kind}{p["type"]}"')
        if p.get("default_known", True):
            lines.append(f"\t\tDefault value: {json.dumps(p['default'])}")
        else:
            lines.append("\t\tUnknown default value")
        for k, v in p["metadata"].items():
            lines.append(f"\t\tmetadata: {k} = {json.dumps(v)}")
    return "\n".join(lines)


def build_parser(p: argparse.ArgumentParser) -> argparse.ArgumentParser:
    p.description = "Print the parameters, outputs, types, defaults and metadata of a compiled shader."
    p.add_argument("shader", help="a shader built by the project (e.g. ruga_wrinkles) or the path of a .oso")
    p.add_argument("--json", action="store_true", help="machine-readable: a JSON list of parameter records")
    p.add_argument("--embedded", action="store_true",
                   help="read the shader with the OSL query library embedded in bpy even where oslinfo exists")
    return p


def run(args: argparse.Namespace) -> int:
    info = query(args.shader, prefer_oslinfo=not args.embedded)
    if args.json:
        json.dump(info["parameters"], sys.stdout, indent=1)
        sys.stdout.write("\n")
    else:
        print(format_text(info))
    return 0
