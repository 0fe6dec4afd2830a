# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""The control group that decides which metrics to trust (``ruga control``, ``ruga iqa --control``)."""

from __future__ import annotations

import itertools
import json
import os

import numpy as np
import pytest

from rugakit.evaluate import control
from rugakit.evaluate import texstats as ts
from test_iqa import one_line_error, power_law_noise, tool


def test_control_report_on_the_exemplars(tmp_path):
    """The report over the repository's exemplar copies: it runs, and it shows which metrics are trusted."""
    out = tmp_path / "control.json"
    proc = tool("control", "--json", str(out))
    assert proc.returncode == 0, proc.stderr
    print(proc.stdout)  # the report itself (pytest -s, or the ctest log on failure)
    rep = json.loads(out.read_text())
    assert set(rep["metrics"]) == set(ts.METRICS)
    assert [t["name"] for t in rep["textures"]] == [n for n, _ in control.DEFAULT_SET]
    assert rep["triplets"] == 5 * 12 * 16  # 5 textures x 4 crops: 12 ordered same-texture pairs x 16 others
    for name, m in rep["metrics"].items():
        assert 0.0 <= m["accuracy"] <= 1.0
        assert m["trusted"] == (m["accuracy"] >= rep["threshold"]), name
        assert ("UNTRUSTED" if not m["trusted"] else "trusted") in next(
            ln for ln in proc.stdout.splitlines() if ln.startswith(name + " "))
    assert rep["trusted"] == [n for n, m in rep["metrics"].items() if m["trusted"]]
    # crops of one texture are not registered: the pixel-by-pixel metrics cannot be trusted for textures
    for name in ("ssim", "ms_ssim", "gmsd"):
        assert not rep["metrics"][name]["trusted"], name
    # enough texture statistics survive to fit against
    assert len(rep["trusted"]) >= 3, rep["trusted"]
    assert f"trusted: {', '.join(rep['trusted'])}" in proc.stdout


def test_iqa_control_prints_the_same_report(tmp_path):
    out = tmp_path / "c.json"
    proc = tool("iqa", "--control", "--crop", "256", "--metrics", "psd,lbp", "--json", str(out))
    assert proc.returncode == 0, proc.stderr
    rep = json.loads(out.read_text())
    assert set(rep["metrics"]) == {"psd", "lbp"}
    assert "a metric is trusted when" in proc.stdout


def _synthetic_set(tmp_path):
    """Three clearly different stationary textures as 16-bit PNGs: fine noise, coarse noise, a grating."""
    from PIL import Image

    n = 256
    y, x = np.mgrid[0:n, 0:n]
    rng = np.random.default_rng(5)
    textures = {
        "fine": power_law_noise(1.0, 1, n),
        "coarse": power_law_noise(4.0, 2, n),
        "grating": np.sin(2 * np.pi * (x * 0.8 + y * 0.6) / 12.0) + 0.3 * rng.normal(size=(n, n)),
    }
    files = []
    for name, img in textures.items():
        g = (img - img.min()) / np.ptp(img)
        path = tmp_path / f"{name}.png"
        Image.fromarray((g * 65535).astype(np.uint16)).save(path)
        files.append((name, str(path)))
    return files


def test_triplet_accuracy_by_brute_force(tmp_path):
    files = _synthetic_set(tmp_path)
    metrics = ts.select_metrics("psd,ssim")
    rep = control.run_control(files, crop=128, metrics=metrics, threshold=0.9)
    # recompute the psd accuracy from scratch: every (a, b same texture, c other texture) triplet
    prep = ts.Prep()
    crops = [(name, prep.apply(c)) for name, path in files for c in control.grid_crops(ts.load_grey(path), 128)]
    m = ts.METRICS["psd"]
    feats = [m.features(c) for _, c in crops]
    right = total = 0
    for (i, (ta, _)), (j, (tb, _)), (k, (tc, _)) in itertools.product(enumerate(crops), repeat=3):
        if i == j or ta != tb or tc == ta:
            continue
        dab, dac = m.compare(feats[i], feats[j]), m.compare(feats[i], feats[k])
        right += 1.0 if dab < dac else 0.5 if dab == dac else 0.0
        total += 1
    assert total == rep["triplets"] == 3 * 12 * 8
    assert rep["metrics"]["psd"]["accuracy"] == pytest.approx(right / total)
    # such different textures: the spectrum tells them apart, SSIM of unregistered crops cannot
    assert rep["metrics"]["psd"]["accuracy"] == 1.0 and rep["trusted"] == ["psd"]
    assert rep["metrics"]["ssim"]["accuracy"] < 0.9


def test_texture_of_several_images_counts_once(tmp_path):
    """A texture given as two images (twice the crops) is one texture: the accuracy is the mean of the
    per-texture accuracies, each recomputed here by brute force over its own triplets."""
    files = _synthetic_set(tmp_path)
    extra = tmp_path / "fine_b.png"
    from PIL import Image

    g = power_law_noise(1.0, 9, 256)
    Image.fromarray(((g - g.min()) / np.ptp(g) * 65535).astype(np.uint16)).save(extra)
    files.append(("fine", str(extra)))
    m = ts.METRICS["psd"]
    rep = control.run_control(files, crop=128, metrics=[m], threshold=0.9)
    prep = ts.Prep()
    crops = [(name, m.features(prep.apply(c))) for name, path in files for c in control.grid_crops(ts.load_grey(path), 128)]
    per = {}
    for tex in ("fine", "coarse", "grating"):
        right = total = 0.0
        for (i, (ta, fa)), (j, (tb, fb)), (k, (tc, fc)) in itertools.product(enumerate(crops), repeat=3):
            if ta != tex or i == j or tb != tex or tc == tex:
                continue
            dab, dac = m.compare(fa, fb), m.compare(fa, fc)
            right += 1.0 if dab < dac else 0.5 if dab == dac else 0.0
            total += 1
        per[tex] = right / total
    assert rep["metrics"]["psd"]["per_texture"] == pytest.approx(per)
    assert rep["metrics"]["psd"]["accuracy"] == pytest.approx(sum(per.values()) / 3)
    assert rep["triplets"] == 8 * 7 * 8 + 2 * (4 * 3 * 12)  # fine: 8 crops x 7 x 8 others; the others: 12 x 12
    text = control.format_report(rep)
    head = next(ln for ln in text.splitlines() if ln.startswith("metric"))
    assert "fine x8" in text and head.split().count("fine") == 1  # one column per texture, not per image


def test_control_errors(tmp_path):
    files = _synthetic_set(tmp_path)
    proc = tool("control", files[0][1])
    one_line_error(proc, "control", "at least two textures")
    proc = tool("control", files[0][1], str(tmp_path / "gone.png"))
    one_line_error(proc, "control", "gone.png", "no such file")
    proc = tool("control", files[0][1], files[1][1], "--crop", "200")
    one_line_error(proc, "control", "fewer than two 200 px crops")
    proc = tool("control", f"a={files[0][1]}", f"a={files[1][1]}")
    one_line_error(proc, "control", "distinct names")
    bad = tmp_path / "bad.json"
    bad.write_text("{}")
    proc = tool("iqa", files[0][1], files[1][1], "--trusted", str(bad))
    one_line_error(proc, "iqa", "bad.json", "not a control-group report")
    assert not [p for p in os.listdir(tmp_path) if p.startswith(".")]
