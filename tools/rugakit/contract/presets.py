# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""Material presets: named parameter sets per shader, kept in one data file (``shaders/presets.json``)."""

from __future__ import annotations

import json
import os
from typing import Any

from ..site.errors import RugaError
from ..site.paths import REPO_ROOT, SHADER_SOURCE_DIR, available_shaders
from .interface import ShaderInterface

PRESETS_FILE = os.path.join(SHADER_SOURCE_DIR, "presets.json")
#: each preset's thumbnail, drawn by ``ruga demo`` (presets/<name>.png) and published here
THUMBNAIL_DIR = os.path.join(REPO_ROOT, "docs", "images", "presets")


def load_presets(path: str = PRESETS_FILE) -> dict[str, Any]:
    """The presets file's presets, each resolved over its base: ``{"presets": {NAME: {"base": BASE,
    "description": ..., "sources": ..., SHADER: {PARAM: VALUE}, "material": {...}}}}``.

    A preset with ``"base": NAME`` starts from that preset (resolved first) and overrides it: a block of values
    (a shader's parameters, the material) key by key, anything else (the description, the sources) whole. So a
    shared block or citation is written once, in the base."""
    try:
        with open(path, encoding="utf-8") as fh:
            data = json.load(fh)
    except FileNotFoundError:
        raise RugaError(f"{path}: presets file not found") from None
    except json.JSONDecodeError as exc:
        raise RugaError(f"{path}: not valid JSON: {exc.msg} at line {exc.lineno}") from None
    if not isinstance(data, dict) or not isinstance(data.get("presets"), dict):
        raise RugaError(f"{path}: expected an object with a 'presets' object")
    raw = data["presets"]
    resolved: dict[str, Any] = {}
    for name in raw:
        _resolve(raw, name, resolved, [], path)
    return resolved


def _resolve(raw: dict[str, Any], name: str, resolved: dict[str, Any], chain: list[str], path: str) -> dict[str, Any]:
    """Preset ``name`` over its base chain, memoised in ``resolved``; a missing base or a cycle is an error."""
    if name in resolved:
        return resolved[name]
    if name in chain:
        raise RugaError(f"{path}: preset '{chain[0]}' inherits from itself: {' -> '.join(chain + [name])}")
    own = raw[name]
    if not isinstance(own, dict):
        raise RugaError(f"{path}: preset '{name}' is not an object")
    base = own.get("base")
    if base is not None and base not in raw:
        raise RugaError(f"{path}: preset '{name}': unknown base '{base}' (presets: {', '.join(sorted(raw))})")
    inherited = _resolve(raw, base, resolved, chain + [name], path) if base is not None else {}
    out = dict(inherited)
    for key, value in own.items():
        below = inherited.get(key)
        out[key] = {**below, **value} if isinstance(value, dict) and isinstance(below, dict) else value
    out = {k: dict(v) if isinstance(v, dict) else v for k, v in out.items()}  # no block shared with another preset
    resolved[name] = out
    return out


def preset_params(shader: str, preset: str, path: str = PRESETS_FILE) -> dict[str, Any]:
    """The parameters preset ``preset`` sets on ``shader`` (an empty dict if it sets none)."""
    presets = load_presets(path)
    if preset not in presets:
        raise RugaError(f"unknown preset '{preset}' (presets: {', '.join(sorted(presets))})")
    return dict(presets[preset].get(shader, {}))


def preset_values(iface: Any, preset: str, path: str = PRESETS_FILE) -> dict[str, Any]:
    """``preset_params`` of the shader ``iface`` (a ShaderInterface) converted to its parameters' types."""
    return {k: iface.coerce(k, v) for k, v in preset_params(iface.name, preset, path).items()}


def region_values(iface: Any, prefix: str, preset: str, path: str = PRESETS_FILE) -> dict[str, Any]:
    """A painted region wearing a preset's material: every input ``<prefix><key>`` of the shader ``iface``
    (``region_`` or ``region2_``: the Region and Region 2 parameter blocks) set from the preset's ``<key>``."""
    own = preset_values(iface, preset, path)
    return {name: iface.coerce(name, own[name[len(prefix):]]) for name in iface.inputs
            if name.startswith(prefix) and name[len(prefix):] in own}


def _first_sentence(text: str) -> str:
    """The description's first sentence (up to the first '. ' or ': '), for the one-line listing."""
    for sep in (". ", ": "):
        if sep in text:
            text = text.split(sep, 1)[0]
    return text.rstrip(".")


def _mode(iface: Any, values: dict[str, Any]) -> str:
    """How ruga_wrinkles draws with these values: its response model and fold noise (defaults where unset)."""
    get = lambda k: values.get(k, iface.inputs[k]["default"]) if k in iface.inputs else None  # noqa: E731
    return f"{get('response_model')}, {get('fold_noise')} folds"


def describe(name: str, preset: dict[str, Any], ifaces: dict[str, Any], full: bool,
             base: dict[str, Any] | None = None) -> list[str]:
    """The listing of one preset: name, mode and first sentence; with ``full`` its values per shader, the values
    it sets that its mode ignores (there should be none) and the parameters that mode does not read (those of
    its resolved ``base`` preset included: a preset cannot unset what it inherits)."""
    wr = ifaces.get("ruga_wrinkles")
    mode = _mode(wr, preset.get("ruga_wrinkles", {})) if wr else ""
    lines = [f"{name:<14} {mode:<24} {_first_sentence(str(preset.get('description', '')))}"]
    if not full:
        return lines
    thumb = os.path.join(THUMBNAIL_DIR, f"{name}.png")
    if os.path.isfile(thumb):
        lines.append(f"  thumbnail: {thumb}")
    if preset.get("base"):
        lines.append(f"  base: {preset['base']} (its values, with these overriding them)")
    for shader, values in preset.items():
        if shader not in ifaces or not isinstance(values, dict):
            continue
        iface = ifaces[shader]
        lines.append(f"  {shader}:")
        lines += [f"    {k} = {json.dumps(v)}" for k, v in values.items()]
        inherited = (base or {}).get(shader, {})
        ignored = {k: why for k, why in iface.unread(values).items() if k not in inherited or inherited[k] != values[k]}
        if ignored:
            lines.append("    ignored in this mode: " + ", ".join(f"{k} ({why})" for k, why in ignored.items()))
        idle = sorted(iface.unread({k: p["default"] for k, p in iface.inputs.items()} | values))
        if idle:
            lines.append("    not read in this mode: " + ", ".join(idle))
    return lines


def build_parser(p: Any) -> Any:
    p.description = "list the material presets: each one's mode and summary; with NAME, its values and what its mode does not read."
    p.add_argument("name", nargs="?", help="one preset to show in full (default: list them all)")
    return p


def run(args: Any) -> int:
    presets = load_presets()
    if args.name and args.name not in presets:
        raise RugaError(f"unknown preset '{args.name}' (presets: {', '.join(sorted(presets))})")
    ifaces = {s: ShaderInterface.load(s) for s in ("ruga_wrinkles", "ruga_microstructure") if s in available_shaders()}
    for name in [args.name] if args.name else presets:
        print("\n".join(describe(name, presets[name], ifaces, bool(args.name), presets.get(presets[name].get("base")))))
    if not args.name:
        print("\n`tools/ruga presets NAME` shows one in full; `--preset NAME` applies it to bake, render and sweep.")
    return 0
