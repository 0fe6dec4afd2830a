# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""Score a ``ruga fit --leave-one-out --json`` summary on pattern seeds of one's choosing, with the ruler of
``tests/tools/test_fitted_presets.py`` (its ``scoring`` fixture: the control group over the whole set, one renderer
holding every exemplar, the baselines each at its best scale per exemplar), and write the tables as JSON.

Each fold's parameters are scored on its held-out region as fitted and placed there (as
``test_leave_one_out_beats_every_baseline`` does: the placement chosen on the fits' pattern seeds 0 and 1), the
full fit on all five regions beside the shipped ``skin`` preset; every loss is the mean over one seed triple.
The baselines are generated images of a fixed realisation (``fit_results.baseline_images``), so they do not depend on
the pattern seeds. Run (a measurement, not a test; it bakes 3 patches per candidate per seed triple)::

    FIT_SUMMARY=build/fit/skin256f10_summary.json FIT_OUT=build/fit/held_out.json FIT_SEEDS=5-7,20-22,23-25 \\
    RUGA_BUILD_DIR=build PYTHONPATH=tools build/venv/bin/python -m pytest -q -s -p no:cacheprovider \\
        tests/tools/held_out_scores.py

``FIT_SHEET`` (optional): a PNG of the placement, per region: the scan, the fold's fit as fitted and placed
(micro_height, the first seed of the first triple, the central 192 px, high-passed as docs/images/fit_candidates.png).

``FIT_COMPARE`` (optional): more records to score the same way, ``LABEL=PATH[:KEY]`` comma-separated, where KEY
names the record's entry holding {region: params} of the folds and {"full": params} (``rescored_finalists``)
or, without KEY, the record's ``leave_one_out`` list and ``fitted`` params.
"""

from __future__ import annotations

import json
import math
import os
import sys
import time
from typing import Any

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
for p in (os.path.join(REPO, "tools"), os.path.join(REPO, "tests", "tools")):
    if p not in sys.path:
        sys.path.insert(0, p)

from rugakit.site.bpyenv import ensure_bpy_site  # noqa: E402

ensure_bpy_site()

from rugakit.evaluate import fit_objective, fit_results  # noqa: E402
from rugakit.contract.presets import load_presets  # noqa: E402
from test_fitted_presets import BASELINES, PLACEMENT_SEEDS, SKINS, _placements, _table, scoring  # noqa: E402,F401


def _seed_sets(text: str) -> list[list[int]]:
    """``5-7,20-22`` -> [[5, 6, 7], [20, 21, 22]]."""
    out = []
    for item in text.split(","):
        lo, _, hi = item.partition("-")
        out.append(list(range(int(lo), int(hi or lo) + 1)))
    return out


def _record(path: str, key: str | None) -> tuple[dict[str, Any], dict[str, dict[str, Any]]]:
    """(full fit params, {held-out region: fold params}) from a summary or a committed record."""
    with open(path, encoding="utf-8") as fh:
        rec = json.load(fh)
    if key:
        folds = {n: p for n, p in rec[key].items() if n not in ("full", "about")}
        return rec[key]["full"], folds
    full = rec["best"]["params"] if "best" in rec else rec["fitted"]
    stems = {os.path.splitext(os.path.basename(p))[0]: n for n, p in SKINS.items()}  # ruga fit names them by stem
    return full, {stems.get(f["held_out"], f["held_out"]): f["params"] for f in rec["leave_one_out"]}


def test_score_held_out(scoring):
    summary = os.environ["FIT_SUMMARY"]
    seed_sets = _seed_sets(os.environ.get("FIT_SEEDS", "5-7"))
    records = {"finalists": (summary, None)}
    for item in filter(None, os.environ.get("FIT_COMPARE", "").split(",")):
        label, _, rest = item.partition("=")
        path, _, key = rest.partition(":")
        records[label] = (path, key or None)
    shipped = load_presets()["skin"]["ruga_microstructure"]
    names = list(SKINS)
    baselines = {n: {fam: {"variant": scoring["baselines"][n][fam]["variant"],
                           "loss": scoring["baselines"][n][fam]["loss"]} for fam in BASELINES} for n in names}
    losses = scoring["losses"]  # memoised: a candidate scored on a seed triple is baked once

    t0 = time.perf_counter()
    out: dict[str, Any] = {"baselines": baselines, "seed_sets": seed_sets, "records": {}, "shipped": {},
                           "placement_seeds": PLACEMENT_SEEDS}
    placements = {label: _placements(scoring, _record(path, key)[1]) for label, (path, key) in records.items()}
    for seeds in seed_sets:
        tag = f"{seeds[0]}-{seeds[-1]}"
        ship = losses(shipped, seeds)
        out["shipped"][tag] = {"losses": ship, "objective": fit_objective.set_loss(ship, names, 0.5)}
        for label, (path, key) in records.items():
            full, folds = _record(path, key)
            assert sorted(folds) == sorted(names), (label, sorted(folds))
            as_fitted = {n: losses(p, seeds)[n] for n, p in folds.items()}
            held = {n: losses(placements[label][n]["params"], seeds)[n] for n in folds}
            whole = losses(full, seeds)
            verdict = {n: {fam: held[n] < baselines[n][fam]["loss"] for fam in BASELINES} for n in names}
            r = out["records"].setdefault(label, {"path": os.path.relpath(path, REPO), "key": key, "seeds": {},
                                                  "turns": {n: pl["turn"] for n, pl in placements[label].items()}})
            r["seeds"][tag] = {"fold_held_out": held, "fold_held_out_as_fitted": as_fitted, "fold_beats": verdict,
                               "every_fold_beats_every_baseline": all(all(v.values()) for v in verdict.values()),
                               "full_fit": whole, "full_fit_objective": fit_objective.set_loss(whole, names, 0.5)}
            print(f"\n{label}, seeds {tag}")
            print(_table({"fold fit, as fitted": as_fitted, "fold fit, placed": held, "full fit": whole,
                          "shipped skin": ship,
                          **{fam: {n: baselines[n][fam]["loss"] for n in names} for fam in BASELINES}}, names))
            print(f"objective (0.5 mean + 0.5 worst): full fit {fit_objective.set_loss(whole, names, 0.5):.4f}, shipped "
                  f"{fit_objective.set_loss(ship, names, 0.5):.4f}; every fold, placed, beats every baseline: "
                  f"{r['seeds'][tag]['every_fold_beats_every_baseline']}")
    if os.environ.get("FIT_SHEET"):
        _placement_sheet(scoring, _record(summary, None)[1], placements["finalists"], seed_sets[0][0],
                         os.environ["FIT_SHEET"])
    out["trusted"] = scoring["report"]["trusted"]
    out["seconds"] = round(time.perf_counter() - t0, 1)
    with open(os.environ["FIT_OUT"], "w", encoding="utf-8") as fh:
        json.dump(out, fh, indent=1)


def _placement_sheet(scoring: dict[str, Any], folds: dict[str, dict[str, Any]], placed: dict[str, dict[str, Any]],
                     seed: int, path: str, size: int = 192) -> None:
    """Columns: the regions; rows: the scan, the fold's fit as fitted, placed, and placed as that scan was recorded
    (what the statistics compare; demo._scan_captures), each its seed-``seed`` bake."""
    from rugakit.show.demo import _exemplar_tiles, _scan_captures
    from rugakit.io.sheet import contact_sheet, save_image
    from rugakit.evaluate.texstats import Prep, display

    prep = Prep(highpass=8.0, scale=1)
    names = list(SKINS)
    files = tuple(os.path.basename(SKINS[n]) for n in names)  # data/ files, in the columns' order
    captures = dict(zip(names, _scan_captures(files)))
    tiles, labels = _exemplar_tiles(files, size, prep)
    for row in ("as fitted", "placed", "placed, recorded"):
        for n in names:
            params = folds[n] if row == "as fitted" else placed[n]["params"]
            img = scoring["worker"].bake(dict(params, seed=seed))
            if row == "placed, recorded":
                cap, band = captures[n]
                img = cap.apply(img, band, n)
            y0 = (img.shape[0] - size) // 2
            tiles.append(display(prep.apply(img[y0:y0 + size, y0:y0 + size], n)))
            d = params["direction"]
            turn = f"turn {placed[n]['turn']:g}, " if row != "as fitted" else ""
            what = {"as fitted": "'s fold, as fitted", "placed": "'s fold, placed", "placed, recorded": ", recorded"}[row]
            labels.append(f"{n}{what}\n{turn}direction {math.degrees(math.atan2(d[1], d[0])) % 180:.0f} deg")
    save_image(contact_sheet(tiles, labels, len(names), "Each skin region and the fit that never saw it: as fitted, "
                             f"placed, placed and recorded as that scan ({size * 0.12:.0f} mm at 0.12 mm/px, "
                             f"high-passed, seed {seed})"), path)
