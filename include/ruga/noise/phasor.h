// SPDX-License-Identifier: BSD-3-Clause
// Copyright Contributors to the Ruga Project.
//
// The phasor fold field (fold_noise "phasor"): the phase of the complex sum of the fold kernels drives a periodic
// crease profile, so every crest has the same height (Tricard, Efremov, Zanni, Neyret, Martinez & Lefebvre 2019,
// "Procedural Phasor Noise", ACM TOG 38(4) 57). Derived in docs/derivations/fold-fields.md ("The phasor field");
// what the code does:
//  - G = sum_i w_i env_i(x) exp(i 2 pi f xd_i) (noise/gabor.h, RUGA_GABOR_PHASOR); cos phi = Re G / |G|,
//    sin phi = Im G / |G|, grad phi = (Re G grad Im G - Im G grad Re G) / |G|^2: no atan2. Even in d.
//  - At the phase vortices (|G| -> 0) the profile is blended out by b = 1 - exp(-I / I0), I = |G|^2 / Var(Re G),
//    which keeps the bump finite there (b grad phi bounded by 1 / I0).
//  - The profile p_r(phi) = -sum_{n=1..4} r^(n-1) cos(n phi) / rms(p_r), valleys at phi = 0, the truncated Poisson
//    kernel (a Stokes-like expansion of post-buckling: Cao & Hutchinson 2012; Hutchinson 2013; the crease of
//    Hohlfeld & Mahadevan 2011 as r -> 1): unit variance, so rho and the physical amplitude keep their meaning.
//  - The footprint filter fades harmonic n by g^(n^2) (g the fundamental's gain); what it removes goes to the
//    bump-to-roughness at the removed harmonics' rms frequency.
//  - Period doubling (Brau et al. 2011): the same kernels at half the carrier give a second phase psi
//    (RUGA_GABOR_PHASOR_HALF) and the subharmonic 2 q = -(cos psi + cos(phi - psi)), 0 on the crests, mixed in as
//    y = (p + beta 2 q) / sqrt(1 + beta^2).

#ifndef RUGA_NOISE_PHASOR_H
#define RUGA_NOISE_PHASOR_H

#include "ruga/filter/footprint.h"
#include "ruga/noise/folds.h"
#include "ruga/noise/gabor.h"

#define RUGA_PHASOR_I0 0.002          // the vortex blend's intensity scale, in units of Var(Re G) (E[I] = 2)
#define RUGA_PHASOR_HARMONICS 4      // harmonics of the crease profile
#define RUGA_PHASOR_CREASE_MAX 0.5   // the ratio's bound: the truncated tail is under r^4 / (1 - r) of the first

#define RUGA_FOLD_NOISE_PHASOR 0
#define RUGA_FOLD_NOISE_GABOR 1

// A phasor's phase where its intensity allows: the blend b (above), cos and sin of the phase, b grad phi and
// grad b, from the normalised sums re + i im and their gradients.
void ruga_phasor_phase(float re, vector gre, float im, vector gim, output float b, output float cphi,
                       output float sphi, output vector bgphi, output vector gb)
{
    float I = re * re + im * im;
    float x = I / RUGA_PHASOR_I0;
    float ex = exp(-x);
    b = 1.0 - ex;
    // b / I = (1 - exp(-x)) / (x I0), its limit 1 / I0 at the vortex (the series 1 - x/2 below 1e-4)
    float bI = x > 1e-4 ? b / I : (1.0 - 0.5 * x) / RUGA_PHASOR_I0;
    bgphi = bI * (re * gim - im * gre);
    gb = (2.0 * ex / RUGA_PHASOR_I0) * (re * gre + im * gim);
    float inv = I > 0.0 ? 1.0 / sqrt(I) : 0.0;
    cphi = I > 0.0 ? re * inv : 1.0;
    sphi = im * inv;
}

// rms of the unfiltered profile p_r (variance sum r^(2n-2) / 2).
float ruga_phasor_profile_rms(float r)
{
    float r2 = r * r;
    return sqrt(0.5 * (1.0 + r2 * (1.0 + r2 * (1.0 + r2))));
}

// The harmonic gains g^(n^2), n = 1..4, from the fundamental's g.
void ruga_phasor_gains(float g, output float g1, output float g2, output float g3, output float g4)
{
    float gg = g * g;
    float g4_ = gg * gg;
    float g8 = g4_ * g4_;
    g1 = g;
    g2 = g4_;
    g3 = g8 * g;
    g4 = g8 * g8;
}

// The filtered profile sum_n r^(n-1) g_n (-cos n phi) and its derivative in phi, from cos phi, sin phi.
float ruga_phasor_profile(float c1, float s1, float r, float g, output float dp)
{
    float g1, g2, g3, g4;
    ruga_phasor_gains(g, g1, g2, g3, g4);
    float a2 = r * g2, a3 = r * r * g3, a4 = r * r * r * g4;
    float c2 = 2.0 * c1 * c1 - 1.0, s2 = 2.0 * s1 * c1;
    float c3 = c2 * c1 - s2 * s1, s3 = s2 * c1 + c2 * s1;
    float c4 = 2.0 * c2 * c2 - 1.0, s4 = 2.0 * s2 * c2;
    dp = g1 * s1 + 2.0 * a2 * s2 + 3.0 * a3 * s3 + 4.0 * a4 * s4;
    return -(g1 * c1 + a2 * c2 + a3 * c3 + a4 * c4);
}

// What the footprint removes from the unit-variance profile: the variance fraction (returned) and the mean
// squared harmonic number n2 of what it removed (its slopes are at n f: the bump-to-roughness's frequency is
// sqrt(n2) f). The filtered subharmonic's share is left to the caller.
float ruga_phasor_removed(float r, float g, output float n2)
{
    float g1, g2, g3, g4;
    ruga_phasor_gains(g, g1, g2, g3, g4);
    float r2 = r * r;
    float v1 = 1.0 - g1 * g1, v2 = r2 * (1.0 - g2 * g2), v3 = r2 * r2 * (1.0 - g3 * g3);
    float v4 = r2 * r2 * r2 * (1.0 - g4 * g4);
    float v = v1 + v2 + v3 + v4;
    n2 = v > 0.0 ? (v1 + 4.0 * v2 + 9.0 * v3 + 16.0 * v4) / v : 1.0;
    float rms = ruga_phasor_profile_rms(r);
    return 0.5 * v / (rms * rms);
}

// The phasor fold field: rms amplitude `amp` at frequency f, crease ratio r (clamped to [0, 0.5]), subharmonic
// share beta, on the domain point q across dir; the kernel as ruga_fold_kernel (folds.h). Returns the height
// amp y(q') (the drifted point q') and its exact gradient (grad; the blend's and both phases' terms), the
// fundamental's filter gain, the fraction of amp^2 the footprint removed (removed) and the frequency its slopes
// are at (f_removed), and the kernel parameters for the bump-to-roughness.
float ruga_fold_field_phasor(float amp, float f, float f_grid, float r, float beta, float bandwidth, float impulses,
                             int seed, float L, int dims, point q, vector dir, float kappa, vector crest_dir,
                             vector dqdx, vector dqdy, float filter_width, float micro_movement, float micro_time,
                             output vector grad, output float gain, output float removed, output float f_removed,
                             output ruga_gabor_params g)
{
    grad = vector(0);
    float rr = clamp(r, 0.0, RUGA_PHASOR_CREASE_MAX);
    float fv = filter_width > 0.0 ? ruga_footprint_variance(dqdx, dqdy, dir, filter_width) : 0.0;
    gain = ruga_filter_gain(fv, f);
    float n2;
    removed = ruga_phasor_removed(rr, gain, n2);
    f_removed = f * sqrt(n2);
    g = ruga_fold_kernel(f, f_grid, bandwidth, impulses, seed, L, dims, kappa, crest_dir);
    if (!(amp * gain > 0.0))  // early out: nothing compressed, or nothing the footprint can resolve
        return 0.0;
    point qm = ruga_fold_drift(q, f_grid, micro_movement, micro_time);
    int half = int(beta > 0.0);
    ruga_gabor_acc a = ruga_gabor_sums(g, qm, dir, half != 0 ? RUGA_GABOR_PHASOR_HALF : RUGA_GABOR_PHASOR, dims);
    float b, c1, s1;
    vector bgphi, gb;
    ruga_phasor_phase(a.re, a.gre, a.im, a.gim, b, c1, s1, bgphi, gb);
    float dp;
    float inv_rms = 1.0 / ruga_phasor_profile_rms(rr);
    float p = ruga_phasor_profile(c1, s1, rr, gain, dp) * inv_rms;
    dp *= inv_rms;
    float y = b * p;
    vector gy = p * gb + dp * bgphi;
    if (half != 0) {
        // the subharmonic 2 b bh q(phi, psi), filtered at f / 2 (gain^(1/4)); removed's share of it is left out
        float bh, cp, sp;
        vector bhgpsi, gbh;
        ruga_phasor_phase(a.hre, a.hgre, a.him, a.hgim, bh, cp, sp, bhgpsi, gbh);
        float gs = beta * sqrt(sqrt(gain));
        float cd = c1 * cp + s1 * sp, sd = s1 * cp - c1 * sp;  // cos, sin of phi - psi
        float qv = -(cp + cd);                                    // 2 q
        // grad (b bh 2 q) = 2 q (bh grad b + b grad bh) + (sin psi b (bh grad psi) + sin(phi - psi) (bh (b grad phi)
        // - b (bh grad psi)))
        vector gq2 = qv * (bh * gb + b * gbh) + (sp * b) * bhgpsi + sd * (bh * bgphi - b * bhgpsi);
        float inv = 1.0 / sqrt(1.0 + beta * beta);
        y = (y + gs * b * bh * qv) * inv;
        gy = (gy + gs * gq2) * inv;
    }
    grad = amp * gy;
    return amp * y;
}

#endif  // RUGA_NOISE_PHASOR_H
