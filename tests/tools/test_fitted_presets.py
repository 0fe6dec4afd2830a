# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""The shipped ``skin`` and ``leather`` microstructure presets against real exemplars they were fitted to and
skin they never saw.

Everything is scored here, now, by baking the presets (``shaders/presets.json``, and the leave-one-out folds'
parameters committed in ``data/fit/skin_fit.json``) on a pattern seed no fit baked, against the exemplars
in ``data``, on the metrics the control group trusts over the whole set (the skin exemplars as one
texture; the leather roughness maps read as height = 1 - roughness, ``ruga fit --negate``). The baselines (fBm,
Voronoi F1, isotropic Gabor noise) are generated here too, each family at its best scale for each exemplar. Every
loss is the mean over three pattern seeds no fit baked. Leave one out places each fold's fit on its held-out region
as the baselines are scaled to it (its contrast's direction turned to the best of six, chosen on other seeds).
Nothing scored is read back from a file: the committed file holds only parameters.
"""

from __future__ import annotations

import json
import os
import shutil

import numpy as np
import pytest

from rugakit.evaluate import control, fit_objective, fit_results, fit_setup, fit_workers
from rugakit.site.paths import REPO_ROOT, resolve_shader
from rugakit.contract.interface import ShaderInterface
from rugakit.contract.presets import load_presets
from rugakit.evaluate.texstats import Capture

DATA = os.path.join(REPO_ROOT, "data")
SKINS = {n: os.path.join(DATA, f) for n, f in (
    ("forehead", "skin_forehead_disp_512.png"), ("scalp_left", "skin_scalp_left_384.png"),
    ("scalp_right", "skin_scalp_right_384.png"), ("jaw_left", "skin_jaw_left_384.png"), ("chin", "skin_chin_384.png"))}
LEATHERS = {n: os.path.join(DATA, f) for n, f in zip(("leather_tl", "leather_br"), control.CREASES_BRIGHT)}
RECORD = os.path.join(DATA, "fit", "skin_fit.json")
REFIT = os.path.join(DATA, "fit", "skin_refit.json")
#: The pattern skin_fit.json's fits searched in (the shader's structure then): the difference measure, isotropic
#: cells, one furrow width for every octave, pores inside the plateaus, finer octaves drawn as the first. Its fits
#: and folds are scored in it.
ORIGINAL = {"furrow_measure": "difference", "cell_anisotropy": 1, "cell_width_gain": 1, "pore_placement": "plateaus",
            "fine_furrows": "cells"}
RES = 256  # bakes of 256 px (31 mm) at the scans' 0.12 mm texel, as the fits baked them
CROP = 192  # the control group's crops, as the fits chose them (half the smallest exemplar's side)
HELD_OUT_SEEDS = [5, 6, 7]  # the fits baked seeds 0 and 1; each loss here is the mean over these three
#: Not the refit's: the strain response (read only under strain), the furrows' shape (the fit searched the V alone)
#: and the finer octaves' edges (chosen after the fit, for the cost: docs/performance.md; test_refit_keeps_every_region
#: scores the shipped preset with them)
NOT_FITTED = ("strain_response", "furrow_strain_gain", "furrow_shape", "fine_furrows")
BASELINES = ("fbm", "voronoi_f1", "gabor_iso")
#: How the skin scans were recorded (control.SCAN_CAPTURE, data/README.md: 8-bit JPEG, quality about 90): every
#: synthetic height, preset and baseline alike, is recorded so before it meets them. The leather maps are 8-bit
#: PNG of a band of ~17 codes, without blocks: compared as they are.
CAPTURE = Capture.parse(control.SCAN_CAPTURE)


@pytest.fixture(scope="module")
def scoring(tmp_path_factory):
    """The control group over the whole set, a renderer holding every exemplar, and the baselines' best."""
    d = tmp_path_factory.mktemp("presets")
    shader = str(d / "ruga_microstructure.oso")
    shutil.copyfile(resolve_shader("ruga_microstructure"), shader)
    files = control.default_files()
    for texture, group in (("skin", SKINS), ("leather", LEATHERS)):
        files += [(texture, p) for p in group.values() if all(p != q for _, q in files)]
    report = control.run_control(files, CROP, negate=LEATHERS.values())
    scales = fit_objective.control_scales(report)
    exemplars = [[n, p] for n, p in {**SKINS, **LEATHERS}.items()]
    config = {"exemplars": exemplars, "shader": shader, "shader_sha": fit_workers.file_digest(shader),
              "output": "micro_height", "res": RES, "texel": fit_setup.DEFAULT_TEXEL, "prep": {"highpass": 8.0, "scale": 2},
              "metrics": report["trusted"], "pattern_seeds": HELD_OUT_SEEDS, "threads": 2,
              "negate": list(LEATHERS), "capture": {n: CAPTURE.as_dict() for n in SKINS}}
    worker = fit_workers.Worker(config)
    baselines = fit_results.score_baselines(exemplars, config, scales)

    memo: dict[str, dict[str, float]] = {}

    def losses(params: dict, seeds: list[int] = HELD_OUT_SEEDS) -> dict[str, float]:
        """Each exemplar's loss of ``params`` (the mean over ``seeds``); a candidate and seeds evaluated before
        (by another test, or placed on several regions) are not baked again."""
        k = json.dumps([params, list(seeds)], sort_keys=True)
        if k not in memo:
            memo[k] = fit_objective.exemplar_losses(worker.evaluate(params, seeds), scales)
        return dict(memo[k])

    print(f"trusted: {', '.join(report['trusted'])}")
    return {"losses": losses, "baselines": baselines, "report": report, "worker": worker, "config": config}


def _table(rows: dict[str, dict[str, float]], names: list[str]) -> str:
    head = f"{'':28s}" + "".join(f"{n:>12s}" for n in names)
    return "\n".join([head] + [f"{k:28s}" + "".join(f"{v[n]:12.4f}" for n in names) for k, v in rows.items()])


def test_trusted_metrics_over_the_whole_set(scoring):
    """The control group, with the five skin crops as one texture, still trusts texture statistics (registered
    metrics never: unregistered crops)."""
    rep = scoring["report"]
    assert {"ssim", "ms_ssim", "gmsd"}.isdisjoint(rep["trusted"])
    assert len(rep["trusted"]) >= 2, rep["trusted"]


def _record() -> dict:
    with open(RECORD, encoding="utf-8") as fh:
        return json.load(fh)


def _folds(record: dict) -> dict[str, dict]:
    """Each fold's parameters as the shipped preset's procedure ships a fit: with the record's cost "budget" (the
    distortion's first octaves only, fit_results.drop_distortion_octaves), so a fold is scored as its full fit ships."""
    octaves = record["budget"]["distortion_octaves"]
    return {f["held_out"]: fit_results.drop_distortion_octaves({**f["params"], **ORIGINAL}, octaves)
            for f in record["leave_one_out"]}


def _original_fit(record: dict) -> dict:
    """skin_fit.json's fit as it shipped before the refit: the fit, the literature octave, the cost budget."""
    expected = fit_results.drop_distortion_octaves({**record["fitted"], **record["literature_octave"]},
                                           record["budget"]["distortion_octaves"])
    return {**load_presets()["skin"]["ruga_microstructure"], **expected, **ORIGINAL}


#: The placement of each fold's fit on its held-out region (fit_results.choose_placement) is chosen on the fits' own
#: pattern seeds, then scored on HELD_OUT_SEEDS: the choice never sees the seeds it is scored on.
PLACEMENT_SEEDS = [0, 1]


def _placements(scoring, folds: dict[str, dict]) -> dict[str, dict]:
    """Each fold's fit placed on its held-out region: its contrast's direction turned by the best of
    fit_results.PLACEMENT_TURNS there, by that region's loss on PLACEMENT_SEEDS."""
    return {held: fit_results.choose_placement(p, lambda cands, h=held: [scoring["losses"](c, PLACEMENT_SEEDS)[h]
                                                                    for c in cands])
            for held, p in folds.items()}


def test_leave_one_out_beats_every_baseline(scoring):
    """Each fold's fit (on the four other skin exemplars), placed on the held-out exemplar, beats every baseline
    family, each at its best scale for that exemplar, on the held-out exemplar.

    Placed: the baselines are isotropic and each keeps its best scale for the held-out region; the fold keeps its
    fitted scale and gets its best orientation there (its contrast's direction turned by 0, 30, ... 150 degrees,
    chosen on other pattern seeds). The direction is where a region's lines run, which no fit on other regions
    can know: the forehead's lines cross the four other regions' by about 60-90 degrees (docs/evaluation.md,
    "Placement"). As fitted, the fold that never saw the forehead loses there to Voronoi F1 (printed below)."""
    folds = _folds(_record())
    assert sorted(folds) == sorted(SKINS)
    placed = _placements(scoring, folds)
    rows: dict[str, dict[str, float]] = {"fold fit, as fitted": {}, "fold fit, placed": {}, "turn (degrees)": {}}
    for fam in BASELINES:
        rows[fam] = {}
    failures = []
    for held, params in folds.items():
        rows["fold fit, as fitted"][held] = scoring["losses"](params)[held]
        loss = scoring["losses"](placed[held]["params"])[held]
        rows["fold fit, placed"][held] = loss
        rows["turn (degrees)"][held] = placed[held]["turn"]
        for fam in BASELINES:
            b = scoring["baselines"][held][fam]["loss"]
            rows[fam][held] = b
            if not loss < b:
                failures.append(f"{held}: placed fold {loss:.4f} vs {fam} {b:.4f}")
    print(_table(rows, list(folds)))
    assert not failures, "; ".join(failures)


def test_placement_does_not_rescue_a_pattern_unlike_skin(scoring):
    """The placement turns a pattern, it does not make one: the hand-tuned preset the fit replaced, placed on each
    region the same way, still loses to Voronoi F1 there."""
    hand_tuned = {**load_presets()["skin"]["ruga_microstructure"], **HAND_TUNED}
    placed = _placements(scoring, {n: hand_tuned for n in SKINS})
    losses = {n: scoring["losses"](placed[n]["params"])[n] for n in SKINS}
    print(_table({"hand-tuned skin, placed": losses,
                  "voronoi_f1": {n: scoring["baselines"][n]["voronoi_f1"]["loss"] for n in SKINS}}, list(SKINS)))
    for n in SKINS:
        assert losses[n] > scoring["baselines"][n]["voronoi_f1"]["loss"], n


def test_fitted_microstructure_beats_the_hand_tuned_preset_and_gabor(scoring):
    """What the fit does achieve, on the unseen seed: on every skin exemplar, the shipped preset and every fold's
    held-out fit are nearer than the hand-tuned preset it replaced (its parameters as of commit 918981f, written
    out here) and than the best isotropic Gabor noise."""
    hand_tuned = {**load_presets()["skin"]["ruga_microstructure"], **HAND_TUNED}
    old = scoring["losses"](hand_tuned)
    new = scoring["losses"](load_presets()["skin"]["ruga_microstructure"])
    held = {n: scoring["losses"](p)[n] for n, p in _folds(_record()).items()}
    print(_table({"hand-tuned skin (before the fit)": old, "shipped skin": new, "fold fit (held out)": held,
                  "gabor_iso": {n: scoring["baselines"][n]["gabor_iso"]["loss"] for n in SKINS}}, list(SKINS)))
    for n in SKINS:
        assert new[n] < old[n] and held[n] < old[n], n
        assert new[n] < scoring["baselines"][n]["gabor_iso"]["loss"], n


#: The hand-tuned skin microstructure the fit replaced (shaders/presets.json before the fit).
HAND_TUNED = {"cell_density": 2500, "jitter": 1.0, "sigma_t": 0.05, "furrow_profile": 1.0, "cell_octaves": 2,
              "cell_lacunarity": 2.5, "cell_gain": 0.35, "distortion": 0.25, "distortion_scale": 0.5, "tau_s": 0.2,
              "gabor_frequency": 800, "gabor_bandwidth": 1.0, "direction": [1, 0, 0], "pore_radius": 3e-05,
              "pore_depth": 4e-05, "distortion_octaves": 3, **ORIGINAL}


def test_shipped_skin_preset_beats_every_baseline(scoring):
    """The shipped preset (presets.json, the shaders' defaults; it saw all five regions, on other seeds) beats every
    baseline family, each at its best scale for that exemplar, on every skin exemplar, on unseen seeds."""
    losses = scoring["losses"](load_presets()["skin"]["ruga_microstructure"])
    rows = {"skin preset": losses, **{fam: {n: scoring["baselines"][n][fam]["loss"] for n in SKINS} for fam in BASELINES}}
    print(_table(rows, list(SKINS)))
    for n in SKINS:
        for fam in BASELINES:
            assert losses[n] < scoring["baselines"][n][fam]["loss"], (n, fam)


def test_original_fit_is_the_committed_fit():
    """skin_fit.json's fit as it shipped (before the refit): the fit's parameters, with the literature octave and the
    cost budget (the distortion's first octaves at their fitted displacements)."""
    record = _record()
    octave = record["literature_octave"]
    assert set(octave) == {"cell_octaves", "cell_lacunarity", "cell_gain"} and record["fitted"]["cell_octaves"] == 1
    original = _original_fit(record)
    # the drop keeps the kept octaves' displacements: sum_{k<n} g^k of 1 + g + g^2 of the fitted amplitude (g = 0.5)
    g, n = record["fitted"]["distortion_gain"], record["budget"]["distortion_octaves"]
    assert original["distortion_octaves"] == n == 1 and record["fitted"]["distortion_octaves"] == 3
    kept = sum(g ** k for k in range(n))
    assert original["distortion"] == pytest.approx(record["fitted"]["distortion"] * kept / (1 + g + g * g), rel=1e-5)
    # the added octave's cells: the literature's 100-250 um corneocyte clusters (plateaus 0.5 / density apart,
    # docs/evaluation.md), below the scan's 2-texel scale of 0.24 mm
    plateau = 0.5 / (original["cell_density"] * original["cell_lacunarity"])
    assert 100e-6 <= plateau <= 250e-6 and plateau < 2 * fit_setup.DEFAULT_TEXEL, plateau


def test_shipped_skin_preset_is_the_committed_refit():
    """presets.json's skin microstructure is skin_refit.json's: the refit's parameters over its start (the original
    fit in the new structure) and the choices it records; the strain response is not the fit's (the fit scores the
    rest pose, where the response changes nothing), nor are the furrows' shape and the finer octaves' edges
    (NOT_FITTED)."""
    with open(REFIT, encoding="utf-8") as fh:
        refit = json.load(fh)
    shipped = {k: v for k, v in load_presets()["skin"]["ruga_microstructure"].items() if k not in NOT_FITTED}
    iface = ShaderInterface.load("ruga_microstructure")

    def read(params: dict) -> dict:  # less the values the settings do not read (no preset carries those)
        return {k: v for k, v in params.items() if k not in iface.unread(params)}

    assert shipped == read(refit["shipped"])
    with open(os.path.join(DATA, "fit", "skin_refit_start.json"), encoding="utf-8") as fh:
        start = json.load(fh)["ruga_microstructure"]
    assert read({**start, **refit["fitted"], **refit["chosen"]}) == shipped
    assert shipped["furrow_measure"] == "distance" and shipped["pore_placement"] == "junctions"
    # furrows at least 40 um wide at half depth, the finer octave's inside the canyons' 10-25 um (Drutis et al. 2014)
    primary = shipped["sigma_t"] / shipped["cell_density"]
    fine = primary * shipped["cell_width_gain"] / shipped["cell_lacunarity"]
    assert primary >= 40e-6 and 10e-6 <= fine <= 25e-6, (primary, fine)


def test_refit_keeps_every_region(scoring):
    """On the seeds nothing chose on, the shipped (refitted) skin is no region's worse than the original fit by more
    than 0.02."""
    shipped = scoring["losses"](load_presets()["skin"]["ruga_microstructure"])
    original = scoring["losses"](_original_fit(_record()))
    print(_table({"shipped (refit)": shipped, "original fit": original}, list(SKINS)))
    for n in SKINS:
        assert shipped[n] <= original[n] + 0.02, (n, shipped[n], original[n])


def test_literature_octave_leaves_the_scan_scale_unchanged(scoring):
    """The octave added to the first fit from the literature, below the scan's resolution, changes its losses at
    the scan's texel by less than three other pattern seeds do (the objective's own noise). The refit chose its
    octave's furrow width with the octave in place (skin_refit.json): there the octave is part of the fit."""
    first = _original_fit(_record())
    with_octave = scoring["losses"](first)
    without = scoring["losses"]({**first, "cell_octaves": 1})
    other_seed = scoring["losses"](first, [s + len(HELD_OUT_SEEDS) for s in HELD_OUT_SEEDS])
    print(_table({"first fit": with_octave, "without the fine octave": without, "first fit, seeds 8-10": other_seed},
                 list(SKINS)))
    change = np.mean([abs(with_octave[n] - without[n]) for n in SKINS])
    noise = np.mean([abs(with_octave[n] - other_seed[n]) for n in SKINS])
    assert change < max(noise, 0.02), (change, noise)


@pytest.fixture(scope="module")
def cross(scoring):
    """Mean loss of the skin and leather presets over each group's exemplars."""
    presets = load_presets()
    rows = {}
    for name in ("skin", "leather"):
        losses = scoring["losses"](presets[name]["ruga_microstructure"])
        rows[name] = {"to skin": float(np.mean([losses[n] for n in SKINS])),
                      "to leather": float(np.mean([losses[n] for n in LEATHERS]))}
    print(_table(rows, ["to skin", "to leather"]))
    return rows


def test_leather_preset_is_nearer_to_leather_than_to_skin(cross):
    assert cross["leather"]["to leather"] < cross["leather"]["to skin"]


def test_skin_preset_is_nearer_to_skin_than_to_leather(cross):
    assert cross["skin"]["to skin"] < cross["skin"]["to leather"]
