# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""``ruga fit``: a small-budget fit of ruga_microstructure to two skin exemplars (analysis -> CMA-ES on the mean and
worst case, two worker processes baking in batch) with leave-one-out folds, its resumable log and preset output,
and the proof that the fitted preset beats the hand-made preset it starts from and the plain baselines (fBm, Voronoi F1,
isotropic Gabor noise) on the trusted metrics, scored on a pattern seed the fit never saw. The shipped presets
themselves are scored in test_fitted_presets.py."""

from __future__ import annotations

import json
import math
import os
import shutil
import time

import numpy as np
import pytest

from rugakit.evaluate import control, fit, fit_objective, fit_results, fit_setup, fit_workers
from rugakit.site.paths import resolve_shader
from rugakit.contract.interface import ShaderInterface
from rugakit.contract.presets import load_presets
from test_iqa import DATA, SKIN, one_line_error, tool

SCALP = os.path.join(DATA, "skin_scalp_left_384.png")
RES = 128  # candidate bakes: 128 px at the exemplar's 0.12 mm texel (15 mm patches)
GENERATIONS, POPSIZE = 4, 8
#: The fit starts from a hand-made preset far from skin: the shipped skin preset is itself a fit (of more
#: exemplars, with more budget), which this small one need not beat.
START = "rubber"
HELD_OUT_SEED = 5  # the fit bakes the preset's seed 0; the proof scores another realisation


@pytest.fixture(scope="module")
def fitted(tmp_path_factory):
    d = tmp_path_factory.mktemp("fit")
    shader = d / "ruga_microstructure.oso"  # one binary for every run here, even if the tree is rebuilt meanwhile
    shutil.copyfile(resolve_shader("ruga_microstructure"), shader)
    start = d / "start.json"
    proc = tool("analyze", SKIN, "-o", str(start))
    assert proc.returncode == 0, proc.stderr
    args = [SKIN, SCALP, "--shader", str(shader), "--preset", START, "--texture", "skin", "--start", str(start), "--res", str(RES),
            "--generations", str(GENERATIONS), "--popsize", str(POPSIZE), "--workers", "2", "--leave-one-out",
            "--place-held-out", "--log", str(d / "fit.jsonl"), "--json", str(d / "summary.json")]
    t0 = time.perf_counter()
    proc = tool("fit", *args, "-o", str(d / "fitted.json"))
    seconds = time.perf_counter() - t0
    assert proc.returncode == 0, proc.stderr
    print(proc.stdout, f"fit: {seconds:.1f} s")
    return {"dir": d, "shader": str(shader), "args": args, "stdout": proc.stdout, "stderr": proc.stderr, "seconds": seconds}


def test_fit_writes_a_preset_entry(fitted):
    entry = json.loads((fitted["dir"] / "fitted.json").read_text())
    base = load_presets()[START]
    assert set(entry) == set(base), "not the shape of a presets.json entry"
    assert isinstance(entry["description"], str) and "ruga fit" in entry["description"]
    assert entry["ruga_wrinkles"] == base["ruga_wrinkles"]
    fitted_micro = entry["ruga_microstructure"]
    iface = ShaderInterface.load("ruga_microstructure")
    assert not iface.unread(fitted_micro), "the entry carries values its settings do not read"
    start = base["ruga_microstructure"]
    read = [k for k, v in start.items() if k not in iface.unread({**fitted_micro, k: v})]
    assert [k for k in fitted_micro if k in start] == read  # the start preset's that the fit's settings read, in order
    proc = tool("info", "--json", "ruga_microstructure")
    params = {p["name"]: p for p in json.loads(proc.stdout) if not p["output"]}
    for k, v in entry["ruga_microstructure"].items():
        md = params[k]["metadata"]
        if isinstance(v, (int, float)) and "min" in md:
            assert md["min"] <= v <= md["max"], (k, v)
    d = entry["ruga_microstructure"]["direction"]
    assert math.hypot(d[0], d[1]) == pytest.approx(1.0, abs=1e-4) and d[2] == 0.0
    summary = json.loads((fitted["dir"] / "summary.json").read_text())
    # start (preset + analysis), plain preset, the generations
    assert summary["evaluated"] == 1 + 1 + GENERATIONS * POPSIZE
    assert summary["best"]["loss"] < summary["start"]["loss"] < summary["preset"]["loss"]
    assert f"ruga fit: generation {GENERATIONS}/{GENERATIONS}" in fitted["stderr"]  # progress
    assert "2 exemplars" in entry["description"]


def test_objective_is_mean_and_worst(fitted):
    """The logged loss is 0.5 mean + 0.5 worst of the exemplars' losses, each recomputed here from the logged
    per-exemplar metric values and the control scales (the mean of the normalised trusted metrics)."""
    summary = json.loads((fitted["dir"] / "summary.json").read_text())
    scales = {k: tuple(v) for k, v in summary["scales"].items()}
    best = summary["best"]
    assert sorted(best["values"]) == ["skin_forehead_disp_512", "skin_scalp_left_384"]
    per = []
    for values in best["values"].values():
        norm = [(fit_dissim(n, values[n]) - s) / (o - s) for n, (s, o) in scales.items()]
        per.append(sum(norm) / len(norm))
    assert best["loss"] == pytest.approx(0.5 * (per[0] + per[1]) / 2 + 0.5 * max(per), rel=1e-9)


def fit_dissim(name: str, value: float) -> float:
    """Distance from the perfect score: an index's 1 - value, a loss itself."""
    from rugakit.evaluate.texstats import METRICS

    return 1.0 - value if METRICS[name].kind == "index" else value


def test_leave_one_out_folds(fitted):
    """Each fold fits on the other exemplar alone and reports its best on the held-out one: the held-out loss is
    that exemplar's loss of the fold's best parameters, found again in the log."""
    summary = json.loads((fitted["dir"] / "summary.json").read_text())
    folds = summary["leave_one_out"]
    assert [f["held_out"] for f in folds] == ["skin_forehead_disp_512", "skin_scalp_left_384"]
    scales = {k: tuple(v) for k, v in summary["scales"].items()}
    logged = [json.loads(ln) for ln in (fitted["dir"] / "fit.jsonl").read_text().splitlines()]
    for f in folds:
        assert f["train"] == [n for n in summary["exemplars"] if n != f["held_out"]]
        # the start, the generations and the placement's six turns (turn 0, the best itself, from the log)
        assert f["evaluated"] + f["reused"] == 1 + GENERATIONS * POPSIZE + len(fit_results.PLACEMENT_TURNS)
        hits = [e for e in logged if e["params"] == f["params"]]
        assert hits, "the fold's best is not in the log"
        values = hits[0]["values"]
        assert fit_objective.exemplar_losses(values, scales)[f["held_out"]] == pytest.approx(f["held_out_loss"])
        # the fold's objective is the training exemplar's loss alone (mean = worst of one)
        assert fit_objective.exemplar_losses(values, scales)[f["train"][0]] == pytest.approx(f["train_loss"])
        # --place-held-out: each turn of the best's direction scored on the held-out exemplar, found in the log
        pl = f["placement"]
        for t, loss in pl["losses"].items():
            turned = fit_results.turn_direction(f["params"], float(t))
            got = [e for e in logged if e["params"] == turned]
            assert got, t
            assert fit_objective.exemplar_losses(got[0]["values"], scales)[f["held_out"]] == pytest.approx(loss)
        assert pl["losses"]["0"] == pytest.approx(f["held_out_loss"])
        assert pl["losses"][f"{pl['turn']:g}"] == min(pl["losses"].values()) == pl["loss"]
        assert pl["params"] == fit_results.turn_direction(f["params"], pl["turn"])
    assert "leave one out" in fitted["stdout"] and "placed" in fitted["stdout"]


def test_rerun_with_the_log_evaluates_nothing(fitted):
    d = fitted["dir"]
    lines = (d / "fit.jsonl").read_text().splitlines()
    summary = json.loads((d / "summary.json").read_text())
    n = summary["evaluated"] + sum(f["evaluated"] for f in summary["leave_one_out"])
    assert len(lines) == n and all(json.loads(ln)["key"] for ln in lines)
    proc = tool("fit", *fitted["args"], "-o", str(d / "again.json"), "--json", str(d / "again_summary.json"))
    assert proc.returncode == 0, proc.stderr
    assert f"0 evaluated, " in proc.stdout
    again = json.loads((d / "again_summary.json").read_text())
    assert again["leave_one_out"] == summary["leave_one_out"] or all(
        a["params"] == b["params"] for a, b in zip(again["leave_one_out"], summary["leave_one_out"]))
    assert (d / "again.json").read_bytes() == (d / "fitted.json").read_bytes()
    assert (d / "fit.jsonl").read_text().splitlines() == lines
    # (no wall-clock bound: "0 evaluated" already proves nothing was baked, and a timing bound failed on a
    # loaded machine, 112 s against half of a 194 s fit, while the rerun baked nothing)
    # a torn last line (an interrupted append) is ignored, and the evaluation it held is redone
    (d / "fit.jsonl").write_text("\n".join(lines[:-1]) + "\n" + lines[-1][:40])
    log = fit_workers.Log(str(d / "fit.jsonl"))
    assert log.skipped == 1 and len(log.entries) == n - 1


def test_fitted_beats_its_start_and_gabor_noise(fitted):
    """Scored on the trusted metrics against both exemplars (0.5 mean + 0.5 worst), on a pattern seed the fit never
    baked: the fit beats the preset it started from and isotropic Gabor noise at its best scale for each exemplar.
    fBm and Voronoi F1 are scored and printed, not asserted: 34 bakes are not expected to beat them (the shipped
    presets, fitted with a real budget, are held to every baseline in test_fitted_presets.py)."""
    entry = json.loads((fitted["dir"] / "fitted.json").read_text())
    summary = json.loads((fitted["dir"] / "summary.json").read_text())
    report = control.run_control(fit_setup.control_files([SKIN, SCALP], "skin", RES), RES)
    trusted = report["trusted"]
    assert trusted == summary["trusted"]  # the same control group as the fit's
    scales = fit_objective.control_scales(report)
    shader = fitted["shader"]
    exemplars = [["forehead", os.path.abspath(SKIN)], ["scalp", os.path.abspath(SCALP)]]
    config = {"exemplars": exemplars, "shader": shader, "shader_sha": fit_workers.file_digest(shader), "output": "micro_height",
              "res": RES, "texel": fit_setup.DEFAULT_TEXEL, "prep": {"highpass": 8.0, "scale": 2},
              "metrics": trusted, "pattern_seeds": [HELD_OUT_SEED], "threads": 2}
    worker = fit_workers.Worker(config)
    names = [n for n, _ in exemplars]

    def objective(losses: dict[str, float]) -> float:
        return fit_objective.set_loss(losses, names, 0.5)

    scores = {
        "fitted": objective(fit_objective.exemplar_losses(worker.evaluate(entry["ruga_microstructure"]), scales)),
        f"preset {START}": objective(fit_objective.exemplar_losses(
            worker.evaluate(load_presets()[START]["ruga_microstructure"]), scales)),
    }
    baselines = fit_results.score_baselines(exemplars, config, scales)
    for family in baselines["forehead"]:
        scores[family] = objective({n: baselines[n][family]["loss"] for n in names})
    print("\n".join(f"{k:40s} {v:.4f}" for k, v in scores.items()), f"\ntrusted: {', '.join(trusted)}")
    others = {k: v for k, v in scores.items() if k in (f"preset {START}", "gabor_iso")}
    assert len(scores) == 5 and len(others) == 2
    for name, loss in others.items():
        assert scores["fitted"] < loss, f"fitted {scores['fitted']:.4f} does not beat {name} {loss:.4f}"


def test_search_space_round_trip():
    dims = [fit_objective.Dim("cell_density", 100.0, 10000.0, True), fit_objective.Dim("sigma_t", 0.0, 0.3), fit_objective.Dim("direction", 0.0, 180.0)]
    for d, v in zip(dims, (2500.0, 0.05, [0.0, 1.0, 0.0])):
        u = d.unit(v)
        assert 0.0 <= u <= 1.0
        back = d.value(u)
        assert np.allclose(back, v, rtol=1e-5, atol=1e-5), (d.name, v, back)
    assert dims[2].value(dims[2].unit([0.0, -1.0, 0.0])) == [0.0, 1.0, 0.0]  # sign-free direction


def test_drop_distortion_octaves_keeps_the_kept_octaves_displacements():
    """fbm.h divides by the sum of the weights g^k: each octave's displacement is distortion g^k / sum_k g^k; dropping
    octaves must leave the kept ones' displacements as they were."""
    p = {"distortion": 0.3, "distortion_octaves": 4, "distortion_gain": 0.6, "cell_density": 400.0}

    def displacements(q):
        w = [q["distortion_gain"] ** k for k in range(q["distortion_octaves"])]
        return [q["distortion"] * x / sum(w) for x in w]

    for keep in (1, 2, 3, 4):
        d = fit_results.drop_distortion_octaves(p, keep)
        assert d["distortion_octaves"] == keep and d["cell_density"] == 400.0
        assert np.allclose(displacements(d), displacements(p)[:keep], rtol=1e-5)
    for bad in (0, 5):
        with pytest.raises(ValueError):
            fit_results.drop_distortion_octaves(p, bad)


def test_fit_errors(tmp_path):
    out = str(tmp_path / "f.json")
    proc = tool("fit", str(tmp_path / "none.png"), "-o", out)
    one_line_error(proc, "fit", "none.png", "no such file")
    proc = tool("fit", SKIN, "--params", "cell_density,nope", "-o", out)
    one_line_error(proc, "fit", "nope")
    proc = tool("fit", SKIN, "--params", "cell_octaves", "-o", out)
    one_line_error(proc, "fit", "cell_octaves", "only float parameters")
    proc = tool("fit", SKIN, "--bound", "sigma_t=1", "-o", out)
    one_line_error(proc, "fit", "--bound")
    proc = tool("fit", SKIN, "--preset", "velvet", "-o", out)
    one_line_error(proc, "fit", "velvet")
    proc = tool("fit", SKIN, "--negate", "leather", "-o", out)
    one_line_error(proc, "fit", "--negate", "leather")
    proc = tool("fit", SKIN, "--pattern-seeds", "0,x", "-o", out)
    one_line_error(proc, "fit", "--pattern-seeds", "integers")
    proc = tool("fit", SKIN, "--capture", "jpeg:900", "-o", out)
    one_line_error(proc, "fit", "jpeg:900", "1..100")
    proc = tool("fit", SKIN, "--capture", "chin=jpeg:90", "-o", out)
    one_line_error(proc, "fit", "--capture", "chin", "not an exemplar")
    proc = tool("fit", SKIN, "-o", str(tmp_path / "no" / "f.json"))
    one_line_error(proc, "fit", "does not exist")
    bad = tmp_path / "start.json"
    bad.write_text('{"ruga_microstructure": {"cells": 3}}')
    proc = tool("fit", SKIN, "--start", str(bad), "-o", out)
    one_line_error(proc, "fit", "start.json", "cells")
    assert sorted(os.listdir(tmp_path)) == ["start.json"]


def test_negated_exemplar_is_one_minus_the_image():
    """``--negate``'s reading (control.load_exemplar): height = 1 - grey, checked against the PNG's 8-bit values
    read by Pillow (an independent decoder), and the control group reads such a file the same way."""
    from PIL import Image

    leather = os.path.join(DATA, "leather037_roughness_512.png")
    raw = np.asarray(Image.open(leather).convert("L"), dtype=np.float64) / 255.0
    np.testing.assert_allclose(control.load_exemplar(leather), raw, atol=1e-6)
    np.testing.assert_allclose(control.load_exemplar(leather, negate=True), 1.0 - raw, atol=1e-6)
    files = [("leather", leather), ("skin", SKIN)]
    plain = control.run_control(files, 128)
    negated = control.run_control(files, 128, negate=[leather])
    assert [t.get("negated", False) for t in negated["textures"]] == [True, False]
    assert "negated" not in plain["textures"][0]
    # LBP's sign comparisons see the polarity: the leather-to-skin distances change
    assert plain["metrics"]["lbp"]["different_median"] != pytest.approx(negated["metrics"]["lbp"]["different_median"])


def test_capture_applies_to_the_named_exemplars():
    """``--capture`` items: without a name every exemplar, later items override earlier ones, ``none`` removes; the
    references then compare a candidate as each exemplar's recording would have stored it (and the others share
    the plain features)."""
    from rugakit.evaluate.texstats import Capture, Prep, compare_features, features_of, select_metrics

    names = ["skin", "leather"]
    jpeg = Capture(bits=8, jpeg=90).as_dict()
    assert fit_setup.parse_captures(["jpeg:90"], names, 8.0) == {"skin": jpeg, "leather": jpeg}
    assert fit_setup.parse_captures(["jpeg:90", "leather=none"], names, 8.0) == {"skin": jpeg}
    assert fit_setup.parse_captures(["skin,leather=8bit", "skin=jpeg:90"], names, 8.0) == {
        "skin": jpeg, "leather": Capture(bits=8).as_dict()}
    leather = os.path.join(DATA, "leather037_roughness_512.png")
    config = {"exemplars": [["skin", SKIN], ["leather", leather]], "prep": {"highpass": 8.0, "scale": 2},
              "metrics": ["psd", "lbp"], "capture": {"skin": jpeg}}
    refs = fit_workers.References(config)
    img = np.random.default_rng(0).normal(size=(128, 128))
    got = refs.compare(img, "noise")
    metrics, prep = select_metrics(["psd", "lbp"]), Prep()
    cap = Capture(**jpeg)
    skin_ref = features_of(prep.apply(control.load_exemplar(SKIN)), metrics)
    want_skin = compare_features(skin_ref, features_of(prep.apply(cap.apply(img, cap.band(control.load_exemplar(SKIN)))),
                                                       metrics), metrics)
    leather_ref = features_of(prep.apply(control.load_exemplar(leather)), metrics)
    want_leather = compare_features(leather_ref, features_of(prep.apply(img), metrics), metrics)
    assert got == {"skin": want_skin, "leather": want_leather}
    plain = fit_workers.References({**config, "capture": {}}).compare(img, "noise")
    assert plain["leather"] == got["leather"] and plain["skin"] != got["skin"]


def _toy_setup(tmp_path) -> "fit_setup.FitSetup":
    """A FitSetup over two float parameters whose evaluation is an analytic function (no renderer)."""
    ex = tmp_path / "a.txt"
    ex.write_text("exemplar")
    dims = [fit_objective.Dim("jitter", 0.0, 1.0), fit_objective.Dim("furrow_profile", 0.0, 1.0)]
    return fit_setup.FitSetup(exemplars=[("a", str(ex))], shader="toy", iface=None, base={"jitter": 0.2, "furrow_profile": 0.2},
                        preset_params={}, preset={}, preset_name="toy", dims=dims, config={"toy": 1},
                        scales={"psd": (0.0, 1.0)}, report={}, train=["a"])


def test_restarts_keep_the_best_of_every_search(tmp_path, monkeypatch):
    """``--restarts``: restart 1 is the single search (same candidates, replayed from the log), restart r starts at
    numpy's uniform draw from (seed, r), and the result is the best over all restarts. The landscape is a broad
    local well at the start (loss 0.5 at its bottom) and a narrow global well (loss 0) centred on restart 2's start,
    which neither the search from the start nor restart 3 reaches; psd is a loss, normalised here by (0, 1), so the objective is
    the function's value."""
    seed = 4
    b = np.random.default_rng([seed, 1]).uniform(0.0, 1.0, 2)  # restart 2's start, drawn independently of fit.py

    def landscape(p: dict) -> float:
        x = np.array([p["jitter"], p["furrow_profile"]])
        return float(min(0.5 + 2.0 * np.sum((x - 0.2) ** 2), 40.0 * np.sum((x - b) ** 2)))

    calls = []

    def fake_task(task):
        calls.append(task["params"])
        return {"key": task["key"], "values": {"a": {"psd": landscape(task["params"])}}, "seconds": 0.0}

    monkeypatch.setattr(fit, "evaluate_task", fake_task)
    fs = _toy_setup(tmp_path)
    assert np.allclose(fit.restart_start(2, seed, 1), b)
    log = fit_workers.Log(str(tmp_path / "log.jsonl"))
    one = fit.run_fit(fs, 3, 6, 0.1, seed, log, fit_workers.Pool(1))
    assert one["best"]["loss"] >= 0.5 and one["restarts"] == [one["best"]["loss"]]
    assert one["evaluated"] == 1 + 3 * 6 and one["reused"] == 0
    calls.clear()
    three = fit.run_fit(fs, 3, 6, 0.1, seed, log, fit_workers.Pool(1), restarts=3)
    # restart 1 is the single search, every candidate from the log; restarts 2 and 3 are new (start + 3 x 6 each)
    assert three["reused"] == 1 + 3 * 6 and three["evaluated"] == len(calls) == 2 * (1 + 3 * 6)
    assert three["restarts"][0] == one["best"]["loss"] and len(three["restarts"]) == 3
    assert three["best"]["loss"] == min(three["restarts"]) < 0.5  # the global well, found by restart 2
    assert three["restarts"][1] == three["best"]["loss"] < three["restarts"][2]  # not merely the last restart's
    starts = [e for e in log.entries.values() if e["label"].endswith("start") and e["label"] != "start"]
    assert sorted(e["label"] for e in starts) == ["restart 2/3 start", "restart 3/3 start"]
    for e in starts:
        r = int(e["label"].split()[1].split("/")[0]) - 1
        assert np.allclose(e["u"], np.random.default_rng([seed, r]).uniform(0.0, 1.0, 2))
    # reproducible: the same call on a fresh log gives the same best, a rerun on the full log evaluates nothing
    again = fit.run_fit(fs, 3, 6, 0.1, seed, fit_workers.Log(str(tmp_path / "fresh.jsonl")), fit_workers.Pool(1), restarts=3)
    assert again["best"]["params"] == three["best"]["params"]
    replay = fit.run_fit(fs, 3, 6, 0.1, seed, log, fit_workers.Pool(1), restarts=3)
    assert replay["evaluated"] == 0 and replay["best"]["params"] == three["best"]["params"]


def _noisy(p: dict, seeds: list[int]) -> float:
    """The finalists' landscape: a bowl (minimum 0 at (0.6, 0.4)) plus a ripple whose phase turns by 90 degrees per
    pattern seed, averaged over ``seeds`` as Worker.evaluate averages its bakes. Over seeds 0-3 the four phases
    cancel (sin + cos - sin - cos), so the objective over the pattern seeds 0, 1 and the finalist seeds 2, 3
    together is the bowl alone; over 0, 1 or over 2, 3 alone it is the bowl +- 0.06 (sin + cos)."""
    x = np.array([p["jitter"], p["furrow_profile"]])
    bowl = float(np.sum((x - np.array([0.6, 0.4])) ** 2))
    return bowl + float(np.mean([0.12 * math.sin(37.0 * x[0] + 23.0 * x[1] + s * math.pi / 2) for s in seeds]))


def _bowl(p: dict) -> float:
    return float((p["jitter"] - 0.6) ** 2 + (p["furrow_profile"] - 0.4) ** 2)


def test_finalists_choose_again_on_more_seeds(tmp_path, monkeypatch):
    """``--finalists N --finalist-seeds 2,3``: after the searches (both restarts), the N best distinct candidates by
    the objective on the pattern seeds 0, 1 are evaluated on seeds 2, 3, and the lowest objective over all four
    seeds wins. On :func:`_noisy` that objective is the noise-free bowl, so the winner must be the finalist nearest
    (0.6, 0.4) by :func:`_bowl`, computed here from the parameters; the landscape is made so that the pick by seeds
    0, 1 alone (the search's best) and the pick by seeds 2, 3 alone are both other candidates. The finalists are
    checked against the log (the N lowest pattern-seed objectives of distinct candidates, recomputed from the
    parameters), and the re-scoring is logged like any evaluation: a rerun bakes nothing, a stopped run resumes."""
    seed, n, gens, pop = 11, 8, 3, 6
    calls: list[tuple[dict, list[int]]] = []

    def fake_task(task):
        seeds = task["config"]["pattern_seeds"]
        calls.append((task["params"], seeds))
        return {"key": task["key"], "values": {"a": {"psd": _noisy(task["params"], seeds)}}, "seconds": 0.0}

    monkeypatch.setattr(fit, "evaluate_task", fake_task)
    import dataclasses

    fs = dataclasses.replace(_toy_setup(tmp_path), config={"toy": 1, "pattern_seeds": [0, 1]})
    plain_log = fit_workers.Log(str(tmp_path / "plain.jsonl"))
    plain = fit.run_fit(fs, gens, pop, 0.15, seed, plain_log, fit_workers.Pool(1), restarts=2)
    off = fit.run_fit(fs, gens, pop, 0.15, seed, fit_workers.Log(None), fit_workers.Pool(1), restarts=2, finalists=0,
                      finalist_seeds=[2, 3])
    assert plain["finalists"] is None and off["finalists"] is None and off["best"] == plain["best"]  # 0: off

    log = fit_workers.Log(str(tmp_path / "log.jsonl"))
    calls.clear()
    res = fit.run_fit(fs, gens, pop, 0.15, seed, log, fit_workers.Pool(1), restarts=2, finalists=n, finalist_seeds=[2, 3])
    assert res["restarts"] == plain["restarts"]  # the searches are untouched
    rec = res["finalists"]
    assert rec["pattern_seeds"] == [0, 1] and rec["seeds"] == [2, 3]
    searched = [e for e in log.entries.values() if e["label"] != "finalists"]
    finals = [e for e in log.entries.values() if e["label"] == "finalists"]
    assert len(finals) == n == len(rec["candidates"]) and len(calls) == len(searched) + n
    assert all(s == [2, 3] for _, s in calls[-n:]) and all(s == [0, 1] for _, s in calls[:-n])
    # the finalists: the n lowest objectives on seeds 0, 1 among the distinct candidates of both restarts
    by_pattern = sorted(searched, key=lambda e: _noisy(e["params"], [0, 1]))
    assert [c["params"] for c in rec["candidates"]] == [e["params"] for e in by_pattern[:n]]
    assert {e["label"].split(" generation")[0] for e in by_pattern[:n]} == {"restart 1/2", "restart 2/2"}  # both
    for c in rec["candidates"]:
        assert c["loss"] == pytest.approx(_noisy(c["params"], [0, 1]), abs=1e-12)
        assert c["finalist_loss"] == pytest.approx(_noisy(c["params"], [2, 3]), abs=1e-12)
        assert c["pooled_loss"] == pytest.approx(_bowl(c["params"]), abs=1e-12)
    cands = [c["params"] for c in rec["candidates"]]
    right = min(range(n), key=lambda i: _bowl(cands[i]))
    by_finalist_seeds = min(range(n), key=lambda i: _noisy(cands[i], [2, 3]))
    assert right != 0 and by_finalist_seeds != right  # the landscape discriminates the three rules
    assert plain["best"]["params"] == cands[0]  # the search's own best is the pattern seeds' pick
    assert rec["winner"] == right and res["best"]["params"] == cands[right]
    assert res["best"]["loss"] == pytest.approx(_bowl(cands[right]), abs=1e-12)
    assert res["best"]["seeds"] == [0, 1, 2, 3] and res["best"]["pattern_loss"] == rec["candidates"][right]["loss"]

    # replay: nothing evaluated; a run stopped during the re-scoring resumes with the finalists it lacks
    calls.clear()
    again = fit.run_fit(fs, gens, pop, 0.15, seed, fit_workers.Log(log.path), fit_workers.Pool(1), restarts=2, finalists=n,
                        finalist_seeds=[2, 3])
    assert not calls and again["evaluated"] == 0 and again["finalists"] == rec and again["best"] == res["best"]
    lines = (tmp_path / "log.jsonl").read_text().splitlines()
    (tmp_path / "stopped.jsonl").write_text("\n".join(lines[:-3]) + "\n")  # the last 3 finalists not yet baked
    calls.clear()
    resumed = fit.run_fit(fs, gens, pop, 0.15, seed, fit_workers.Log(str(tmp_path / "stopped.jsonl")), fit_workers.Pool(1),
                          restarts=2, finalists=n, finalist_seeds=[2, 3])
    assert resumed["evaluated"] == len(calls) == 3 and all(s == [2, 3] for _, s in calls)
    assert resumed["finalists"] == rec and resumed["best"]["params"] == res["best"]["params"]


def test_finalist_seeds_errors(tmp_path):
    """--finalist-seeds must be disjoint from the pattern seeds (the default: the preset's seed, 0 for skin) and
    goes with --finalists N; all refused before any work."""
    out = str(tmp_path / "f.json")
    proc = tool("fit", SKIN, "--pattern-seeds", "0,1", "--finalists", "4", "--finalist-seeds", "2,1", "-o", out)
    one_line_error(proc, "fit", "--finalist-seeds", "disjoint", "1")
    proc = tool("fit", SKIN, "--finalists", "4", "--finalist-seeds", "0,5", "-o", out)
    one_line_error(proc, "fit", "--finalist-seeds", "disjoint")
    proc = tool("fit", SKIN, "--finalists", "4", "-o", out)
    one_line_error(proc, "fit", "--finalists", "--finalist-seeds")
    proc = tool("fit", SKIN, "--finalist-seeds", "2,3", "-o", out)
    one_line_error(proc, "fit", "--finalist-seeds", "--finalists")
    proc = tool("fit", SKIN, "--finalists", "4", "--finalist-seeds", "2,x", "-o", out)
    one_line_error(proc, "fit", "--finalist-seeds", "integers")
    assert os.listdir(tmp_path) == []


def test_turn_direction_turns_about_the_normal():
    """turn_direction rotates the direction in the rest plane (x, y) by the angle, counter-clockwise, keeping its
    length and z; closed forms for the quarter and sixth turns."""
    p = {"direction": [1.0, 0.0, 0.0], "jitter": 0.5}
    assert fit_results.turn_direction(p, 90)["direction"] == pytest.approx([0.0, 1.0, 0.0], abs=1e-9)
    assert fit_results.turn_direction(p, 30)["direction"] == pytest.approx([math.sqrt(3) / 2, 0.5, 0.0], abs=1e-6)
    q = fit_results.turn_direction({"direction": [0.6, 0.8, 0.25]}, 150)
    a = math.radians(150)
    assert q["direction"] == pytest.approx([0.6 * math.cos(a) - 0.8 * math.sin(a),
                                           0.6 * math.sin(a) + 0.8 * math.cos(a), 0.25], abs=1e-6)
    assert fit_results.turn_direction(p, 0) == p and fit_results.turn_direction(p, 60)["jitter"] == 0.5
    assert fit_results.PLACEMENT_TURNS == (0, 30, 60, 90, 120, 150)  # the half turn, since the direction's sign is irrelevant


def test_placement_picks_the_turn_nearest_the_regions_lines(tmp_path, monkeypatch):
    """``run_fit(place=...)`` (a fold's ``--place-held-out``): after the search, the best's direction is turned by
    each of PLACEMENT_TURNS and scored on the held-out exemplar alone; the lowest wins. The landscape: exemplar
    "a" (trained on) wants the direction at 20 degrees, "b" (held out) at 100 degrees (loss sin^2 of the angle off
    it, sign-free), so from a fit at about 20 degrees the placement must turn by 90 (to 110, 10 off; 60 would be 80,
    20 off). Its losses are b's, computed here from the turned parameters; the training never sees b; the
    placement is logged (a rerun evaluates nothing) and scored again on the finalist seeds."""
    import dataclasses

    def angle(p: dict) -> float:
        return math.degrees(math.atan2(p["direction"][1], p["direction"][0]))

    def off(p: dict, want: float) -> float:
        return math.sin(math.radians(angle(p) - want)) ** 2

    def fake_task(task):
        p = task["params"]
        return {"key": task["key"], "values": {"a": {"psd": off(p, 20.0) + (p["jitter"] - 0.5) ** 2},
                                                "b": {"psd": off(p, 100.0) + (p["jitter"] - 0.5) ** 2}},
                "seconds": 0.0}

    monkeypatch.setattr(fit, "evaluate_task", fake_task)
    toy = _toy_setup(tmp_path)
    fs = dataclasses.replace(toy, exemplars=[("a", toy.exemplars[0][1]), ("b", toy.exemplars[0][1])], train=["a"],
                             dims=[fit_objective.Dim("jitter", 0.0, 1.0), fit_objective.Dim("direction", 0.0, 180.0)],
                             base={"jitter": 0.2, "direction": [1.0, 0.0, 0.0]},
                             config={"toy": 1, "pattern_seeds": [0, 1]})
    log = fit_workers.Log(str(tmp_path / "log.jsonl"))
    res = fit.run_fit(fs, 6, 8, 0.2, 3, log, fit_workers.Pool(1), place="b")
    best = res["best"]["params"]
    assert abs(angle(best) - 20.0) < 12.0, angle(best)  # the fit found a's lines, not b's
    pl = res["placement"]
    assert pl["turn"] == 90 and list(pl["losses"]) == ["0", "30", "60", "90", "120", "150"]
    for t, v in pl["losses"].items():
        turned = fit_results.turn_direction(best, float(t))
        assert v == pytest.approx(off(turned, 100.0) + (best["jitter"] - 0.5) ** 2, abs=1e-9), t
    assert pl["params"] == fit_results.turn_direction(best, 90) and pl["direction"] == pl["params"]["direction"]
    assert "finalist_loss" not in pl
    again = fit.run_fit(fs, 6, 8, 0.2, 3, fit_workers.Log(log.path), fit_workers.Pool(1), place="b")
    assert again["evaluated"] == 0 and again["placement"] == pl
    with_finalists = fit.run_fit(fs, 6, 8, 0.2, 3, fit_workers.Log(log.path), fit_workers.Pool(1), place="b", finalists=3,
                                 finalist_seeds=[2, 3])
    wp = with_finalists["placement"]
    assert wp["finalist_seeds"] == [2, 3]
    assert wp["finalist_loss"] == pytest.approx(off(wp["params"], 100.0) + (wp["params"]["jitter"] - 0.5) ** 2)
    assert fit.run_fit(fs, 6, 8, 0.2, 3, log, fit_workers.Pool(1))["placement"] is None  # off unless asked


def test_place_held_out_errors(tmp_path):
    """--place-held-out places leave-one-out folds and turns 'direction': refused before any work otherwise."""
    out = str(tmp_path / "f.json")
    proc = tool("fit", SKIN, SCALP, "--place-held-out", "-o", out)
    one_line_error(proc, "fit", "--place-held-out", "--leave-one-out")
    assert os.listdir(tmp_path) == []
