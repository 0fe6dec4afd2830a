# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""A fit resolved and checked before any renderer starts (:class:`FitSetup`): the exemplars and their captures,
the shader snapshot, the starting preset, the search space, the control group's scales and the pattern seeds.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import shutil
import sys
import tempfile
from dataclasses import dataclass
from typing import Any, Iterable

import numpy as np

from ..contract.interface import ShaderInterface
from ..contract.presets import load_presets
from ..site.errors import RugaError
from . import control
from .control import named_paths
from .fit_objective import (DEFAULT_WORST_WEIGHT, Dim, control_scales, exemplar_losses, parse_bounds, search_space,
                            set_loss)
from .fit_workers import digest, file_digest
from .texstats import Capture, blockiness, load_grey, select_metrics


DEFAULT_SHADER = "ruga_microstructure"
DEFAULT_OUTPUT = "micro_height"
DEFAULT_TEXEL = 0.12e-3  # metres per pixel: the skin exemplars' estimate (0.1-0.15 mm)
#: texstats.blockiness above which an exemplar is taken for a JPEG with visible blocks (the skin scans 2.08-3.16,
#: the leather maps and the control photographs 1.02-1.06)
BLOCKY = 1.5
#: The parameters searched by default: everything that shapes the pattern (not its absolute depth, which the
#: band-energy normalisation removes, nor integer or enum parameters).
DEFAULT_SEARCH = ("cell_density", "jitter", "sigma_t", "furrow_profile", "cell_lacunarity", "cell_gain",
                  "distortion", "distortion_scale", "tau_s", "gabor_frequency", "gabor_bandwidth", "direction",
                  "pore_radius", "pore_depth")


@dataclass
class FitSetup:
    """Everything a fit needs, resolved and checked before any renderer starts."""

    exemplars: list[tuple[str, str]]  # (name, path) of every exemplar scored
    shader: str  # the private copy of the .oso the workers bake
    iface: Any
    base: dict[str, Any]  # the starting parameters for the shader (the preset's, with --start applied)
    preset_params: dict[str, Any]  # the preset's own parameters for the shader
    preset: dict[str, Any]  # the whole preset entry (description, other shaders)
    preset_name: str
    dims: list[Dim]
    config: dict[str, Any]  # what workers need (picklable)
    scales: dict[str, tuple[float, float]]
    report: dict[str, Any]
    train: list[str]  # the exemplars the objective uses (all, or all but one in a leave-one-out fold)
    worst_weight: float = DEFAULT_WORST_WEIGHT

    def loss(self, values: dict[str, dict[str, float]]) -> float:
        """The objective of per-exemplar metric values over the training exemplars."""
        return set_loss(exemplar_losses(values, self.scales), self.train, self.worst_weight)

    def params(self, u: Iterable[float]) -> dict[str, Any]:
        p = dict(self.base)
        for d, ui in zip(self.dims, u):
            p[d.name] = d.value(ui)
        return p

    def key(self, params: dict[str, Any]) -> str:
        return digest({"config": self.config_digest, "params": params})

    def with_seeds(self, seeds: list[int | None]) -> "FitSetup":
        """The same fit evaluated on other pattern seeds (its log keys differ: the seeds are in the configuration)."""
        return dataclasses.replace(self, config={**self.config, "pattern_seeds": list(seeds)})

    @property
    def config_digest(self) -> str:
        c = {k: v for k, v in self.config.items() if k not in ("threads", "exemplars", "shader")}
        c["exemplar_sha"] = [(name, file_digest(path)) for name, path in self.exemplars]
        c["scales"] = self.scales
        return digest(c)

    def close(self) -> None:
        """Remove the shader snapshot."""
        shutil.rmtree(os.path.dirname(self.shader), ignore_errors=True)


def check_args(args: argparse.Namespace, n_exemplars: int) -> None:
    """Refuse the ``ruga fit`` options that contradict each other or lie outside their ranges."""
    if not 0.0 <= args.worst_weight <= 1.0:
        raise RugaError(f"--worst-weight {args.worst_weight}: expected 0..1")
    if args.leave_one_out and n_exemplars < 2:
        raise RugaError("--leave-one-out needs at least two exemplars")
    if args.place_held_out and not args.leave_one_out:
        raise RugaError("--place-held-out places the leave-one-out folds' fits: it needs --leave-one-out")
    if args.texel_size <= 0:
        raise RugaError(f"--texel-size {args.texel_size}: expected metres per pixel > 0")
    if not 32 <= args.res <= 4096:
        raise RugaError(f"--res {args.res}: expected 32..4096")


def control_report(args: argparse.Namespace, exemplars: list[tuple[str, str]], imgs: list[np.ndarray], prep: Any,
                   negate: list[str]) -> dict[str, Any]:
    """The control group's report the fit trusts its metrics by: ``--trusted``'s, or one run now on crops the
    size of the candidates, the exemplars joining the control set as one texture (``--texture``) when they are not
    already in it, so the control group judges the metrics over the whole set."""
    if args.trusted:
        return control.read_report(args.trusted)
    crop = min(args.res, min(min(img.shape) for img in imgs) // 2)
    files = control_files([p for _, p in exemplars], args.texture or args.preset, crop)
    print(f"ruga fit: control group ({len(files)} images of {len(dict(files))} textures, {crop} px crops)",
          file=sys.stderr, flush=True)
    return control.run_control(files, crop, prep, select_metrics(args.metrics), args.threshold,
                               negate=[p for n, p in exemplars if n in negate])


def setup(args: argparse.Namespace) -> FitSetup:
    """The fit ``ruga fit``'s options describe, resolved and checked (the exemplars first: a bad file fails before
    any work), with a private snapshot of the compiled shader for the workers."""
    exemplars = exemplar_names(args.exemplars)
    imgs = [load_grey(path) for _, path in exemplars]  # check the exemplars first: a bad file fails before any work
    negate = sorted({n.strip() for item in args.negate for n in item.split(",") if n.strip()})
    unknown = [n for n in negate if n not in dict(exemplars)]
    if unknown:
        raise RugaError(f"--negate {', '.join(unknown)}: not an exemplar's name ({', '.join(n for n, _ in exemplars)})")
    capture = parse_captures(args.capture, [n for n, _ in exemplars], args.highpass)
    check_args(args, len(exemplars))
    iface = ShaderInterface.load(args.shader)
    iface.check_output(args.output)
    if args.place_held_out and "direction" not in iface.inputs:
        raise RugaError(f"--place-held-out turns the 'direction' parameter: shader {iface.name} has none")
    presets = load_presets()
    if args.preset not in presets:
        raise RugaError(f"unknown preset '{args.preset}' (presets: {', '.join(sorted(presets))})")
    preset_params = {k: v for k, v in presets[args.preset].get(iface.name, {}).items()}
    names = [n.strip() for n in args.params.split(",") if n.strip()] if args.params else list(DEFAULT_SEARCH)
    dims = search_space(iface, names, parse_bounds(args.bound))
    for d in dims:
        preset_params.setdefault(d.name, iface.inputs[d.name]["default"])
    base = dict(preset_params)
    if args.start:
        base.update(read_start(args.start, iface))
    seeds: list[int | None] = list(parse_seeds(args.pattern_seeds, "--pattern-seeds")) if args.pattern_seeds else [None]
    if args.finalist_seeds:
        check_finalist_seeds(parse_seeds(args.finalist_seeds, "--finalist-seeds"),
                             [base.get("seed", iface.inputs.get("seed", {}).get("default")) if s is None else s
                              for s in seeds])
    prep = control.prep_from(args)
    warn_uncaptured_blocks(exemplars, imgs, capture)
    report = control_report(args, exemplars, imgs, prep, negate)
    trusted = [n for n in report["trusted"] if n in [m.name for m in select_metrics(args.metrics)]]
    if not trusted:
        raise RugaError("the control group trusts none of the metrics: nothing to fit against")
    workers = max(1, args.workers or os.cpu_count() or 1)
    # the workers bake a private copy of the compiled shader: a rebuild during the fit cannot mix two binaries

    snapshot = os.path.join(tempfile.mkdtemp(prefix="ruga-fit-"), os.path.basename(iface.path))
    shutil.copyfile(iface.path, snapshot)
    config = {
        "exemplars": [[name, os.path.abspath(path)] for name, path in exemplars],
        "shader": snapshot,
        "shader_sha": file_digest(snapshot),
        "output": args.output,
        "res": args.res,
        "texel": args.texel_size,
        "prep": prep.as_dict(),
        "metrics": trusted,
        "pattern_seeds": seeds,
        "threads": max(1, (os.cpu_count() or 1) // workers),
        **({"negate": negate} if negate else {}),  # absent when empty: logs from before the flag stay valid
        **({"capture": capture} if capture else {}),  # likewise
    }
    return FitSetup(exemplars, snapshot, iface, base, preset_params, presets[args.preset], args.preset, dims,
                    config, control_scales(report, trusted), report, [n for n, _ in exemplars], args.worst_weight)


def warn_uncaptured_blocks(exemplars: list[tuple[str, str]], imgs: list[np.ndarray],
                           capture: dict[str, Any]) -> None:
    """A warning (stderr, after every check has passed) for each exemplar that shows JPEG blocks and no capture."""
    for (name, path), img in zip(exemplars, imgs):
        b = blockiness(img)
        if b > BLOCKY and name not in capture:
            print(f"ruga fit: warning: {path} shows an 8x8 JPEG block lattice (steps across it {b:.1f}x those "
                  f"elsewhere) and has no --capture: a fit may learn the lattice (docs/evaluation.md)",
                  file=sys.stderr, flush=True)


def parse_captures(items: list[str], names: list[str], highpass: float) -> dict[str, dict[str, Any]]:
    """``--capture [NAME[,NAME]=]SPEC`` items -> {exemplar: Capture fields}; without names a SPEC applies to every
    exemplar, a later item overrides an earlier one (``--capture jpeg:90 --capture leather=none``)."""
    out: dict[str, dict[str, Any]] = {}
    for item in items:
        who, sep, spec = item.rpartition("=")
        targets = [n.strip() for n in who.split(",") if n.strip()] if sep else list(names)
        unknown = [n for n in targets if n not in names]
        if unknown or (sep and not targets):
            raise RugaError(f"--capture {item}: {', '.join(unknown) or 'no name'} is not an exemplar's name "
                            f"({', '.join(names)})")
        cap = Capture.parse(spec, highpass)
        for n in targets:
            if cap is None:
                out.pop(n, None)
            else:
                out[n] = cap.as_dict()
    return out


def parse_seeds(text: str, flag: str) -> list[int]:
    """A comma-separated list of distinct integer shader seeds."""
    try:
        seeds = [int(s) for s in text.split(",") if s.strip()]
    except ValueError:
        raise RugaError(f"{flag} {text}: expected comma-separated integers") from None
    if not seeds or len(set(seeds)) != len(seeds):
        raise RugaError(f"{flag} {text}: expected distinct comma-separated integers")
    return seeds


def check_finalist_seeds(finalist: list[int], pattern: list[Any]) -> None:
    """The finalists' seeds must be new realisations: none of them a pattern seed (``pattern``: the seeds the
    candidates were chosen on, the preset's seed standing for the default)."""
    shared = sorted(set(finalist) & {s for s in pattern if s is not None})
    if shared:
        raise RugaError(f"--finalist-seeds {','.join(map(str, finalist))}: seed(s) {','.join(map(str, shared))} "
                        f"already among the pattern seeds ({','.join(map(str, pattern))}); they must be disjoint")


def control_files(exemplars: list[str], texture: str, crop: int) -> list[tuple[str, str]]:
    """The control set a fit uses: the default set, with each exemplar not already in it added as ``texture``
    (so several exemplars form one texture, merged with a default texture of that name), where it gives at least
    two ``crop`` px crops a side."""
    files = control.default_files()
    known = {file_digest(p) for _, p in files if os.path.isfile(p)}
    for path in exemplars:
        if file_digest(path) not in known and min(load_grey(path).shape) >= 2 * crop:
            files.append((texture, path))
            known.add(file_digest(path))
    return files


def exemplar_names(paths: list[str]) -> list[tuple[str, str]]:
    """``[NAME=]FILE`` items -> (name, path); the name defaults to the file's stem and must be unique."""
    return named_paths(paths, "exemplars", "; name them NAME=FILE")


def read_start(path: str, iface: Any) -> dict[str, Any]:
    """The shader's parameters from a preset-entry JSON (``ruga analyze -o``, an earlier ``ruga fit -o``)."""
    if not os.path.isfile(path):
        raise RugaError(f"{path}: no such file")
    try:
        with open(path, encoding="utf-8") as fh:
            entry = json.load(fh)
        params = dict(entry[iface.name])
    except (OSError, json.JSONDecodeError, KeyError, TypeError, ValueError) as exc:
        raise RugaError(f"{path}: not a preset entry with '{iface.name}' parameters ({exc.__class__.__name__}: {exc})") from None
    for k, v in params.items():
        if k not in iface.inputs:
            raise RugaError(f"{path}: shader {iface.name} has no parameter '{k}'")
        iface.coerce(k, v)
    return params
