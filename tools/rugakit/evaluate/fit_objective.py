# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""The fit's search space and objective: the searched parameters as [0, 1] coordinates (log-scaled where the
shader's slider range spans decades), metric values normalised by the control group, an exemplar's loss and the
objective over a set of exemplars ((1 - w) mean + w worst; ``ruga fit``, docs/evaluation.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Iterable

import numpy as np

from ..site.errors import RugaError
from .texstats import METRICS


DEFAULT_WORST_WEIGHT = 0.5  # objective = (1 - w) mean + w worst over the exemplars


def sig(v: float, digits: int = 6) -> float:
    return float(f"{v:.{digits}g}")


@dataclass(frozen=True)
class Dim:
    """One searched parameter: CMA-ES coordinate u in [0, 1] <-> parameter value.

    ``direction`` (a vector) is searched as its angle in the rest plane, 0..180 degrees (sign is irrelevant).
    """

    name: str
    lo: float
    hi: float
    log: bool = False

    def value(self, u: float) -> Any:
        u = min(max(float(u), 0.0), 1.0)
        if self.name == "direction":
            a = math.radians(self.lo + u * (self.hi - self.lo))
            return [round(math.cos(a), 5) + 0.0, round(math.sin(a), 5) + 0.0, 0.0]
        if self.log:
            return sig(math.exp(math.log(self.lo) + u * (math.log(self.hi) - math.log(self.lo))))
        return sig(self.lo + u * (self.hi - self.lo))

    def unit(self, value: Any) -> float:
        if self.name == "direction":
            v = list(value) if isinstance(value, (list, tuple)) else [1.0, 0.0, 0.0]
            v = v + [0.0] * (3 - len(v))
            a = math.degrees(math.atan2(v[1], v[0])) % 180.0
            u = (a - self.lo) / (self.hi - self.lo)
        elif self.log:
            u = (math.log(max(float(value), self.lo)) - math.log(self.lo)) / (math.log(self.hi) - math.log(self.lo))
        else:
            u = (float(value) - self.lo) / (self.hi - self.lo)
        return min(max(u, 0.0), 1.0)

    def describe(self) -> dict[str, Any]:
        return {"name": self.name, "lo": self.lo, "hi": self.hi, "log": self.log}


def search_space(iface: Any, names: Iterable[str], bounds: dict[str, tuple[float, float, bool | None]]) -> list[Dim]:
    """Dims from the shader's slider ranges (``slidermin``/``slidermax``), log-scaled when the range is positive
    and spans a factor >= 20; ``bounds`` overrides (lo, hi, log or None for the default rule)."""
    dims = []
    for name in names:
        if name not in iface.inputs:
            raise RugaError(f"shader {iface.name} has no parameter '{name}' to fit")
        p = iface.inputs[name]
        md = p.get("metadata", {})
        if name == "direction":
            lo, hi, log = 0.0, 180.0, False
        else:
            if p["type"] != "float":
                raise RugaError(f"parameter '{name}' is a {p['type']}: only float parameters (and direction) are fitted")
            lo = sig(float(md.get("slidermin", md.get("min", 0.0))))
            hi = sig(float(md.get("slidermax", md.get("max", 1.0))))
            log = None
        if name in bounds:
            blo, bhi, blog = bounds[name]
            lo, hi = blo, bhi
            log = blog if blog is not None else log
        if not hi > lo:
            raise RugaError(f"parameter '{name}': empty range {lo}..{hi}")
        if log is None:
            log = lo > 0 and hi / lo >= 20
        if log and lo <= 0:
            raise RugaError(f"parameter '{name}': a log range needs lo > 0 (got {lo})")
        dims.append(Dim(name, lo, hi, bool(log)))
    return dims


def parse_bounds(items: list[str]) -> dict[str, tuple[float, float, bool | None]]:
    """``NAME=LO:HI[:log|lin]`` items."""
    out: dict[str, tuple[float, float, bool | None]] = {}
    for item in items:
        name, sep, rng = item.partition("=")
        parts = rng.split(":")
        try:
            if not sep or len(parts) not in (2, 3):
                raise ValueError
            lo, hi = float(parts[0]), float(parts[1])
            log = None if len(parts) == 2 else {"log": True, "lin": False}[parts[2]]
        except (ValueError, KeyError):
            raise RugaError(f"--bound {item}: expected NAME=LO:HI[:log|lin]") from None
        out[name.strip()] = (lo, hi, log)
    return out


def control_scales(report: dict[str, Any], names: list[str] | None = None) -> dict[str, tuple[float, float]]:
    """(same-texture median, other-texture median) dissimilarity of each trusted metric (or of ``names``)."""
    names = names if names is not None else report["trusted"]
    out = {}
    for n in names:
        m = report["metrics"].get(n)
        if m is None:
            raise RugaError(f"the control report has no metric '{n}'")
        out[n] = (float(m["same_median"]), float(m["different_median"]))
    return out


def normalised(values: dict[str, float], scales: dict[str, tuple[float, float]]) -> dict[str, float]:
    """Each metric as (d - d_same) / (d_other - d_same): 0 like another crop of the exemplar, 1 like another
    texture (d: the dissimilarity, distance from the perfect score)."""
    out = {}
    for n, (same, other) in scales.items():
        d = METRICS[n].dissimilarity(values[n])
        out[n] = (d - same) / max(other - same, 1e-12)
    return out


def combined_loss(values: dict[str, float], scales: dict[str, tuple[float, float]]) -> float:
    """Mean of the normalised trusted metrics."""
    return float(np.mean(list(normalised(values, scales).values())))


def exemplar_losses(values: dict[str, dict[str, float]], scales: dict[str, tuple[float, float]]
                    ) -> dict[str, float]:
    """Each exemplar's loss (the mean of its normalised trusted metrics) from per-exemplar metric values."""
    return {name: combined_loss(v, scales) for name, v in values.items()}


def set_loss(losses: dict[str, float], names: Iterable[str], worst_weight: float) -> float:
    """The objective over a set of exemplars: (1 - w) mean + w worst of their losses."""
    chosen = [losses[n] for n in names]
    return float((1.0 - worst_weight) * np.mean(chosen) + worst_weight * np.max(chosen))
