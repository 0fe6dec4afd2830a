# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""``ruga bench --quick`` runs and writes a valid record (a benchmark is not a test: no timing asserted)."""

from __future__ import annotations

import json
import math

from clihelp import ruga

KEYS = ("wrinkles_vs_osl_gabor", "wrinkles_vs_blender_gabor", "microstructure_vs_blender_gabor",
        "network_vs_blender_gabor", "displacement_memory_ratio", "displacement_time_ratio")


def test_bench_quick_writes_valid_json(tmp_path):
    out, png = tmp_path / "bench.json", tmp_path / "bench.png"
    proc = ruga("bench", "--quick", "--repeats", "1", "--json", str(out), "--png", str(png))
    assert proc.returncode == 0, proc.stderr[-2000:]
    rec = json.loads(out.read_text())
    for k in KEYS:
        assert k in rec["ratios"], f"ratios.{k} missing"
        v = rec["ratios"][k]
        assert v is None or (isinstance(v, float) and math.isfinite(v) and v >= 0), f"ratios.{k} = {v}"
    for name, r in rec["plane"].items():
        assert r["min_s"] > 0 and r["median_s"] >= r["min_s"] and r["ns_per_sample_median"] >= 0, name
    assert rec["machine"]["blender"] and rec["machine"]["osl"].startswith("1.") and rec["settings"]["res"] == 256
    assert {"bump", "displacement", "image_rmse"} <= rec["displacement"].keys()
    assert rec["harness"]["warm_bakes_per_s"] > 0
    assert png.stat().st_size > 1000
    growth = {(g["shader"], g["param"]) for g in rec["growth"]}
    assert {("ruga_wrinkles", "impulses"), ("ruga_microstructure", "cell_octaves"),
            ("ruga_microstructure", "distortion_octaves"), ("network", "resolution")} <= growth, growth
    res = sorted(g["value"] for g in rec["growth"] if g["param"] == "resolution")
    assert res == [64, 128, 256], f"network resolutions {res}"
    assert all(math.isfinite(g["ns_per_sample"]) and g["ns_per_sample"] >= 0 for g in rec["growth"])
