# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""The shader bodies take their parameters by name, not by position.

Each body is ``<shader>_shade(inputs, outputs)`` of two structs (include/ruga/body/<shader>.h), and the macro
``<SHADER>_SHADE()`` beside it fills the inputs from the parameters in scope and writes the outputs back;
``shaders/<shader>.osl`` and the MaterialX genosl wrapper (``rugakit.emit.mtlx``) both expand it. Here the macro is
expanded by a small preprocessor (the #defines of include/ruga: object- and function-like, ``##`` pasting, nested
calls) and checked against the compiled interface (``ruga info --json``):

- every input is gathered exactly once, and so is each ``<input>_connected`` flag the wrappers set
  (``mtlx.CONNECTION_FLAGS``); every output is written exactly once; nothing else is;
- each value lands in the field of its own name (``S.N = N``), or for the maps' arrays in entry I of ``map_F``
  from ``mapN_F``, N = I + 1 (and ``weightN`` from ``weight[I]``);
- each field has the parameter's type in the struct definitions;
- both wrappers expand the macro, and the genosl one declares every parameter it reads; no struct or function of
  include/ruga is named <shader>_<parameter>, the name MaterialX's generated shaders give a node's ports;
- include/ruga's folders are layered: a header includes only from its own folder and those before it in FOLDERS.
"""

from __future__ import annotations

import glob
import json
import os
import re
from collections import Counter

import pytest

from clihelp import REPO, ruga

INCLUDE = os.path.join(REPO, "include")
SHADERS = sorted(os.path.basename(p)[:-4] for p in glob.glob(os.path.join(REPO, "shaders", "*.osl")))
#: include/ruga's folders, lowest first (docs/README.md, "Layout of the repository")
#: include/ruga's folders, lowest first (glsl/: the GLSL prelude and host, which only the GLSL pass reads)
FOLDERS = ("glsl", "core", "filter", "deform", "host", "response", "noise", "shading", "body")
TOKEN = re.compile(r'"(?:\\.|[^"\\])*"|##|\w+|\S')


def _osl_headers() -> list[str]:
    """include/ruga's headers as OSL reads them: all but glsl/, whose macros map OSL onto GLSL."""
    paths = sorted(glob.glob(os.path.join(INCLUDE, "ruga", "**", "*.h"), recursive=True))
    return [p for p in paths if os.path.relpath(p, os.path.join(INCLUDE, "ruga")).split(os.sep)[0] != "glsl"]


def _defines() -> dict[str, tuple[list[str] | None, list[str]]]:
    """Every #define of include/ruga: name -> (parameters, or None for an object-like macro; body tokens)."""
    macros = {}
    for path in _osl_headers():
        text = open(path, encoding="utf-8").read().replace("\\\n", " ")
        for m in re.finditer(r"^[ \t]*#[ \t]*define[ \t]+(\w+)(\([^)]*\))?(.*)$", text, re.M):
            params = [a.strip() for a in m.group(2)[1:-1].split(",")] if m.group(2) else None
            body = re.sub(r"//.*$", "", m.group(3))
            macros[m.group(1)] = (params if params != [""] else [], TOKEN.findall(body))
    return macros


def _arguments(tokens: list[str], i: int) -> tuple[list[list[str]], int]:
    """The arguments of a macro call whose '(' is at tokens[i - 1]; returns them and the index after ')'."""
    args, cur, depth = [], [], 0
    while True:
        t = tokens[i]
        i += 1
        if t == ")" and depth == 0:
            args.append(cur)
            return ([] if args == [[]] else args), i
        if t == "," and depth == 0:
            args.append(cur)
            cur = []
            continue
        depth += {"(": 1, ")": -1}.get(t, 0)
        cur.append(t)


def expand(tokens: list[str], macros: dict, hide: frozenset = frozenset()) -> list[str]:
    """The C preprocessor's expansion of ``tokens``, for the macros' subset of it (no #, no __VA_ARGS__)."""
    out, i = [], 0
    while i < len(tokens):
        t = tokens[i]
        if t not in macros or t in hide:
            out.append(t)
            i += 1
            continue
        params, body = macros[t]
        if params is None:
            out += expand(body, macros, hide | {t})
            i += 1
            continue
        if i + 1 >= len(tokens) or tokens[i + 1] != "(":
            out.append(t)
            i += 1
            continue
        args, i = _arguments(tokens, i + 2)
        assert len(args) == len(params), f"{t}: {len(args)} arguments for {params}"
        sub = []
        for j, b in enumerate(body):
            if b not in params:
                sub.append(b)
                continue
            arg = args[params.index(b)]
            pasted = (j > 0 and body[j - 1] == "##") or (j + 1 < len(body) and body[j + 1] == "##")
            sub += arg if pasted else expand(arg, macros, hide)
        joined = []
        k = 0
        while k < len(sub):
            if sub[k] == "##":
                joined[-1] += sub[k + 1]
                k += 2
            else:
                joined.append(sub[k])
                k += 1
        out += expand(joined, macros, hide | {t})
    return out


def _structs(macros: dict) -> dict[str, dict[str, str]]:
    """struct name -> {field: type} over include/ruga (fields from macros expanded; arrays as 'type[]')."""
    structs = {}
    for path in _osl_headers():
        text = re.sub(r"//.*$", "", open(path, encoding="utf-8").read(), flags=re.M)
        for m in re.finditer(r"^struct\s+(\w+)\s*\{(.*?)\};", text, re.M | re.S):
            fields = {}
            for decl in " ".join(expand(TOKEN.findall(m.group(2)), macros)).split(";"):
                words = decl.split()
                if len(words) >= 2:
                    fields[words[1]] = words[0] + ("[]" if "[" in words else "")
            structs[m.group(1)] = fields
    return structs


def _field_type(structs: dict, root: str, path: list[str]) -> str:
    """The type of the field path ['layer', 'height'] below a struct, arrays' entries as their element type."""
    t = root
    for name in path:
        fields = structs[t.rstrip("[]")]
        assert name in fields, f"{t} has no field {name}"
        t = fields[name]
    return t


def _field(tokens: list[str]) -> tuple[list[str], int | None]:
    """The field path of 'ruga_in . maps . map_type [ 0 ]' (['maps', 'map_type']) and the index (0), or None."""
    index = None
    if tokens[-1] == "]":
        index = int(tokens[-2])
        tokens = tokens[:-3]
    return [t for t in tokens[1:] if t != "."], index


def _own_name(field: str, index: int | None) -> str:
    """The parameter a field takes: its own name, or for entry I of an array its name with N = I + 1 after the
    first word (map_type[0] <- map1_type, weight[3] -> weight4)."""
    return field if index is None else re.sub(r"^([a-z]+)", rf"\g<1>{index + 1}", field)


def _odd(got: Counter, want: Counter) -> list[str]:
    """The names counted differently in ``got`` than in ``want``, with their counts."""
    return sorted(f"{n} x{got[n]}" for n in set(got) | set(want) if got[n] != want[n])


@pytest.fixture(scope="module")
def macros():
    return _defines()


@pytest.fixture(scope="module")
def structs(macros):
    return _structs(macros)


def _interface(shader: str) -> list[dict]:
    proc = ruga("info", "--json", shader)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


def _flags(names: set[str]) -> list[str]:
    from rugakit.emit.mtlx import CONNECTION_FLAGS

    return [f"{n}_connected" for n in CONNECTION_FLAGS if n in names]


@pytest.mark.parametrize("shader", SHADERS)
def test_the_body_gathers_every_parameter_by_name(shader, macros, structs):
    from rugakit.emit.mtlx import body_macro

    iface = _interface(shader)
    inputs = {p["name"]: p["type"] for p in iface if not p["output"]}
    outputs = {p["name"]: p["type"] for p in iface if p["output"]}
    flags = _flags(set(inputs))
    code = " ".join(expand([body_macro(shader), "(", ")"], macros))
    decl = re.search(r"(\w+_inputs) ruga_in ;.*?(\w+_outputs) ruga_out ;", code)
    assert decl, f"{body_macro(shader)}() declares no ruga_in / ruga_out: {code[:200]}"
    gathered, scattered = Counter(), Counter()
    for stmt in code.split(";"):
        toks = stmt.replace("{", " ").replace("}", " ").split()
        if "=" not in toks:
            continue
        lhs, rhs = toks[:toks.index("=")], toks[toks.index("=") + 1:]
        if lhs[0] == "ruga_in":
            assert len(rhs) == 1, f"{shader}: {stmt.strip()}: a gathered value is one parameter"
            path, index = _field(lhs)
            assert _own_name(path[-1], index) == rhs[0], f"{shader}: {rhs[0]} lands in the field {'.'.join(path)}"
            ftype = _field_type(structs, decl.group(1), path)
            want = "int" if rhs[0] in flags else inputs.get(rhs[0])
            assert ftype.rstrip("[]") == want, f"{shader}: {rhs[0]} is {want}, its field {ftype}"
            gathered[rhs[0]] += 1
        elif rhs and rhs[0] == "ruga_out":
            assert len(lhs) == 1, f"{shader}: {stmt.strip()}: an output is written whole"
            path, index = _field(rhs)
            assert _own_name(path[-1], index) == lhs[0], f"{shader}: {lhs[0]} is written from {'.'.join(path)}"
            ftype = _field_type(structs, decl.group(2), path)
            assert ftype.rstrip("[]") == outputs.get(lhs[0]), f"{shader}: {lhs[0]} is {outputs.get(lhs[0])}, {ftype}"
            scattered[lhs[0]] += 1
    want_in, want_out = Counter(list(inputs) + flags), Counter(list(outputs))
    assert gathered == want_in, f"{shader}: gathered other than once: {_odd(gathered, want_in)}"
    assert scattered == want_out, f"{shader}: written other than once: {_odd(scattered, want_out)}"


@pytest.mark.parametrize("shader", SHADERS)
def test_both_wrappers_expand_the_body_macro(shader):
    from rugakit.emit.mtlx import body_header, body_macro, function_source

    iface = _interface(shader)
    flags = _flags({p["name"] for p in iface if not p["output"]})
    osl = open(os.path.join(REPO, "shaders", f"{shader}.osl"), encoding="utf-8").read()
    assert f'#include "{body_header(shader)}"' in osl
    body = osl[osl.rindex(")\n{"):]
    assert f"{body_macro(shader)}();" in body
    for flag in flags:
        name = flag[:-len("_connected")]
        assert f"int {flag} = isconnected({name});" in body
    taken = set(_structs(_defines()))
    for path in _osl_headers():
        taken |= set(re.findall(r"^\w+ (\w+)\(", open(path, encoding="utf-8").read(), re.M))
    clash = sorted(taken & {f"{shader}_{p['name']}" for p in iface})
    assert not clash, f"{clash}: MaterialX's generated shader declares these for the node's ports"
    genosl = function_source({"name": shader, "parameters": iface})
    assert f"    {body_macro(shader)}();\n" in genosl
    declared = set(re.findall(r"^    \w+ (\w+) = ", genosl, re.M))
    assert declared == {p["name"] for p in iface} | set(flags), sorted(declared ^ {p["name"] for p in iface})


def test_include_folders_are_layered():
    upward = []
    for path in sorted(glob.glob(os.path.join(INCLUDE, "ruga", "*", "*.h"))):
        rel = os.path.relpath(path, os.path.join(INCLUDE, "ruga")).replace(os.sep, "/")
        folder = rel.split("/")[0]
        assert folder in FOLDERS, f"include/ruga/{folder}/ has no rank in FOLDERS"
        for inc in re.findall(r'^#include "ruga/(\w+)/', open(path, encoding="utf-8").read(), re.M):
            if inc not in FOLDERS or FOLDERS.index(inc) > FOLDERS.index(folder):
                upward.append(f"{rel} includes ruga/{inc}/")
    assert not upward, upward
