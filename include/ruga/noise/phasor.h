// SPDX-License-Identifier: BSD-3-Clause
// Copyright Contributors to the Ruga Project.
//
// The phasor fold field: the phase of the complex sum of the fold kernels drives a periodic crease profile, so
// every crest has the same height (Tricard, Efremov, Zanni, Neyret, Martinez & Lefebvre 2019, "Procedural Phasor
// Noise", ACM TOG 38(4) 57). The derivations are in docs/folds.md, "The phasor field".
//
// Why the phase. A sum of Gabor kernels is a narrow-band Gaussian field: locally A(x) cos(2 pi f d.x + theta(x))
// with a Rayleigh-distributed envelope A, whose coefficient of variation is sqrt(4/pi - 1) = 0.52 whatever the
// bandwidth, so every crest fades in and out along its length. The same kernels with complex carriers,
//     G(x) = sum_i w_i env_i(x) exp(i 2 pi f xd_i),   xd_i = d.(x - x_i)   (the curved xc of gabor.h with kappa)
// (gabor.h, RUGA_GABOR_PHASOR) have that envelope as |G| and the crests' position as the phase phi = arg G; a
// profile p(phi) of the phase alone has constant contrast, and its shape is free (Tricard et al. 2019, Sec. 4).
// Even in d: d -> -d conjugates G (phi -> -phi), and every profile below is even in phi, so the compression
// direction's sign, which no convention can fix over a surface, still cuts no seam. The phase lives on the rest
// pose with the impulses, so the crests stay where they are on the skin as the compression grows or turns.
//
// The phase and its gradient, with no atan2: cos phi = Re G / |G|, sin phi = Im G / |G|, and every harmonic
// cos(n phi), sin(n phi) follows by the angle-addition recurrence; grad phi = Im(conj(G) grad G) / |G|^2
//     = (Re G grad Im G - Im G grad Re G) / |G|^2     (both sums' gradients are analytic, gabor.h).
// The singularities. Where |G| -> 0 the phase is undefined (a phase vortex: there a crest forks, as real wrinkle
// patterns do at their dislocations) and its gradient unbounded. The profile is blended out there by
//     b(I) = 1 - exp(-I / I0),   I = |G|^2 / Var(Re G)   (E[I] = 2; I is exponential for the near-Gaussian sum)
// which is C-infinity in the sums and keeps the bump finite at the vortex itself: b grad phi = (b / I) (Re G grad
// Im G - Im G grad Re G) with b / I <= 1 / I0. With I0 = RUGA_PHASOR_I0 = 0.002, b's mean is 1 - 1/(1 + 2/I0) =
// 0.999 and its coefficient of variation 0.022 (closed forms for exponential I; docs/folds.md), and b < 1/2 on
// 0.07 % of the surface: the price of a vortex is a pinhole where a crest forks, where the Gabor sum pays a
// Rayleigh envelope everywhere. A larger I0 widens the pinholes into dimples (0.05: mean 0.976, CV 0.11).
//
// The profile (valleys at phi = 0). A stiff film on a soft foundation buckles into a sinusoid (Allen 1969; Chen &
// Hutchinson 2004); past onset the foundation's nonlinearity generates a second harmonic whose amplitude relative
// to the first grows with the steepness k A (weakly nonlinear post-buckling: Cao & Hutchinson 2012, J. Appl.
// Mech. 79, 031019; Hutchinson 2013, Phil. Trans. R. Soc. A 371, 20120422), and each further harmonic one order
// higher, as in a Stokes expansion: the n-th at order (k A)^(n-1). The profile takes those orders with one ratio r,
//     p_r(phi) = -sum_{n=1..N} r^(n-1) cos(n phi),  N = RUGA_PHASOR_HARMONICS = 4,
// whose infinite sum is the Poisson kernel -(cos phi - r)/(1 - 2 r cos phi + r^2): as r grows the valley at
// phi = 0 narrows and deepens and the crests broaden, towards the self-contacting crease of Hohlfeld & Mahadevan
// (2011, PRL 106, 105702) as r -> 1. Truncated at N = 4 for r <= RUGA_PHASOR_CREASE_MAX = 0.5 the tail left out is
// under r^4 / (1 - r) = 0.13 of the first harmonic at the bound, 0.016 at r = 0.3. Its moments are closed:
//     mean 0,  variance sum r^(2n-2) / 2,  slope variance (2 pi f)^2 sum n^2 r^(2n-2) / 2,
// skewness (NumPy, tools/rugakit/reference/folds.py) -0.43 at r = 0.2, -0.67 at 0.3, -1.2 at 0.5; r = 0 is the sinusoid.
// The field returns p_r / rms(p_r), unit variance, so rho and the physical amplitude keep their meaning (the
// height's standard deviation).
//
// The footprint filter fades each harmonic at its own frequency: harmonic n is at n f, its gain
// exp(-2 pi^2 v (n f)^2) = g^(n^2) with g the fundamental's (footprint.h), so the crease's sharp valleys are the
// first to go and the sinusoid the last; what the filter removes, sum_n r^(2n-2) (1 - g^(2 n^2)) / 2 of the
// variance, at slopes of n f, is handed to the bump-to-roughness (ruga_phasor_removed).
//
// Period doubling (valleys alternating deep and shallow past the onset: Brau et al. 2011, Nature Phys. 7, 56)
// needs a phase of period two wavelengths, which phi cannot give. The same kernels at half the carrier give a
// second phasor H (gabor.h, RUGA_GABOR_PHASOR_HALF) of phase psi; the subharmonic is
//     q(phi, psi) = -(cos psi + cos(phi - psi)) / 2 = -cos(phi / 2) cos(psi - phi / 2)
// which is 0 on every crest (phi = pi), -cos(psi) in every valley (phi = 0: deepens it where psi = 0, lifts it
// where psi = pi), continuous across phi's wraps (both factors flip), even under (phi, psi) -> (-phi, -psi) as the
// sign of d demands (the valleys must sit at phi = 0 for that: under d -> -d a valley at pi would trade its two
// alternates), and at half the frequency. Where psi drifts off phi / 2 by a quarter turn the doubling fades and
// changes parity: domains of period-doubled folds. With both phases uniform and independent E[q^2] = 1/4, so
// 2 q has unit variance and mixes with the profile as the Gabor field's subharmonic does (folds.h):
// y = (p + beta 2 q) / sqrt(1 + beta^2).

#ifndef RUGA_NOISE_PHASOR_H
#define RUGA_NOISE_PHASOR_H

#include "ruga/filter/footprint.h"
#include "ruga/noise/folds.h"
#include "ruga/noise/gabor.h"

#define RUGA_PHASOR_I0 0.002          // the vortex blend's intensity scale, in units of Var(Re G) (E[I] = 2)
#define RUGA_PHASOR_HARMONICS 4      // harmonics of the crease profile
#define RUGA_PHASOR_CREASE_MAX 0.5   // the profile ratio's bound (the truncation above)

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
    int half = beta > 0.0;
    ruga_gabor_acc a = ruga_gabor_sums(g, qm, dir, half ? RUGA_GABOR_PHASOR_HALF : RUGA_GABOR_PHASOR, dims);
    float b, c1, s1;
    vector bgphi, gb;
    ruga_phasor_phase(a.re, a.gre, a.im, a.gim, b, c1, s1, bgphi, gb);
    float dp;
    float inv_rms = 1.0 / ruga_phasor_profile_rms(rr);
    float p = ruga_phasor_profile(c1, s1, rr, gain, dp) * inv_rms;
    dp *= inv_rms;
    float y = b * p;
    vector gy = p * gb + dp * bgphi;
    if (half) {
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
