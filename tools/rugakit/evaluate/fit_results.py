# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""What becomes of a fit's best parameters: the presets.json entry, the distortion octaves kept for the cost
budget, the placement of the pattern's direction, the baselines scored beside it and the tables of the report.
"""

from __future__ import annotations

import math
from typing import Any, Iterable

import numpy as np

from .fit_objective import combined_loss, exemplar_losses, sig
from .fit_setup import FitSetup
from .fit_workers import References


def preset_entry(fs: FitSetup, best: dict[str, Any], summary: str) -> dict[str, Any]:
    """A presets.json entry: the base preset with the shader's parameters replaced by the fitted ones, less those
    the fitted settings do not read (their ``read_when``: a preset carries no value its settings ignore)."""
    entry = {k: v for k, v in fs.preset.items()}
    params = best["params"]
    merged = {**{k: params[k] for k in fs.base if k in params}, **params}  # in the preset's order
    unread = fs.iface.unread(merged)
    entry[fs.iface.name] = {k: v for k, v in merged.items() if k not in unread}
    entry["description"] = summary
    return entry


def drop_distortion_octaves(params: dict[str, Any], octaves: int) -> dict[str, Any]:
    """``params`` with the domain distortion cut to its first ``octaves`` octaves, their displacements unchanged.

    The fBm (include/ruga/noise/fbm.h) divides its sum by that of the octaves' weights g^k, so keeping n of N
    octaves at the same absolute amplitude scales ``distortion`` by sum_{k<n} g^k / sum_{k<N} g^k. Used to ship a
    fit under the cost budget (data/fit/skin_fit.json, "budget")."""
    n = int(params["distortion_octaves"])
    if not 1 <= octaves <= n:
        raise ValueError(f"cannot keep {octaves} of {n} distortion octaves")
    g = float(params["distortion_gain"])
    kept, total = sum(g ** k for k in range(octaves)), sum(g ** k for k in range(n))
    return {**params, "distortion_octaves": octaves, "distortion": sig(float(params["distortion"]) * kept / total)}


#: How a pattern fitted to some regions is placed on another (``--place-held-out``, test_fitted_presets): its
#: contrast's ``direction`` turned by each of these angles in the rest plane (degrees; sign is irrelevant, so
#: 0..150 covers the half turn), the turn with the lowest loss on that region kept. The direction is where a
#: region's lines run (Langer's lines turn over the body, and a scan's atlas turns each crop its own way), not
#: what the material is: the baselines are isotropic and each keeps its best scale per region; the fitted
#: pattern keeps its fitted scale and gets its best of six orientations, 30 degrees apart (finer than the
#: fitted contrast bands' orientation tuning: docs/evaluation.md, "Placement").
PLACEMENT_TURNS = (0, 30, 60, 90, 120, 150)


def turn_direction(params: dict[str, Any], degrees: float) -> dict[str, Any]:
    """``params`` with ``direction`` turned by ``degrees`` about the rest plane's normal (z), its length kept."""
    x, y, *rest = list(params["direction"]) + [0.0]
    c, s = math.cos(math.radians(degrees)), math.sin(math.radians(degrees))
    return {**params, "direction": [sig(c * x - s * y) + 0.0, sig(s * x + c * y) + 0.0, float(rest[0])]}


def choose_placement(params: dict[str, Any], held_out_losses: Any,
                     turns: Iterable[float] = PLACEMENT_TURNS) -> dict[str, Any]:
    """The placement of ``params`` on a region: the direction turned by each of ``turns``, scored by
    ``held_out_losses(list of params) -> list of losses`` (that region's loss of each); the lowest wins (ties:
    the smaller turn). The winner's loss is a minimum of noisy values: score the placed parameters on other
    pattern seeds. Returns {"turn", "direction", "loss": the winner's, "losses": {turn: loss}, "params": the placed
    parameters}."""
    turns = list(turns)
    cands = [turn_direction(params, t) for t in turns]
    losses = [float(v) for v in held_out_losses(cands)]
    i = min(range(len(turns)), key=lambda k: (losses[k], k))
    return {"turn": turns[i], "direction": cands[i]["direction"], "loss": losses[i],
            "losses": {f"{t:g}": v for t, v in zip(turns, losses)}, "params": cands[i]}


def baseline_images(res: int, texel: float, seed: int = 7) -> list[tuple[str, str, np.ndarray]]:
    """Plain textures a user might reach for instead of the microstructure, each over a few feature sizes:
    (family, variant, height image). fBm (power-law spectrum above the base frequency, the spectrum of
    octave noise with gain 0.5 / 0.7), Voronoi F1 (distance to the nearest of Poisson points, as bumps and as
    dimples), isotropic Gabor noise (sparse convolution, uniformly random orientations; Lagae et al. 2009)."""
    rng = np.random.default_rng(seed)
    out = []
    fy = np.fft.fftfreq(res)[:, None] / texel  # cycles per metre
    fx = np.fft.fftfreq(res)[None, :] / texel
    f = np.hypot(fx, fy)
    white = np.fft.fft2(rng.normal(size=(res, res)))
    for size_mm in (0.25, 0.5, 1.0, 2.0):
        f0 = 1.0 / (size_mm * 1e-3)
        for gain, beta in ((0.5, 4.0), (0.7, 3.0)):
            amp = np.where(f >= f0, (np.maximum(f, 1e-12) / f0) ** (-beta / 2), (f / f0) ** 2)
            img = np.real(np.fft.ifft2(white * amp))
            out.append(("fbm", f"base {size_mm:g} mm, gain {gain:g}", img))
    from scipy.spatial import cKDTree  # an evaluation dependency (requirements/eval.txt)

    side = res * texel
    yy, xx = (np.mgrid[0:res, 0:res] + 0.5) * texel
    grid = np.stack([xx.ravel(), yy.ravel()], axis=1)
    for size_mm in (0.2, 0.4, 0.8, 1.6):
        cell = size_mm * 1e-3
        margin = 3 * cell
        n = rng.poisson((side + 2 * margin) ** 2 / cell ** 2)
        pts = rng.uniform(-margin, side + margin, size=(max(n, 4), 2))
        f1, _ = cKDTree(pts).query(grid)
        f1 = f1.reshape(res, res)
        out.append(("voronoi_f1", f"cells {size_mm:g} mm", f1))
        out.append(("voronoi_f1", f"cells {size_mm:g} mm, inverted", -f1))
    from scipy.signal import fftconvolve  # an evaluation dependency (requirements/eval.txt)

    for wave_mm in (0.3, 0.6, 1.2, 2.4):
        F0 = 1.0 / (wave_mm * 1e-3)
        a = F0  # bandwidth: kernel radius ~ one wavelength
        radius = int(math.ceil(1.0 / (a * texel)))
        ky, kx = (np.mgrid[-radius:radius + 1, -radius:radius + 1]) * texel
        env = np.exp(-math.pi * a * a * (kx * kx + ky * ky))
        img = np.zeros((res, res))
        orientations = 16
        density = 8.0 / (math.pi / (a * a))  # 8 impulses per kernel area (1/a radius)
        pad = 2 * radius
        big = res + 2 * pad
        for k in range(orientations):
            w = math.pi * (k + rng.uniform()) / orientations
            kernel = env * np.cos(2 * math.pi * F0 * (kx * math.cos(w) + ky * math.sin(w)))
            imp = np.zeros((big, big))
            n = rng.poisson(density * (big * texel) ** 2 / orientations)
            r = rng.integers(0, big, size=n)
            c = rng.integers(0, big, size=n)
            np.add.at(imp, (r, c), rng.choice([-1.0, 1.0], size=n))
            img += fftconvolve(imp, kernel, mode="same")[pad:pad + res, pad:pad + res]
        out.append(("gabor_iso", f"wavelength {wave_mm:g} mm", img))
    return out


def score_baselines(exemplars: list[tuple[str, str]] | list[list[str]], config: dict[str, Any],
                    scales: dict[str, tuple[float, float]]) -> dict[str, dict[str, dict[str, Any]]]:
    """Each baseline family's best variant (lowest loss) against each exemplar, chosen per exemplar (each at its
    best scale for that exemplar): {exemplar: {family: {"variant", "loss", "values"}}}. ``config`` gives the
    bake size, texel, preprocessing and metrics (a fit's configuration)."""
    refs = References({**config, "exemplars": [list(e) for e in exemplars]})
    best: dict[str, dict[str, dict[str, Any]]] = {name: {} for name in refs.names}
    for family, variant, img in baseline_images(config["res"], config["texel"]):
        for name, values in refs.compare(img, f"{family} {variant}").items():
            loss = combined_loss(values, scales)
            if family not in best[name] or loss < best[name][family]["loss"]:
                best[name][family] = {"variant": variant, "loss": loss, "values": values}
    return best


def format_tables(fs: FitSetup, result: dict[str, Any], baselines: dict[str, dict[str, dict[str, Any]]],
                  folds: list[dict[str, Any]], out_name: str, start_name: str | None, preset: str) -> str:
    """The fit's report: each candidate's loss on each exemplar (and the objective), then the leave-one-out
    table (each fold's fitted parameters on its held-out exemplar beside each baseline family's best there)."""
    names = [n for n, _ in fs.exemplars]
    width = max(10, *(len(n) for n in names))
    lines = [f"{'candidate':34s} {'objective':>9s}  " + " ".join(f"{n:>{width}s}" for n in names)]

    def row(label: str, entry: dict[str, Any]) -> str:
        losses = exemplar_losses(entry["values"], fs.scales)
        return f"{label:34s} {fs.loss(entry['values']):9.4f}  " + " ".join(f"{losses[n]:{width}.4f}" for n in names)

    seeds = result["best"].get("seeds")  # a finalists' winner: scored over the pattern and finalist seeds
    lines.append(row(f"fitted ({out_name})" + (f", seeds {','.join(map(str, seeds))}" if seeds else ""), result["best"]))
    if result["preset"] is not result["start"]:
        lines.append(row(f"start ({start_name or 'preset, rounded'})", result["start"]))
    lines.append(row(f"preset '{preset}'", result["preset"]))
    families = list(next(iter(baselines.values()))) if baselines else []
    for fam in families:
        lines.append(f"{fam + ' (best per exemplar)':34s} {'':9s}  "
                     + " ".join(f"{baselines[n][fam]['loss']:{width}.4f}" for n in names))
    if folds:
        lines.append("")
        lines.append("leave one out (fit on the others, score the held-out exemplar; per-metric: "
                     + ", ".join(fs.config["metrics"]) + ")")
        placed = any("placement" in f for f in folds)
        lines.append(f"{'held out':{width}s} {'fold fit':>9s} " + (f"{'placed':>9s} {'turn':>5s} " if placed else "")
                     + " ".join(f"{f:>12s}" for f in families) + "  verdict")
        for f in folds:
            b = baselines.get(f["held_out"], {})
            loss, cols = f["held_out_loss"], ""
            if placed:  # the verdict on the placed fit: on the finalist seeds if any (the choice's seeds are biased)
                pl = f["placement"]
                loss = pl.get("finalist_loss", pl["loss"])
                cols = f"{loss:9.4f} {pl['turn']:5g} "
            beaten = all(loss < b[fam]["loss"] for fam in b)
            lines.append(f"{f['held_out']:{width}s} {f['held_out_loss']:9.4f} " + cols
                         + " ".join(f"{b[fam]['loss']:12.4f}" for fam in families)
                         + ("  beats every baseline" if b and beaten else ("  NOT better than every baseline" if b else "")))
    return "\n".join(lines)
