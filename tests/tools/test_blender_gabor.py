# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""rugakit.evaluate.blender_gabor: Blender's Gabor Texture baked on the rest pose of compress_sweep, against facts that do not
come from the module: the wavelength the scene's rest width and the requested frequency imply, the range of an
argument, the envelope statistics of a Gaussian sum (Rayleigh) and of a phasor field (Tricard et al. 2019), and
the rest pose (a pattern glued to it does not move between frames).

The plane is 0.2 m wide at rest and its UV map spans it, so a bake of res pixels has a pitch of 0.2 / res rest
metres; 250 cycles per metre is a 4 mm wavelength.
"""

from __future__ import annotations

import numpy as np
import pytest

from rugakit.reference import folds as folds_ref
from rugakit.evaluate.blender_gabor import GaborSession, bake_gabor

RES = 256
FREQUENCY = 250.0  # cycles per metre of rest length
DX = 0.2 / RES  # rest metres per pixel


@pytest.fixture(scope="module")
def bakes():
    session = GaborSession(threads=2)
    frame8 = bake_gabor("compress_sweep", frame=8, res=RES, frequency=FREQUENCY, session=session)
    frame1 = bake_gabor("compress_sweep", frame=1, res=RES, frequency=FREQUENCY, session=session)
    return frame8, frame1


def test_arrays(bakes):
    out, _ = bakes
    for key in ("value", "phase", "intensity", "profile"):
        assert out[key].shape == (RES, RES) and out[key].dtype == np.float64, key
        assert np.isfinite(out[key]).all(), key
    assert out["coverage"].all(), "the plane's UV chart covers the whole square"
    assert out["value"].std() > 0.05, "the Gabor value is not flat"


@pytest.mark.parametrize("key", ["value", "profile"])
def test_wavelength_along_x(bakes, key):
    """The spectral peak along x (the direction) is 1 / frequency = 4 mm. (The peak of one realisation scatters by
    about +-5 % over seed offsets, this one is 2.4 % short; the band's centroid is checked tighter below.)"""
    out, _ = bakes
    wl = folds_ref.spectral_peak_wavelength(out[key], DX)
    assert abs(wl / (1.0 / FREQUENCY) - 1.0) < 0.05, f"{key}: dominant wavelength {wl * 1e3:.3f} mm, not 4 mm"


def test_band_centroid_and_orientation(bakes):
    """The row spectrum's power-weighted mean frequency over 0.4-1.6 f is f within 2 %, and the crests run across x:
    along y (the crests) the spectral peak is far longer than 4 mm."""
    value = bakes[0]["value"]
    n = value.shape[1]
    vc = value - value.mean(axis=1, keepdims=True)
    power = (np.abs(np.fft.rfft(vc * np.hanning(n)[None, :], axis=1)) ** 2).mean(axis=0)
    k = np.fft.rfftfreq(n, d=DX)
    band = (k > 0.4 * FREQUENCY) & (k < 1.6 * FREQUENCY)
    centroid = float((power[band] * k[band]).sum() / power[band].sum())
    assert abs(centroid / FREQUENCY - 1.0) < 0.02, f"band centroid {centroid:.1f} cycles/m"
    assert folds_ref.spectral_peak_wavelength(value.T, DX) > 4.0 / FREQUENCY


def test_phase_range(bakes):
    phase = bakes[0]["phase"]
    assert phase.min() >= -np.pi - 1e-6 and phase.max() <= np.pi + 1e-6
    assert phase.max() - phase.min() > 0.9 * 2 * np.pi, "the phase spans its circle"


def test_profile_is_the_phasor_profile_of_the_phase(bakes):
    out, _ = bakes
    r = 0.23
    expect = -sum(r ** (n - 1) * np.cos(n * out["phase"]) for n in range(1, 5))
    expect /= np.sqrt(0.5 * sum(r ** (2 * n - 2) for n in range(1, 5)))
    np.testing.assert_allclose(out["profile"], expect, atol=1e-12)


def test_envelopes(bakes):
    """A sum of random Gabor kernels is a Gaussian-like field: its band's envelope varies as a Rayleigh modulus
    does (CV 0.52 for a narrow band). The profile of the phase has a constant amplitude except near the phase's
    singularities: its fundamental's envelope varies less."""
    out, _ = bakes
    cv_value = folds_ref.envelope_cv(out["value"])
    cv_profile = folds_ref.envelope_cv(out["profile"])
    print(f"envelope CV: value {cv_value:.3f}, profile {cv_profile:.3f}")
    assert cv_value > 0.4
    assert cv_profile < cv_value


def test_pattern_lives_on_the_rest_pose(bakes):
    """Frame 1 (at rest) and frame 8 (30 % shorter along x) bake the same pattern over UV space: it is evaluated on
    the rest pose, which the deformation does not change."""
    frame8, frame1 = bakes
    for key in ("value", "intensity"):
        np.testing.assert_allclose(frame8[key], frame1[key], atol=1e-5, err_msg=key)
    dphase = np.angle(np.exp(1j * (frame8["phase"] - frame1["phase"])))  # across the +-pi cut
    assert np.abs(dphase).max() < 1e-4
