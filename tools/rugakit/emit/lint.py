# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""``ruga lint``: checks compiled shaders (.oso) against the rules for RenderMan OSL *patterns*.

RenderMan (RIS, 24 and later) runs OSL shaders as pattern nodes whose outputs feed Bxdf inputs (PxrSurface)
and other patterns; it does not run OSL closures. Every rule below is checked on what the compiler wrote
(the .oso text: symbols, their read/write ranges and the op stream) and on the interface oslquery reports,
so it holds for any shader, including parameters added later. Each rule names its source:

- [RMAN-OSL] RenderMan "OSL Patterns", Known Limitations (rmanwiki.pixar.com/display/REN24/OSL+Patterns;
  the RenderMan 22 page lists ``trace`` as well): not supported are material closures, environment,
  pointcloud_search/get/write, setmessage, getmessage, surfacearea, raytype; "OSL shaders using incomplete
  or unsupported features can cause the program to terminate"; OSL patterns "do not support material
  closures", their results feed Bxdfs and Displace shaders.
- [OSL-SPEC] the OSL language specification: shader globals (``Ps`` exists only for light shaders, ``Ci``
  is the closure result), the ``lockgeom = 0`` primvar binding, and the metadata vocabulary (``label``,
  ``help``, ``page``, ``widget`` in number|string|boolean|checkBox|popup|mapper|filename|null, ``options``,
  ``min``/``max``/``slidermin``/``slidermax``).
- [RFM] RenderMan for Maya builds a node's Attribute Editor from that metadata (pages become frames,
  popup/mapper become option menus) and registers a node type only with a ``rfm_nodeid`` shader metadata
  (an int; PxrLayer's example pairs it with ``rfm_classification = "rendernode/RenderMan/pattern"``:
  rmanwiki.pixar.com/display/RFM24/Installing+Custom+Nodes). IDs are assigned by Autodesk per studio, so
  Ruga cannot ship one: its absence is a note; a studio sets one with ``-DRUGA_RFM_NODEIDS`` (cmake/RugaRfM.cmake).
  The UI conventions RfM implements (OSL metadata proposal by RfM's developer,
  github.com/AcademySoftwareFoundation/OpenShadingLanguage/discussions/1836): ``widget "null"`` makes a
  parameter invisible, ``int connectable = 0`` removes its connection port (settings), a number shows a
  slider only with ``int slider = 1`` (between ``slidermin`` and ``slidermax``).
- [PXRSURFACE] PxrSurface's connectable inputs are float, color, normal (bumpNormal) and vector parameters:
  a pattern output of another type (point, int, string, matrix) has nothing to connect to.
- [RUGA] Ruga's own policy for portable patterns (also run in Cycles and Arnold): outputs depend only on
  the inputs and the shading point.

Severities: ``error`` fails the lint, ``warning`` fails only with ``--strict``, ``note`` never fails.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import sys
from dataclasses import asdict, dataclass, field
from typing import Any, Callable

from ..contract.command import module_main
from ..contract.info import query
from ..site.errors import RugaError
from ..site.paths import available_shaders

#: rule id -> (severity, source tag, one-line statement)
RULES: dict[str, tuple[str, str, str]] = {
    "shader-type": ("error", "RMAN-OSL", "a pattern is a generic 'shader', not surface/displacement/volume/light"),
    "closure-param": ("error", "RMAN-OSL", "no closure parameters or outputs"),
    "closure-op": ("error", "RMAN-OSL", "no closure construction and no use of Ci"),
    "unsupported-op": ("error", "RMAN-OSL", "no call RenderMan does not support in patterns"),
    "global-unknown": ("error", "OSL-SPEC", "only the shader globals a pattern has (P I N Ng u v dPdu dPdv time dtime dPdtime)"),
    "global-write": ("error", "RMAN-OSL", "a pattern writes no shader global (P, N, I, ...): results leave through outputs"),
    "orientation": ("warning", "RUGA", "no backfacing(): PxrSurface handles two-sidedness, outputs should follow N"),
    "metadata-missing": ("error", "RFM", "every input has label, help, page and widget; every output label and help"),
    "shader-help": ("error", "RFM", "the shader has a 'help' metadata (the node's description)"),
    "widget-unknown": ("error", "OSL-SPEC", "widget is one of the OSL spec's widget names"),
    "widget-type": ("error", "OSL-SPEC", "the widget suits the parameter type"),
    "enum-options": ("error", "OSL-SPEC", "enumerated strings use widget popup (or mapper) with options containing the default"),
    "range": ("error", "OSL-SPEC", "numeric defaults lie in [min, max], slidermin <= slidermax inside [min, max]"),
    "page-format": ("error", "RFM", "pages are non-empty, dot-separated names"),
    "output-type": ("error", "PXRSURFACE", "outputs are float, color, normal or vector (PxrSurface input types)"),
    "primvar-binding": ("error", "OSL-SPEC", "primvar-bound inputs (Pref, __Pref, st, s, t) are declared lockgeom = 0"),
    "rfm-nodeid": ("note", "RFM", "RenderMan for Maya registers the node with a studio-assigned rfm_nodeid"),
    "rfm-nodeid-value": ("error", "RFM", "an rfm_nodeid is an int in 1..0xFFFFFFFF with rfm_classification "
                                         "rendernode/RenderMan/pattern"),
    "hidden-input": ("error", "RFM", "no input is hidden with widget null: every input can be set or connected"),
    "settings-connectable": ("error", "RFM", "int and enumerated (popup/mapper) inputs are settings: int connectable = 0"),
    "slider": ("error", "RFM", "a float or int with slidermin/slidermax declares int slider = 1"),
    "flag-value": ("error", "RFM", "connectable and slider are int 0 or 1"),
}

#: Ops RenderMan documents as unsupported in OSL patterns ([RMAN-OSL]); trace is on the RenderMan 22 list.
UNSUPPORTED_OPS = {
    "trace": "trace() (listed unsupported in RenderMan 22; Ruga patterns never trace rays)",
    "environment": "environment()",
    "pointcloud_search": "pointcloud_search()",
    "pointcloud_get": "pointcloud_get()",
    "pointcloud_write": "pointcloud_write()",
    "setmessage": "setmessage()",
    "getmessage": "getmessage()",
    "surfacearea": "surfacearea()",
    "raytype": "raytype()",
}
#: Globals a pattern may read ([OSL-SPEC] shader globals minus Ps (light shaders) and Ci (closure result)).
PATTERN_GLOBALS = {"P", "I", "N", "Ng", "u", "v", "dPdu", "dPdv", "time", "dtime", "dPdtime"}
#: The OSL spec's widget names ([OSL-SPEC] "Shader metadata").
WIDGETS = {"number", "string", "boolean", "checkBox", "popup", "mapper", "filename", "null"}
#: Output types PxrSurface can take ([PXRSURFACE]).
OUTPUT_TYPES = {"float", "color", "normal", "vector"}
#: Inputs bound from primvars by name.
PRIMVAR_INPUTS = {"Pref", "__Pref", "st", "s", "t"}
NUMERIC = {"float", "int", "color", "point", "vector", "normal"}
_NEVER = 2147483647
_SHADER_TYPES = ("shader", "surface", "displacement", "volume", "light")


@dataclass
class Finding:
    rule: str
    severity: str
    message: str
    where: str = ""
    source: str = ""


@dataclass
class OsoSymbol:
    kind: str  # param oparam global local temp const
    type: str
    name: str
    written: bool
    read: bool


@dataclass
class OsoOp:
    op: str
    args: list[str]
    file: str
    line: int


@dataclass
class Oso:
    """The parts of a .oso file the lint needs (a text format: header, one line per symbol, the op stream)."""

    path: str
    shadertype: str = ""
    name: str = ""
    symbols: list[OsoSymbol] = field(default_factory=list)
    ops: list[OsoOp] = field(default_factory=list)
    consts: dict[str, str] = field(default_factory=dict)
    #: string and string-array constants: symbol -> its values ("a" -> ["a"], {"a", "b"} -> ["a", "b"])
    string_consts: dict[str, list[str]] = field(default_factory=dict)


def _range(hints: str, key: str) -> tuple[int, int]:
    m = re.search(r"%" + key + r"\{(-?\d+),(-?\d+)\}", hints)
    return (int(m.group(1)), int(m.group(2))) if m else (_NEVER, -1)


def parse_oso(path: str) -> Oso:
    """Parse the symbol table and op stream of a .oso file."""
    try:
        with open(path, encoding="utf-8", errors="replace") as fh:
            lines = fh.read().splitlines()
    except OSError as exc:
        raise RugaError(f"{path}: cannot read: {exc.strerror}") from None
    if not lines or not lines[0].startswith("OpenShadingLanguage"):
        raise RugaError(f"{path}: not a compiled OSL shader (.oso)")
    oso = Oso(path)
    cur_file, cur_line, in_code = "", 0, False
    for line in lines[1:]:
        if line.startswith("#") or not line.strip():
            continue
        if line.startswith("code "):
            in_code = True
            continue
        if in_code and line.startswith("\t"):
            parts = line.strip("\t").split("\t")
            op = parts[0].strip()
            rest = [q for q in parts[1:] if q.strip()]
            args = rest[0].split() if rest and not rest[0].startswith("%") else []
            hints = " ".join(p for p in parts[1:] if p.startswith("%"))
            m = re.search(r'%filename\{"([^"]*)"\}', hints)
            if m:
                cur_file = m.group(1)
            m = re.search(r"%line\{(\d+)\}", hints)
            if m:
                cur_line = int(m.group(1))
            oso.ops.append(OsoOp(op, args, cur_file, cur_line))
            continue
        fields = line.split("\t")
        kind = fields[0]
        head = kind.split()
        if head and head[0] in _SHADER_TYPES and not oso.shadertype:
            oso.shadertype, oso.name = head[0], head[1] if len(head) > 1 else ""
            continue
        if kind in ("param", "oparam", "global", "local", "temp", "const") and len(fields) >= 3:
            hints = line[line.find("%"):] if "%" in line else ""
            w = _range(hints, "write")
            r = _range(hints, "read")
            oso.symbols.append(OsoSymbol(kind, fields[1], fields[2], w[0] <= w[1], r[0] <= r[1]))
            if kind == "const" and len(fields) > 3:
                oso.consts[fields[2]] = fields[3].strip().strip('"')
                if fields[1] == "string" or fields[1].startswith("string["):
                    oso.string_consts[fields[2]] = [m.group(1) for m in re.finditer(r'"((?:[^"\\]|\\.)*)"', fields[3])]
    if not oso.shadertype:
        raise RugaError(f"{path}: no shader declaration found in the .oso")
    return oso


def _num(v: Any) -> list[float]:
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        return [float(v)]
    if isinstance(v, (list, tuple)) and all(isinstance(x, (int, float)) for x in v):
        return [float(x) for x in v]
    return []


def _options(md: dict[str, Any]) -> list[str]:
    """The values of a popup ("a|b") or mapper ("label:value|...") options string."""
    text = md.get("options")
    if not isinstance(text, str) or not text:
        return []
    items = [o for o in text.split("|") if o != ""]
    if md.get("widget") == "mapper":
        return [o.rsplit(":", 1)[-1] for o in items]
    return items


#: Where a finding goes: add(rule, message, where)
Add = Callable[..., None]


def _lint_bytecode(oso: Any, base: str, add: Add) -> None:
    """The shader kind, closures, ops and globals (the bytecode)."""
    if oso.shadertype != "shader":
        add("shader-type", f"declared '{oso.shadertype} {oso.name}': RenderMan runs OSL only as generic "
                           "'shader' patterns")
    for s in oso.symbols:
        if "closure" in s.type and s.kind in ("param", "oparam"):
            add("closure-param", f"{'output' if s.kind == 'oparam' else 'parameter'} '{s.name}' has type {s.type}")
    for o in oso.ops:
        loc = f"{o.file or base}:{o.line}" if o.line else base
        if o.op == "closure":
            closure = oso.consts.get(o.args[1], o.args[1]) if len(o.args) > 1 else "?"
            add("closure-op", f"constructs the closure {closure}()", loc)
        elif o.op in UNSUPPORTED_OPS:
            add("unsupported-op", f"calls {UNSUPPORTED_OPS[o.op]}", loc)
        elif o.op == "backfacing":
            add("orientation", "calls backfacing()", loc)
    for s in oso.symbols:
        if s.kind != "global":
            continue
        if s.name == "Ci" or "closure" in s.type:
            add("closure-op", f"uses the closure global {s.name}")
        elif s.name not in PATTERN_GLOBALS:
            add("global-unknown", f"uses the global {s.name}"
                                  + (" (exists only in light shaders)" if s.name == "Ps" else ""))
        if s.written:
            add("global-write", f"writes the global {s.name}")


def _lint_shader_metadata(info: dict[str, Any], add: Add) -> None:
    """The shader's own metadata: help, the RenderMan for Maya node id and classification."""
    if not str(info["shader_metadata"].get("help") or "").strip():
        add("shader-help", "the shader has no 'help' metadata")
    smd = info["shader_metadata"]
    if "rfm_nodeid" not in smd:
        add("rfm-nodeid", "no rfm_nodeid: RenderMan for Maya needs one from the studio's Autodesk node-ID "
                          "block (configure with -DRUGA_RFM_NODEIDS=..., see docs/integration/renderman.md)")
    else:
        nid, cls = smd["rfm_nodeid"], smd.get("rfm_classification")
        if isinstance(nid, bool) or not isinstance(nid, int) or not 0 < nid <= 0xFFFFFFFF:
            add("rfm-nodeid-value", f"rfm_nodeid {nid!r} is not an int in 1..0xFFFFFFFF (a Maya node id)")
        if not (isinstance(cls, str) and cls.startswith("rendernode/RenderMan/pattern")):
            add("rfm-nodeid-value", f"rfm_classification {cls!r} is not rendernode/RenderMan/pattern[/...]: RfM "
                                    "files the node under that classification")


def _lint_output(p: dict[str, Any], where: str, add: Add) -> None:
    """An output: its label and help, a type PxrSurface takes."""
    name, t, md = p["name"], p["type"], p["metadata"]
    missing = [k for k in ("label", "help") if not str(md.get(k) or "").strip()]
    if missing:
        add("metadata-missing", f"output '{name}' lacks {', '.join(missing)}", where)
    if t not in OUTPUT_TYPES:
        add("output-type", f"output '{name}' is {t}; PxrSurface takes float, color, normal or vector", where)


def _lint_widget(p: dict[str, Any], where: str, add: Add) -> None:
    """An input's page path, its widget against its type, and a popup's options against its default."""
    name, t, md = p["name"], p["type"], p["metadata"]
    page = md.get("page")
    if isinstance(page, str) and page and (any(not part.strip() for part in page.split(".")) or "/" in page):
        add("page-format", f"parameter '{name}': page '{page}' is not a dot-separated path", where)
    widget = md.get("widget")
    if isinstance(widget, str) and widget:
        if widget not in WIDGETS:
            add("widget-unknown", f"parameter '{name}': widget '{widget}' is not one of {'|'.join(sorted(WIDGETS))}",
                where)
        elif widget in ("boolean", "checkBox") and t != "int":
            add("widget-type", f"parameter '{name}' is {t}; widget {widget} needs an int", where)
        elif widget in ("popup", "mapper") and t not in ("string", "int"):
            add("widget-type", f"parameter '{name}' is {t}; widget {widget} needs a string or int", where)
        elif widget == "number" and t not in NUMERIC:
            add("widget-type", f"parameter '{name}' is {t}; widget number needs a numeric type", where)
        elif widget in ("string", "filename") and t != "string":
            add("widget-type", f"parameter '{name}' is {t}; widget {widget} needs a string", where)
    opts = _options(md)
    if widget in ("popup", "mapper"):
        if not opts:
            add("enum-options", f"parameter '{name}': widget {widget} without options", where)
        elif str(p["default"]) not in opts:
            add("enum-options", f"parameter '{name}': default {p['default']!r} is not one of its options "
                                f"{'|'.join(opts)}", where)
    elif md.get("options"):
        add("enum-options", f"parameter '{name}' has options but widget {widget!r} (use popup or mapper)", where)


def _lint_range(p: dict[str, Any], where: str, add: Add) -> None:
    """A numeric input's default, min/max and slider range, consistent."""
    name, t, md = p["name"], p["type"], p["metadata"]
    widget = md.get("widget")
    if t in NUMERIC and widget not in ("null", "popup", "mapper", "boolean", "checkBox"):
        lo, hi = _num(md.get("min")), _num(md.get("max"))
        slo, shi = _num(md.get("slidermin")), _num(md.get("slidermax"))
        d = _num(p["default"])
        if lo and hi and any(a > b for a in lo for b in hi):
            add("range", f"parameter '{name}': min > max", where)
        if d and lo and any(x < lo[0] for x in d):
            add("range", f"parameter '{name}': default {p['default']} below min {lo[0]:g}", where)
        if d and hi and any(x > hi[0] for x in d):
            add("range", f"parameter '{name}': default {p['default']} above max {hi[0]:g}", where)
        if slo and shi and slo[0] > shi[0]:
            add("range", f"parameter '{name}': slidermin > slidermax", where)
        if (slo and lo and slo[0] < lo[0]) or (shi and hi and shi[0] > hi[0]):
            add("range", f"parameter '{name}': slider range outside [min, max]", where)


def _lint_flags(p: dict[str, Any], where: str, add: Add) -> None:
    """An input's flags as RfM reads them: connectable and slider ints, settings not connectable, primvar binding."""
    name, t, md = p["name"], p["type"], p["metadata"]
    widget = md.get("widget")
    for flag in ("connectable", "slider"):
        if flag in md and (isinstance(md[flag], bool) or md[flag] not in (0, 1)):
            add("flag-value", f"parameter '{name}': {flag} = {md[flag]!r}; RfM reads an int 0 or 1", where)
    if widget == "null":
        add("hidden-input", f"parameter '{name}' is hidden (widget null): it cannot be set or connected in "
                            "RfM's Attribute Editor", where)
    is_setting = t == "int" or (t == "string" and widget in ("popup", "mapper"))
    if is_setting and md.get("connectable", 1) != 0:
        add("settings-connectable", f"parameter '{name}' ({t}, widget {widget}) is a setting: declare "
                                    "int connectable = 0", where)
    if (t in ("float", "int") and widget == "number" and "slidermin" in md and "slidermax" in md
            and md.get("slider") != 1):
        add("slider", f"parameter '{name}' has a slider range but no int slider = 1 (RfM shows a plain field)",
            where)
    if name in PRIMVAR_INPUTS and md.get("lockgeom", 1) != 0:
        add("primvar-binding", f"parameter '{name}' is bound from a primvar but lacks lockgeom = 0", where)


def lint_shader(shader: str) -> tuple[dict[str, Any], list[Finding]]:
    """Lint one compiled shader (name or .oso path); returns its interface record and the findings."""
    info = query(shader)
    oso = parse_oso(info["path"])
    base = os.path.basename(info["path"])
    out: list[Finding] = []

    def add(rule: str, message: str, where: str = "") -> None:
        sev, src, _ = RULES[rule]
        out.append(Finding(rule, sev, message, where or base, src))

    _lint_bytecode(oso, base, add)
    _lint_shader_metadata(info, add)
    for p in info["parameters"]:
        where = f"{base}:{p['name']}"
        if "closure" in p["type"]:
            continue  # reported above from the bytecode
        if p["output"]:
            _lint_output(p, where, add)
            continue
        missing = [k for k in ("label", "help", "page", "widget") if not str(p["metadata"].get(k) or "").strip()]
        if missing:
            add("metadata-missing", f"parameter '{p['name']}' lacks {', '.join(missing)}", where)
        _lint_widget(p, where, add)
        _lint_range(p, where, add)
        _lint_flags(p, where, add)
    return info, out


def failed(findings: list[Finding], strict: bool = False) -> bool:
    bad = {"error", "warning"} if strict else {"error"}
    return any(f.severity in bad for f in findings)


def build_parser(p: argparse.ArgumentParser) -> argparse.ArgumentParser:
    p.description = ("Check compiled shaders against the RenderMan OSL pattern rules (no closures, supported "
                     "calls and globals only, complete UI metadata, PxrSurface-compatible outputs).")
    p.add_argument("shaders", nargs="*", help="shader names or .oso paths (default: every shader built)")
    p.add_argument("--json", action="store_true", help="print the findings as JSON")
    p.add_argument("--strict", action="store_true", help="warnings fail too")
    p.add_argument("--rules", action="store_true", help="list the rules and their sources, and exit")
    return p


def run(args: argparse.Namespace) -> int:
    if args.rules:
        for rid, (sev, src, text) in RULES.items():
            print(f"{rid:18s} {sev:8s} [{src}] {text}")
        return 0
    shaders = args.shaders or available_shaders()
    if not shaders:
        raise RugaError("no shaders built yet: run 'cmake --build build'")
    report, bad = [], False
    for s in shaders:
        info, findings = lint_shader(s)
        bad |= failed(findings, args.strict)
        report.append({"shader": info["name"], "path": info["path"], "findings": [asdict(f) for f in findings]})
    if args.json:
        json.dump(report, sys.stdout, indent=1)
        sys.stdout.write("\n")
    else:
        for r in report:
            counts = {k: sum(f["severity"] == k for f in r["findings"]) for k in ("error", "warning", "note")}
            for f in r["findings"]:
                print(f"{f['where']}: {f['severity']}: {f['message']} [{f['rule']}; {f['source']}]")
            print(f"{r['shader']}: {counts['error']} error(s), {counts['warning']} warning(s), {counts['note']} note(s)")
    return 1 if bad else 0


def main(argv: list[str] | None = None) -> int:
    """``python -m rugakit.emit.lint`` (what ``tools/ruga lint`` runs)."""
    return module_main("lint", build_parser, run, argv)


if __name__ == "__main__":
    sys.exit(main())
