// SPDX-License-Identifier: BSD-3-Clause
// Copyright Contributors to the Ruga Project.
//
// Fold morphology (issue #16): the crease profile that turns a near-sinusoidal wrinkle field into narrow
// valleys between broad crests as the compression grows, with its exact derivative.
//
// Why a profile map. A stiff film on a soft foundation buckles first into a sinusoid (Allen 1969; Chen &
// Hutchinson 2004); compressed further the profile loses its up-down symmetry: the valleys narrow and deepen
// while the crests broaden (period doubling and the wrinkle-to-fold transition: Brau et al. 2011, Nature
// Phys. 7, 56; Pocivavsek et al. 2008, Science 320, 912; creases: Hohlfeld & Mahadevan 2011, PRL 106,
// 105702; Jin, Auguste, Hayward & Suo 2015, J. Appl. Mech. 82, 061008). Real skin lines show the same
// shape: negative height skewness (narrow dark valleys). A monotone, concave map y(n) of the unit-variance
// Gabor field n does exactly this and keeps every crest where it was (same zero set ordering, same
// orientation, same wavelength): it compresses the positive lobes and stretches the negative ones.
//
//     y(n) = (n - s (sqrt(1 + n^2) - C1)) / S(s),        0 <= s < 1
//     y'(n) = (1 - s n / sqrt(1 + n^2)) / S(s)  >  (1 - s) / S(s) > 0      (monotone)
//     y''(n) = -s / ((1 + n^2)^(3/2) S(s))  <  0                           (concave: narrow valleys)
//
// For n ~ N(0, 1) (the Gabor field is near-Gaussian for 8+ impulses per kernel; Lagae et al. 2009, Sec. 3):
//     C1 = E[sqrt(1 + n^2)] = 1.3545308  (Gauss-Hermite, 200 nodes: tools/rugakit/folds_ref.py)
// so E[y] = 0, and as n and sqrt(1 + n^2) - C1 are uncorrelated (odd times even),
//     Var[y] S^2 = 1 + s^2 (E[1 + n^2] - C1^2) = 1 + s^2 (2 - C1^2),  S(s) = sqrt(1 + 0.1652463 s^2)
// so y keeps unit variance and zero mean: rho keeps its meaning (the height's standard deviation).
// Its skewness (NumPy, same quadrature) is -0.34 at s = 0.2, -0.50 at s = 0.3, -0.66 at s = 0.4.
// s = 0 is the identity (today's symmetric Gabor profile, bit for bit up to the 1/S(0) = 1 factor).

#ifndef RUGA_NOISE_FOLDS_H
#define RUGA_NOISE_FOLDS_H

#include "ruga/filter/footprint.h"
#include "ruga/noise/gabor.h"

#define RUGA_FOLD_C1 1.3545308064813264        // E[sqrt(1 + n^2)], n ~ N(0, 1)
#define RUGA_FOLD_VAR2 0.1652462942930475      // 2 - C1^2
#define RUGA_FOLD_SHARP_MAX 0.95               // s < 1 keeps y monotone

// The crease profile y(n) and its derivative dy/dn (see above).
float ruga_fold_profile(float n, float s, output float dydn)
{
    float sc = clamp(s, 0.0, RUGA_FOLD_SHARP_MAX);
    float inv = 1.0 / sqrt(1.0 + RUGA_FOLD_VAR2 * sc * sc);
    float q = sqrt(1.0 + n * n);
    dydn = (1.0 - sc * n / q) * inv;
    return (n - sc * (q - RUGA_FOLD_C1)) * inv;
}

// Sharpness s as the folds develop: 0 at the onset `eps0` (near-sinusoidal wrinkles just past the
// threshold), `crease` at `eps1` (full development) and beyond; a smoothstep between, so s is C1 in the
// strain and the folds sharpen without a visible jump as a face animates.
float ruga_fold_sharpness(float eps, float eps0, float eps1, float crease)
{
    float t = clamp((eps - eps0) / max(eps1 - eps0, 1e-6), 0.0, 1.0);
    return clamp(crease, 0.0, RUGA_FOLD_SHARP_MAX) * t * t * (3.0 - 2.0 * t);
}

// One fold field: rms amplitude `amp` at frequency f (cycles per domain unit), crest elongation L, sharpness s,
// on the domain point q (rest pose, or scaled st when dims = 2) across direction dir (unit). Faded by the
// footprint filter (gain at f, Lagae & Drettakis 2011); the sharpness fades with it (the crease's harmonics are
// the first the footprint loses). Returns the height amp gain y(n(q')), q' = q + the micro-movement drift, and
// its exact gradient with respect to q' (grad; the drift's own slope, below micro_movement, is left out as
// it always was), the filter gain, and the Gabor parameters for the bump-to-roughness.
// The carrier frequency f may differ from f_grid, the frequency the impulse grid, the envelope and the
// normalisation are laid out for (the finite-strain wavelength, response.h (6): f follows the strain, f_grid the
// material only, so the impulses stay put as f changes); the spectrum is then centred at f with the spread of f_grid.
float ruga_fold_field_carrier(float amp, float f, float f_grid, float s, float bandwidth, float impulses, int seed,
                              float L, int dims, point q, vector dir, vector dqdx, vector dqdy, float filter_width,
                              float micro_movement, float micro_time,
                              output vector grad, output float gain, output ruga_gabor_params g)
{
    grad = vector(0);
    gain = 1.0;
    if (filter_width > 0.0)
        gain = ruga_filter_gain(ruga_footprint_variance(dqdx, dqdy, dir, filter_width), f);
    g = ruga_gabor_setup_crest(f_grid, bandwidth, impulses, seed, dims, L);
    g.f = max(f, 1e-6);  // the carrier (= f_grid unless the wavelength follows the strain)
    if (!(amp * gain > 0.0))  // early out: nothing compressed, or nothing the footprint can resolve
        return 0.0;
    point qm = q;
    if (micro_movement > 0.0)  // small, high-frequency drift of the folds with time (on the grid's scale)
        qm += (micro_movement / f_grid) * (vector(noise("perlin", q * (0.5 * f_grid), micro_time)) - vector(0.5));
    vector gn;
    float n = dims == 2 ? ruga_gabor2(g, qm, dir, gn) : ruga_gabor3(g, qm, dir, gn);
    float dy;
    float y = ruga_fold_profile(n, s * gain, dy);
    grad = gn * (amp * gain * dy);
    return amp * gain * y;
}

// One fold field at one frequency f (carrier and grid alike).
float ruga_fold_field(float amp, float f, float s, float bandwidth, float impulses, int seed, float L, int dims,
                      point q, vector dir, vector dqdx, vector dqdy, float filter_width,
                      float micro_movement, float micro_time,
                      output vector grad, output float gain, output ruga_gabor_params g)
{
    return ruga_fold_field_carrier(amp, f, f, s, bandwidth, impulses, seed, L, dims, q, dir, dqdx, dqdy, filter_width,
                                   micro_movement, micro_time, grad, gain, g);
}

#endif  // RUGA_NOISE_FOLDS_H
