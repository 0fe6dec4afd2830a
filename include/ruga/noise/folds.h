// SPDX-License-Identifier: BSD-3-Clause
// Copyright Contributors to the Ruga Project.
//
// The Gabor fold field (fold_noise "gabor"): the unit-variance Gabor sum n (noise/gabor.h) through a crease map
// that turns a near-sinusoidal field into narrow valleys between broad crests as the compression grows, with the
// subharmonic of period doubling past the localisation onset, and its exact gradient. Derived in
// docs/derivations/fold-fields.md ("The Gabor option", "Fold localisation"):
//     y(n) = (n - s (sqrt(1 + n^2) - C1)) / S(s),  C1 = E[sqrt(1 + n^2)],  S(s) = sqrt(1 + (2 - C1^2) s^2)
// monotone and concave for 0 <= s < 1, with zero mean and unit variance for n ~ N(0, 1), so rho keeps its meaning;
//     beta(eps) = localisation sqrt(max(eps / eps_pd - 1, 0)),   n' = (n + beta m) / sqrt(1 + beta^2)
// with m the negative-weight kernels at half the carrier (Brau et al. 2011, Nature Phys. 7, 56; Pocivavsek et al.
// 2008, Science 320, 912), the rms height raised by sqrt((1 + beta^2) / (1 + beta^2 / 4)) for the length condition.

#ifndef RUGA_NOISE_FOLDS_H
#define RUGA_NOISE_FOLDS_H

#include "ruga/filter/footprint.h"
#include "ruga/noise/gabor.h"

#define RUGA_FOLD_C1 1.3545308064813264        // E[sqrt(1 + n^2)], n ~ N(0, 1)
#define RUGA_FOLD_VAR2 0.1652462942930475      // 2 - C1^2
#define RUGA_FOLD_SHARP_MAX 0.95               // s < 1 keeps y monotone

// The crease profile y(n) and its derivative dy/dn (above).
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

// beta(eps): the subharmonic's share at shortening eps (above); 0 up to the onset eps_pd.
float ruga_fold_localisation(float eps, float eps_pd, float localisation)
{
    float t = eps / max(eps_pd, 1e-6) - 1.0;
    return t > 0.0 ? max(localisation, 0.0) * sqrt(t) : 0.0;
}

// The rms height factor that keeps the folds taking up the compressed length with the subharmonic (above).
float ruga_fold_localised_gain(float beta)
{
    float b2 = beta * beta;
    return sqrt((1.0 + b2) / (1.0 + 0.25 * b2));
}

// The fold kernel at carrier frequency f (cycles per domain unit) on an impulse grid laid out for f_grid (the
// finite-strain wavelength, response/film.h (6): f follows the strain, f_grid the material only, so the impulses stay
// put as f changes; the spectrum is then centred at f with the spread of f_grid), its crests curved by kappa along
// crest_dir (gabor.h, "Curved crests"; kappa = 0: straight, crest_dir unused). kappa is bounded to radii beyond the
// kernel's reach R = r L (its cell size), where the circles' centre stays outside every kernel reaching the point,
// and is 0 where the bend across the reach, kappa R^2 / 2, is under 1e-3 of a wavelength (a straight field's float
// residue: the curved carrier costs a few ns an impulse). Shared by the Gabor and the phasor fold fields.
ruga_gabor_params ruga_fold_kernel(float f, float f_grid, float bandwidth, float impulses, int seed, float L,
                                   int dims, float kappa, vector crest_dir)
{
    ruga_gabor_params g = ruga_gabor_setup_crest(f_grid, bandwidth, impulses, seed, dims, L);
    g.f = max(f, 1e-6);
    float reach = g.r * g.L;
    g.kappa = fabs(kappa) * reach * reach * f_grid < 2e-3 ? 0.0 : clamp(kappa, -0.99 / reach, 0.99 / reach);
    g.tc = crest_dir;
    return g;
}

// The domain point with the micro-movement: a small, high-frequency drift of the folds with time, on the grid's
// scale (its own slope is left out of the gradient).
point ruga_fold_drift(point q, float f_grid, float micro_movement, float micro_time)
{
    if (micro_movement > 0.0)
        return q + (micro_movement / f_grid) * (vector(noise("perlin", q * (0.5 * f_grid), micro_time)) - vector(0.5));
    return q;
}

// The Gabor fold field: rms amplitude `amp` at frequency f, crest elongation L, sharpness s, on the domain point q
// (rest pose, or scaled st when dims = 2) across direction dir (unit); the kernel as ruga_fold_kernel. Faded by
// the footprint filter (gain at f, Lagae & Drettakis 2011); the sharpness fades with it (the crease's harmonics are
// the first the footprint loses). Returns the height amp gain y(n(q')), q' the drifted point, and its exact
// gradient with respect to q' (grad), the filter gain, and the Gabor parameters for the bump-to-roughness.
// beta > 0 adds the subharmonic of period doubling (fold localisation, above), with share beta^2 / (1 + beta^2) of
// the variance before the profile; beta = 0 gives the field without it exactly.
float ruga_fold_field_gabor(float amp, float f, float f_grid, float s, float beta, float bandwidth, float impulses,
                            int seed, float L, int dims, point q, vector dir, float kappa, vector crest_dir,
                            vector dqdx, vector dqdy, float filter_width, float micro_movement, float micro_time,
                            output vector grad, output float gain, output ruga_gabor_params g)
{
    grad = vector(0);
    gain = 1.0;
    float gain_sub = 1.0;
    if (filter_width > 0.0) {
        float fv = ruga_footprint_variance(dqdx, dqdy, dir, filter_width);
        gain = ruga_filter_gain(fv, f);
        if (beta > 0.0)
            gain_sub = ruga_filter_gain(fv, 0.5 * f);  // the subharmonic is filtered at its own frequency
    }
    g = ruga_fold_kernel(f, f_grid, bandwidth, impulses, seed, L, dims, kappa, crest_dir);
    if (!(amp * gain > 0.0))  // early out: nothing compressed, or nothing the footprint can resolve
        return 0.0;
    point qm = ruga_fold_drift(q, f_grid, micro_movement, micro_time);
    vector gn;
    float n;
    if (beta > 0.0) {
        // n' = (n + beta (gain_sub / gain) m) / sqrt(1 + beta^2): unit variance where both are resolved; the
        // subharmonic fades with its own gain (>= gain) as the footprint grows
        ruga_gabor_acc a = ruga_gabor_sums(g, qm, dir, RUGA_GABOR_SUB, dims);
        n = a.re;
        gn = a.gre;
        float bs = beta * gain_sub / gain;
        float inv = 1.0 / sqrt(1.0 + beta * beta);
        n = (n + bs * a.hre) * inv;
        gn = (gn + bs * a.hgre) * inv;
    } else {
        n = dims == 2 ? ruga_gabor2(g, qm, dir, gn) : ruga_gabor3(g, qm, dir, gn);
    }
    float dy;
    float y = ruga_fold_profile(n, s * gain, dy);
    grad = gn * (amp * gain * dy);
    return amp * gain * y;
}

#endif  // RUGA_NOISE_FOLDS_H
