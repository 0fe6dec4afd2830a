# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""``ruga iqa`` and the metric battery (rugakit.evaluate.texstats) against references: scikit-image's SSIM, power spectra
of synthetic noises with known spectra, identical inputs (perfect scores) and pixel-shuffled inputs (worse)."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest

from clihelp import REPO, ruga
from rugakit.evaluate import texstats as ts
from rugakit.evaluate import metrics

DATA = os.path.join(REPO, "data")
SKIN = os.path.join(DATA, "skin_forehead_disp_512.png")
GRASS = os.path.join(DATA, "control_grass.png")


def tool(*args: str) -> subprocess.CompletedProcess:
    """``tools/ruga ARGS`` through rugakit.cli.main; the evaluation commands are registered here when cli.py does
    not list them yet (the same parser, run and one-line error handling either way)."""
    code = ("import sys; from rugakit import cli; "
            "cli.COMMANDS.setdefault(sys.argv[1], (sys.argv[1], '')); sys.exit(cli.main(sys.argv[1:]))")
    from rugakit.cli import COMMANDS

    if args[0] in COMMANDS:
        return ruga(*args)
    env = dict(os.environ, PYTHONPATH=os.path.join(REPO, "tools"))
    return subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, env=env)


def one_line_error(proc: subprocess.CompletedProcess, command: str, *fragments: str) -> None:
    assert proc.returncode != 0, proc.stdout
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith(f"ruga {command}: error: "), lines[0]
    for f in fragments:
        assert f in lines[0], lines[0]


@pytest.fixture(scope="module")
def skin():
    return ts.Prep().apply(ts.load_grey(SKIN))


def power_law_noise(beta: float, seed: int, n: int = 256, stretch: float = 1.0) -> np.ndarray:
    """Gaussian noise with power spectrum |f|^-beta (periodic); ``stretch`` > 1 elongates it along x."""
    rng = np.random.default_rng(seed)
    f = np.hypot(np.fft.fftfreq(n)[:, None], stretch * np.fft.fftfreq(n)[None, :])
    f[0, 0] = 1.0
    amp = f ** (-beta / 2)
    amp[0, 0] = 0.0
    return np.real(np.fft.ifft2(np.fft.fft2(rng.normal(size=(n, n))) * amp))


def test_ssim_is_scikit_image_and_its_terms_reproduce_it(skin):
    from skimage.metrics import structural_similarity

    other = ts.Prep().apply(ts.load_grey(GRASS))
    a, b = skin[:128, :128], other[:128, :128]
    ref = structural_similarity(a, b, data_range=metrics.DATA_RANGE, gaussian_weights=True, sigma=1.5,
                                use_sample_covariance=False)
    assert ts.METRICS["ssim"].compare(a, b) == pytest.approx(ref, rel=1e-12)
    # MS-SSIM's own maps (needed for cs alone) reproduce scikit-image's mean SSIM exactly
    assert metrics.ssim_terms(a, b)[0] == pytest.approx(ref, rel=1e-9, abs=1e-12)
    noisy = a + 0.5 * np.random.default_rng(0).normal(size=a.shape)
    assert metrics.ssim_terms(a, noisy)[0] == pytest.approx(
        structural_similarity(a, noisy, data_range=metrics.DATA_RANGE, gaussian_weights=True, sigma=1.5,
                              use_sample_covariance=False), rel=1e-9)


def test_ms_ssim_reduces_to_ssim_at_one_scale_and_falls_with_noise(skin):
    a = skin[:24, :24]  # too small for a second 11 px window: one scale, MS-SSIM = SSIM
    b = a + 0.3 * np.random.default_rng(1).normal(size=a.shape)
    assert metrics.ms_ssim(a, b) == pytest.approx(metrics.ssim(a, b), rel=1e-9)
    x = skin[:128, :128]
    rng = np.random.default_rng(2)
    scores = [metrics.ms_ssim(x, x + s * rng.normal(size=x.shape)) for s in (0.0, 0.2, 0.5, 1.0)]
    assert scores[0] == pytest.approx(1.0)
    assert all(s1 > s2 for s1, s2 in zip(scores, scores[1:])), scores


def test_power_spectrum_distance_on_known_spectra():
    prep = ts.Prep(highpass=0, scale=1)  # the noises' spectra as synthesised
    ref = metrics.psd_features(prep.apply(power_law_noise(3.0, 0)))
    centres, _ = metrics.radial_psd(np.zeros((8, 8)) + 1.0)

    def analytic(beta: float) -> float:  # RMS log difference of the normalised power laws over the bins
        la, lb = -3.0 * np.log10(centres), -beta * np.log10(centres)
        la -= np.log10(np.sum(10 ** la))
        lb -= np.log10(np.sum(10 ** lb))
        return float(np.sqrt(np.mean((la - lb) ** 2)))

    d = {beta: metrics.psd_compare(ref, metrics.psd_features(prep.apply(power_law_noise(beta, 1))))
         for beta in (3.0, 2.5, 3.5, 2.0, 4.0, 1.0)}
    assert d[3.0] < 0.12, d  # the same spectrum, another realisation: periodogram noise only
    for beta in (2.5, 3.5, 2.0, 4.0, 1.0):
        assert d[beta] == pytest.approx(analytic(beta), abs=0.12), (beta, d[beta], analytic(beta))
        assert d[beta] > 2 * d[3.0]
    # ordered by spectral distance
    assert d[2.5] < d[2.0] < d[1.0] and d[3.5] < d[4.0]


@pytest.mark.parametrize("name", list(ts.METRICS))
def test_identical_is_perfect_and_shuffled_is_worse(skin, name):
    m = ts.METRICS[name]
    same = m.compare(m.features(skin), m.features(skin.copy()))
    assert same == pytest.approx(m.perfect, abs=1e-9)
    raw = ts.load_grey(SKIN)
    shuffled = ts.Prep().apply(np.random.default_rng(3).permutation(raw.ravel()).reshape(raw.shape))
    worse = m.compare(m.features(skin), m.features(shuffled))
    assert m.dissimilarity(worse) > m.dissimilarity(same) + 1e-3, (name, same, worse)


def test_texture_statistics_need_no_registration():
    """Translating a (periodic, stationary) texture barely moves a texture statistic; registered metrics see
    the shifted copy nearly as far away as the same pixels shuffled."""
    prep = ts.Prep()
    raw = power_law_noise(3.0, 4, 256, stretch=3.0)
    ref = prep.apply(raw)
    shifted = prep.apply(np.roll(raw, (128, 85), axis=(0, 1)))
    shuffled = prep.apply(np.random.default_rng(3).permutation(raw.ravel()).reshape(raw.shape))
    for m in ts.METRICS.values():
        f = m.features(ref)
        d_shift = m.dissimilarity(m.compare(f, m.features(shifted)))
        d_shuffled = m.dissimilarity(m.compare(f, m.features(shuffled)))
        if m.registered:
            assert d_shift > 0.5 * d_shuffled, m.name  # pixel-by-pixel: a shift is nearly as bad as noise
        else:
            assert d_shift < 0.25 * d_shuffled, m.name


def test_cli_table_json_heatmap(tmp_path):
    shuffled = tmp_path / "shuffled.png"
    from PIL import Image

    raw = np.asarray(Image.open(SKIN))
    Image.fromarray(np.random.default_rng(0).permutation(raw.ravel()).reshape(raw.shape)).save(shuffled)
    out_json, heat = tmp_path / "iqa.json", tmp_path / "iqa.png"
    proc = tool("iqa", SKIN, SKIN, str(shuffled), GRASS, "--json", str(out_json), "--heatmap", str(heat))
    assert proc.returncode == 0, proc.stderr
    print(proc.stdout)
    assert "index" in proc.stdout and "loss" in proc.stdout
    res = json.loads(out_json.read_text())
    kinds = {m["name"]: m["kind"] for m in res["metrics"]}
    assert set(kinds) == set(ts.METRICS) and kinds["ssim"] == "index" and kinds["swd"] == "loss"
    assert [os.path.basename(c["file"]) for c in res["candidates"]] == [os.path.basename(SKIN), "shuffled.png",
                                                                       "control_grass.png"]
    ident = res["candidates"][0]["values"]
    for name, v in ident.items():
        assert v == pytest.approx(ts.METRICS[name].perfect, abs=1e-9)
    img = Image.open(heat)
    assert img.format == "PNG" and img.size[0] > 600 and img.size[1] > 300
    assert not [p for p in os.listdir(tmp_path) if p.startswith(".")], "temporary files left behind"


def test_cli_capture_records_candidates_as_the_reference(tmp_path):
    """``--capture jpeg:90``: the candidates are scored as texstats.Capture records them at the reference's band
    depth (checked against that computation), the reference untouched; a bad spec is a one-line error."""
    out_plain, out_cap = tmp_path / "plain.json", tmp_path / "cap.json"
    assert tool("iqa", SKIN, GRASS, "--metrics", "psd,lbp", "--json", str(out_plain)).returncode == 0
    proc = tool("iqa", SKIN, GRASS, "--metrics", "psd,lbp", "--capture", "jpeg:90", "--json", str(out_cap))
    assert proc.returncode == 0, proc.stderr
    assert "recorded as 8-bit JPEG q90" in proc.stdout
    cap = ts.Capture(bits=8, jpeg=90)
    metrics = ts.select_metrics(["psd", "lbp"])
    ref, grass = ts.load_grey(SKIN), ts.load_grey(GRASS)
    want = ts.evaluate(ts.Prep().apply(ref), ts.Prep().apply(cap.apply(grass, cap.band(ref))), metrics)
    got = json.loads(out_cap.read_text())
    assert got["capture"] == cap.as_dict()
    assert got["candidates"][0]["values"] == pytest.approx(want, rel=1e-9)
    assert got["candidates"][0]["values"] != json.loads(out_plain.read_text())["candidates"][0]["values"]
    one_line_error(tool("iqa", SKIN, GRASS, "--capture", "gif"), "iqa", "capture 'gif'")


def test_cli_marks_untrusted_metrics(tmp_path):
    report = {"threshold": 0.9, "trusted": ["psd"], "metrics": {
        n: {"accuracy": 0.95 if n == "psd" else 0.5, "trusted": n == "psd", "different_median": 1.0}
        for n in ts.METRICS}}
    rep = tmp_path / "control.json"
    rep.write_text(json.dumps(report))
    proc = tool("iqa", SKIN, GRASS, "--trusted", str(rep), "--metrics", "psd,ssim")
    assert proc.returncode == 0, proc.stderr
    assert "UNTRUSTED" in proc.stdout and "trusted" in proc.stdout


def test_errors_are_one_line_and_leave_outputs_alone(tmp_path):
    out = tmp_path / "iqa.json"
    out.write_text("old\n")
    missing = tmp_path / "missing.png"
    proc = tool("iqa", SKIN, str(missing), "--json", str(out))
    one_line_error(proc, "iqa", str(missing), "no such file")
    truncated = tmp_path / "truncated.png"
    truncated.write_bytes(open(SKIN, "rb").read()[:4000])
    proc = tool("iqa", SKIN, str(truncated), "--json", str(out))
    one_line_error(proc, "iqa", str(truncated), "cannot read image")
    text = tmp_path / "notes.png"
    text.write_text("not an image\n")
    proc = tool("iqa", str(text), SKIN, "--json", str(out))
    one_line_error(proc, "iqa", str(text))
    tiny = tmp_path / "tiny.png"
    from PIL import Image

    Image.fromarray(np.zeros((20, 20), np.uint8) + 7).save(tiny)
    proc = tool("iqa", SKIN, str(tiny))
    one_line_error(proc, "iqa", str(tiny), "too small")
    proc = tool("iqa", SKIN)
    one_line_error(proc, "iqa", "candidate")
    proc = tool("iqa", SKIN, GRASS, "--metrics", "ssim,nope")
    one_line_error(proc, "iqa", "nope")
    proc = tool("iqa", SKIN, GRASS, "--heatmap", str(tmp_path / "no" / "dir" / "h.png"))
    one_line_error(proc, "iqa", "h.png", "does not exist")
    assert out.read_text() == "old\n"
    assert sorted(os.listdir(tmp_path)) == ["iqa.json", "notes.png", "tiny.png", "truncated.png"]


# ------------------------------------------------------------------------- capture (the forward model)
#: IJG's standard luminance quantisation table (ITU-T T.81 Annex K, Table K.1), row-major.
_K1 = np.array([16, 11, 10, 16, 24, 40, 51, 61, 12, 12, 14, 19, 26, 58, 60, 55, 14, 13, 16, 24, 40, 57, 69, 56,
                14, 17, 22, 29, 51, 87, 80, 62, 18, 22, 37, 56, 68, 109, 103, 77, 24, 35, 55, 64, 81, 104, 113, 92,
                49, 64, 78, 87, 103, 121, 120, 101, 72, 92, 95, 98, 112, 100, 103, 99], dtype=np.float64).reshape(8, 8)


def _jpeg_reference(codes: np.ndarray, quality: int) -> np.ndarray:
    """Baseline JPEG of a greyscale image in NumPy/SciPy (T.81: level shift, 8x8 orthonormal DCT-II, the K.1 table
    scaled by IJG's jpeg_quality_scaling, round, dequantise, inverse DCT), independent of libjpeg."""
    from scipy.fft import dctn, idctn

    scale = 5000.0 / quality if quality < 50 else 200.0 - 2.0 * quality
    table = np.clip(np.floor((_K1 * scale + 50.0) / 100.0), 1, 255)
    h, w = codes.shape
    blocks = (codes - 128.0).reshape(h // 8, 8, w // 8, 8).transpose(0, 2, 1, 3)
    coef = np.round(dctn(blocks, axes=(2, 3), norm="ortho") / table) * table
    out = idctn(coef, axes=(2, 3), norm="ortho").transpose(0, 2, 1, 3).reshape(h, w) + 128.0
    return np.clip(np.round(out), 0, 255)


def _smooth_field(seed: int, n: int = 256, sigma: float = 2.0) -> np.ndarray:
    from scipy import ndimage as ndi

    return ndi.gaussian_filter(np.random.default_rng(seed).normal(size=(n, n)), sigma, mode="wrap")


def test_capture_quantises_to_the_exemplars_band_depth():
    """8-bit capture: every value a code (k/255), the band's standard deviation in codes the exemplar's (one
    correction step: within 3 %), the height's sign kept (correlation with the input)."""
    x = 1e-4 * _smooth_field(1)
    for band in (0.85, 4.0):
        y = ts.Capture(bits=8).apply(x, band)
        codes = y * 255.0
        np.testing.assert_allclose(codes, np.round(codes), atol=1e-9)
        assert ts.Capture(bits=8).band(y) == pytest.approx(band, rel=0.03)
        assert np.corrcoef(x.ravel(), y.ravel())[0, 1] > (0.7 if band < 1 else 0.97)
    assert len(np.unique(ts.Capture(bits=8).apply(x, 0.85))) < 40  # a band of one code: few grey levels, as the scans


def test_capture_jpeg_is_baseline_jpeg():
    """jpeg:90's recording (Pillow's libjpeg) against a NumPy baseline-JPEG reference (T.81 K.1 table at IJG's
    quality scaling): the same codes up to the DCTs' rounding, at the scans' band depth and at a larger one; and a
    captured candidate shows the scans' block lattice, which a lossless 8-bit capture does not."""
    for band, seed in ((0.85, 2), (6.0, 3)):
        x = _smooth_field(seed)
        codes = np.clip(np.rint(127.5 + x * band / x.std()), 0, 255)
        got = ts.Capture(bits=8, jpeg=90).record(codes)
        diff = np.abs(_jpeg_reference(codes, 90) - got)
        # libjpeg's integer DCTs round differently: a coefficient at a quantiser's rounding edge moves a block by
        # a code or two; most pixels agree exactly (against this reference at quality 75 instead: 0.45-0.85 codes off
        # on average, 43-64 % of the pixels)
        assert diff.max() <= 2.0 and diff.mean() < 0.15 and (diff > 0).mean() < 0.15, (band, diff.max(), diff.mean())
        assert np.abs(got - codes).mean() > 0.05  # lossy: not the identity
    x = _smooth_field(2)
    assert ts.blockiness(ts.Capture(bits=8, jpeg=90).apply(x, 0.85)) > 1.8  # the scans: 2.08-3.16 (data/README.md)
    assert ts.blockiness(ts.Capture(bits=8).apply(x, 0.85)) < 1.3


def test_blockiness_of_known_lattices():
    """Block-constant N(0, 1) values plus N(0, s^2) noise per pixel: steps across the grid have mean
    sqrt(2/pi) sqrt(2 (1 + s^2)), inside sqrt(2/pi) sqrt(2) s, so the ratio is sqrt(1 + s^2) / s (10.05 at s = 0.1);
    a smooth field has none (about 1)."""
    rng = np.random.default_rng(3)
    s = 0.1
    blocks = np.kron(rng.normal(size=(64, 64)), np.ones((8, 8)))
    img = np.roll(blocks + s * rng.normal(size=blocks.shape), (3, 5), axis=(0, 1))  # any phase
    assert ts.blockiness(img) == pytest.approx(math.sqrt(1 + s * s) / s, rel=0.05)
    assert ts.blockiness(_smooth_field(4)) < 1.1


def test_capture_specs():
    assert ts.Capture.parse("jpeg:90") == ts.Capture(bits=8, jpeg=90)
    assert ts.Capture.parse("16bit") == ts.Capture(bits=16, jpeg=0)
    assert ts.Capture.parse("none") is None
    for bad in ("jpeg:0", "jpeg:101", "jpeg:x", "png", ""):
        with pytest.raises(ts.RugaError, match="capture"):
            ts.Capture.parse(bad)
    with pytest.raises(ts.RugaError, match="no texture"):
        ts.Capture().apply(np.ones((64, 64)), 0.85)
