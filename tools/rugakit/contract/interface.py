# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""A compiled shader's interface as the tools use it: its inputs and outputs (from oslquery, rugakit.contract.info),
how a command-line or preset value becomes a parameter value, and what the parameters' metadata forbids."""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any, Iterable

from ..site.errors import RugaError
from .info import query

#: Output name that bakes chart coverage (1 inside a UV chart, 0 outside) instead of a shader output.
COVERAGE = "coverage"

_VECTOR_TYPES = ("color", "point", "vector", "normal")


def _equal(have: Any, want: str) -> bool:
    """A ``read_when`` comparison: ``have`` (a value) against ``want`` (its text), as numbers where both are."""
    try:
        return float(have) == float(want)
    except (TypeError, ValueError):
        return str(have) == want


@dataclass
class ShaderInterface:
    """The parts of a shader's oslquery record the harness needs."""

    name: str
    path: str
    inputs: dict[str, dict[str, Any]] = field(default_factory=dict)
    outputs: dict[str, dict[str, Any]] = field(default_factory=dict)

    @classmethod
    def load(cls, shader: str) -> "ShaderInterface":
        info = query(shader)
        iface = cls(info["name"], info["path"])
        for p in info["parameters"]:
            (iface.outputs if p["output"] else iface.inputs)[p["name"]] = p
        return iface

    def channels(self, output: str) -> int:
        """1 for a float (or int) output, 3 for the triple types."""
        t = self.outputs[output]["type"]
        return 3 if t in _VECTOR_TYPES else 1

    def check_output(self, output: str) -> None:
        if output != COVERAGE and output not in self.outputs:
            raise RugaError(
                f"shader {self.name} has no output '{output}' (outputs: {', '.join(self.outputs) or 'none'}"
                f"; or '{COVERAGE}' for the UV chart mask)"
            )

    def parse_params(self, items: Iterable[str], check: bool = True) -> dict[str, Any]:
        """Parse ``NAME=VALUE`` strings against the shader's parameter types; with ``check``, refuse what the
        metadata forbids (check_value)."""
        params: dict[str, Any] = {}
        for item in items:
            name, sep, text = item.partition("=")
            name = name.strip()
            if not sep:
                raise RugaError(f"--param {item}: expected NAME=VALUE")
            if name not in self.inputs:
                valid = ", ".join(n for n in self.inputs if n not in ("Pref", "st"))
                raise RugaError(f"shader {self.name} has no parameter '{name}' (parameters: {valid})")
            params[name] = self.coerce(name, text)
            if check:
                self.check_value(name, params[name], f"--param {item}")
        return params

    def check_value(self, name: str, value: Any, where: str) -> None:
        """Refuse a value the parameter's metadata forbids (RugaError naming ``where``): a popup's ``options`` list
        and a number's ``min`` / ``max``, componentwise for the triples. The sliders' soft ranges are only hints."""
        meta = self.inputs[name].get("metadata", {})
        options = str(meta.get("options", ""))
        if options and self.inputs[name]["type"] == "string" and value not in options.split("|"):
            raise RugaError(f"{where}: parameter {name} is one of {options.replace('|', ', ')}")
        lo, hi = meta.get("min"), meta.get("max")
        for v in value if isinstance(value, tuple) else (value,):
            if isinstance(v, (int, float)) and not isinstance(v, bool) and (
                    v != v or (lo is not None and v < lo) or (hi is not None and v > hi)):
                bounds = f"[{'-inf' if lo is None else f'{lo:g}'}, {'inf' if hi is None else f'{hi:g}'}]"
                raise RugaError(f"{where}: parameter {name} must lie in {bounds} (its min and max)")

    def unread(self, params: dict[str, Any]) -> dict[str, str]:
        """The parameters of ``params`` that the shader does not read with these settings, each with the condition
        it is read under: a parameter's ``read_when`` metadata, ``"OTHER=VALUE"`` or ``"OTHER!=VALUE"``, names the
        setting (``params``' value of OTHER, else its default) that must hold for the shader to read it (``!=``
        compares numbers as numbers: a switch that is off at 0)."""
        unread: dict[str, str] = {}
        for name in params:
            cond = str(self.inputs.get(name, {}).get("metadata", {}).get("read_when", ""))
            match = re.fullmatch(r"(\w+)(!?=)(.*)", cond)
            if not match or match.group(1) not in self.inputs:
                continue
            other, op, want = match.groups()
            have = params.get(other, self.inputs[other]["default"])
            if _equal(have, want) == (op == "!="):
                unread[name] = f"{other}={want}, not {have}" if op == "=" else f"{other} is not {want}, and it is {have}"
        return unread

    def coerce(self, name: str, value: Any) -> Any:
        """Convert ``value`` (a string from the command line, or a preset's JSON value) to the parameter's type."""
        t = self.inputs[name]["type"]
        try:
            if t == "string":
                return str(value)
            if t == "int":
                if isinstance(value, str) and value.lower() in ("true", "false", "on", "off"):
                    return int(value.lower() in ("true", "on"))
                return int(value)
            if t == "float":
                return float(value)
            if t in _VECTOR_TYPES:
                parts = value if isinstance(value, (list, tuple)) else [float(x) for x in str(value).replace(",", " ").split()]
                parts = [float(x) for x in parts]
                if len(parts) == 1:
                    parts = parts * 3
                if len(parts) != 3:
                    raise ValueError
                return tuple(parts)
        except (TypeError, ValueError):
            raise RugaError(f"parameter '{name}' is a {t}: cannot use {value!r}") from None
        raise RugaError(f"parameter '{name}' has type {t}, which the harness cannot set")
