# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""The layout of tools/rugakit and include/ruga: each kind of change has one home, and the homes are layered.

Read from the source with ``ast`` (no import runs), so the rules hold for the imports inside functions too:

- every module lives in a wing, and a wing imports only from wings below it (WINGS, lowest first); a module
  imports nothing that imports it back (no cycles);
- no emitter (emit/) imports the renderer (render/): the MaterialX, UsdShade and add-on writers read the shaders'
  interfaces and the network rules (contract/), never Cycles;
- contract/network.py and contract/wiring.py import nothing from rugakit but each other: the Blender add-on ships
  them as they are;
- no module over 600 lines, no function over 80;
- no issue numbers in the OSL headers and shaders (history lives in git).
"""

from __future__ import annotations

import ast
import os
import re
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
PKG = REPO / "tools" / "rugakit"
#: the wings, lowest first: a wing may import from the wings before it
WINGS = ("site", "contract", "io", "reference", "render", "author", ("evaluate", "emit"), "show")
TOP = {"__init__", "__main__", "cli", "worker"}  # the package's root: the command and its kept process
STANDALONE = {"contract.network": set(), "contract.wiring": {"contract.network"}}
MAX_MODULE_LINES = 600
MAX_FUNCTION_LINES = 80


def _rank(wing: str) -> int:
    for i, w in enumerate(WINGS):
        if wing == w or (isinstance(w, tuple) and wing in w):
            return i
    return len(WINGS)  # the root


def _modules() -> dict[str, Path]:
    mods = {}
    for path in sorted(PKG.rglob("*.py")):
        parts = path.relative_to(PKG).with_suffix("").parts
        mods[".".join(parts)] = path
    return mods


def _imports(name: str, path: Path, mods: dict[str, Path]) -> set[str]:
    """The rugakit modules ``name`` imports (relative imports resolved; ``from . import m`` counts m)."""
    package = name.split(".")[:-1]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if not isinstance(node, ast.ImportFrom) or not node.level:
            continue
        base = package[:len(package) - (node.level - 1)] if node.level > 1 else package
        target = base + (node.module.split(".") if node.module else [])
        for alias in node.names:
            sub = ".".join(target + [alias.name])
            if sub in mods:
                found.add(sub)
            elif ".".join(target) in mods:
                found.add(".".join(target))
            elif ".".join(target + ["__init__"]) in mods:
                found.add(".".join(target + ["__init__"]))
    return found


@pytest.fixture(scope="module")
def graph() -> dict[str, set[str]]:
    mods = _modules()
    return {name: _imports(name, path, mods) for name, path in mods.items()}


def test_every_module_in_a_wing():
    loose = [m for m in _modules() if "." not in m and m not in TOP]
    assert not loose, f"modules outside a wing: {loose}"
    wings = {m.split(".")[0] for m in _modules() if "." in m}
    known = {w for ws in WINGS for w in (ws if isinstance(ws, tuple) else (ws,))}
    assert wings <= known, f"wings without a rank in WINGS: {wings - known}"


def test_no_upward_imports(graph):
    upward = []
    for src, targets in graph.items():
        rs = _rank(src.split(".")[0]) if "." in src else len(WINGS)
        for t in targets:
            if t == "__init__":  # the package's version, which every layer may read
                continue
            rt = _rank(t.split(".")[0]) if "." in t else len(WINGS)
            if rt > rs or (rt == rs and rt < len(WINGS) and t.split(".")[0] != src.split(".")[0]):
                upward.append(f"{src} -> {t}")
    assert not upward, "imports against the layering:\n" + "\n".join(sorted(upward))


def test_no_cycles(graph):
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    cycles = []

    def visit(v: str) -> None:  # Tarjan's strongly connected components
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                cycles.append(sorted(comp))

    for v in graph:
        if v not in index:
            visit(v)
    assert not cycles, f"import cycles: {cycles}"


def test_emitters_do_not_import_the_renderer(graph):
    bad = [f"{s} -> {t}" for s, ts in graph.items() if s.startswith("emit.") for t in ts if t.startswith("render.")]
    assert not bad, bad


def test_add_on_modules_stand_alone(graph):
    for name, allowed in STANDALONE.items():
        assert graph[name] <= allowed, f"{name} imports {graph[name] - allowed}: the add-on ships it alone"
        tree = ast.parse((PKG / (name.replace(".", "/") + ".py")).read_text())
        absolute = [n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and not n.level
                    and n.module and n.module.split(".")[0] not in ("__future__", "typing")]
        absolute += [a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names]
        assert not absolute, f"{name} imports {absolute}: the add-on ships it with the standard library only"


def test_module_and_function_sizes():
    long_modules, long_functions = [], []
    for name, path in _modules().items():
        text = path.read_text()
        if text.count("\n") > MAX_MODULE_LINES:
            long_modules.append(f"{name}: {text.count(chr(10))} lines")
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                n = node.end_lineno - node.lineno + 1
                if n > MAX_FUNCTION_LINES:
                    long_functions.append(f"{name}.{node.name}: {n} lines")
    assert not long_modules, long_modules
    assert not long_functions, long_functions


def test_no_issue_numbers_in_the_osl_sources():
    hits = []
    for folder in ("include", "shaders"):
        for root, _, files in os.walk(REPO / folder):
            for f in files:
                text = (Path(root) / f).read_text(errors="replace")
                for m in re.finditer(r"(?i)\bissues?\s*#\s*\d+|#\d{2}\b(?![0-9a-f])", text):
                    hits.append(f"{Path(root, f).relative_to(REPO)}: {m.group(0)}")
    assert not hits, hits
