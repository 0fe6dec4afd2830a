// SPDX-License-Identifier: BSD-3-Clause
// Copyright Contributors to the Ruga Project.
//
// The microstructure's pattern terms (ruga_microstructure, include/ruga/shaders/microstructure.h): one octave
// of the cell pattern of Eq. 6 with analytic derivatives, the pores' mean share, and the contrast S1 of Eq. 7
// averaged over the part of the Gabor noise the footprint cannot resolve. Unit-tested against NumPy
// (tests/shaders/unit_micro).

#ifndef RUGA_NOISE_MICRO_H
#define RUGA_NOISE_MICRO_H

#include "ruga/filter/aastep.h"
#include "ruga/noise/worley.h"

// Footprint/cell ratios between which a cell octave fades from its antialiased steps to its mean. Tuned on
// the 1-spp vs 256-spp renders of tests/shaders/micro_aa_render (0.1-0.6 and 0.25-1.5 did no better): below
// 1/4 cell per pixel the steps alone are right; past 1 cell the pixel holds several furrows of every phase and
// only the mean is.
#define RUGA_MICRO_FADE_LO 0.25
#define RUGA_MICRO_FADE_HI 1.0
#define RUGA_MICRO_MAX_OCTAVES 4

// Eq. 6 for one octave at domain point q (cells) whose screen derivatives are dqx = Dx(q), dqy = Dy(q), with
// the box-filter width scale fw (0: hard steps) and soft: width of the steps' ramp (0: hard steps). Returns
// d2d1 d1d0 d3d1 and, in dcells, its derivatives (Dx, Dy, 0); f0 is the nearest distance, df0 likewise.
// Derivatives are analytic: the search runs on values only and each of the four distances gets its gradient
// from its feature point (ruga_metric_gradient), so no dual arithmetic is carried through the cell search.
float ruga_micro_cells(point q, vector dqx, vector dqy, int dims, float jitter, int metric, float exponent,
                       int seed, float sigma_t, float soft, float fw, output vector dcells, output float f0,
                       output vector df0)
{
    float f[4];
    vector fv[4];
    if (dims == 3)
        ruga_worley3(q, jitter, metric, exponent, seed, f, fv);
    else
        ruga_worley2(q, jitter, metric, exponent, seed, f, fv);
    vector df[4];
    for (int k = 0; k < 4; k++) {
        vector g = ruga_metric_gradient(fv[k], f[k], metric, exponent);
        df[k] = vector(dot(g, dqx), dot(g, dqy), 0);
    }
    f0 = f[0];
    df0 = df[0];
    vector d21 = df[2] - df[1], d10 = df[1] - df[0], d31 = df[3] - df[1];
    float s21, s10, s31;  // slopes of the steps; fw |(Dx x, Dy x)| is fw filterwidth(x)
    float d2d1 = ruga_aastep_folded(sigma_t, f[2] - f[1], fw * length(d21), soft, s21);  // Eq. 6
    float d1d0 = ruga_aastep_folded(sigma_t, f[1] - f[0], fw * length(d10), soft, s10);  // Eq. 6
    float d3d1 = ruga_aastep_folded(sigma_t, f[3] - f[1], fw * length(d31), soft, s31);  // Eq. 6
    dcells = (s21 * d1d0 * d3d1) * d21 + (d2d1 * s10 * d3d1) * d10 + (d2d1 * d1d0 * s31) * d31;
    return d2d1 * d1d0 * d3d1;
}

// Share of the domain inside the pores, P(f0 < r) averaged over the soft step's ramp [rc - a/2, rc + a/2]
// (exact: E[1 - r(f0)] = Int P(f0 < t) r'(t) dt), by 3-point Gauss-Legendre (exact for the cubic P of small
// pores in 3D).
float ruga_micro_pore_share(float rc, float a, int metric, float exponent, int dims)
{
    if (!(a > 0.0))
        return ruga_worley_near_share(rc, metric, exponent, dims);
    float h = 0.5 * a * 0.7745966692;
    return (5.0 * ruga_worley_near_share(max(rc - h, 0.0), metric, exponent, dims)
          + 8.0 * ruga_worley_near_share(rc, metric, exponent, dims)
          + 5.0 * ruga_worley_near_share(rc + h, metric, exponent, dims)) / 18.0;
}

// S1 of Eq. 7, averaged over the part of xi_g the footprint cannot resolve: the filtered noise keeps gain g
// of its amplitude, so xi_g = g xi + sqrt(1 - g^2) z with z ~ N(0, 1) unresolved (sparse-convolution noise
// with 8+ impulses is close to Gaussian); E_z by 5-point Gauss-Hermite quadrature (exact for polynomials
// of degree 9). g = 1 is the plain smoothstep, g = 0 the global mean of S1. slope: dS1/dxi.
float ruga_micro_contrast(float xi, float g, float tau_s, float eps_l, float eps_u, output float slope)
{
    float lo = min(eps_l, eps_u), hi = max(eps_u, eps_l + 1e-6);
    float centre = 0.5 + tau_s * g * xi;
    float spread = tau_s * sqrt(max(0.0, 1.0 - g * g));
    float k = tau_s * g * 6.0 / (hi - lo);  // d smoothstep(lo, hi, t)/dt = 6 s (1 - s) / (hi - lo)
    if (spread <= 1e-6) {
        float t = clamp((centre - lo) / (hi - lo), 0.0, 1.0);
        slope = k * t * (1.0 - t);
        return smoothstep(lo, hi, centre);
    }
    float zs[5] = { -2.856970014, -1.35562618, 0.0, 1.35562618, 2.856970014 };
    float ws[5] = { 0.01125741133, 0.222075922, 0.5333333333, 0.222075922, 0.01125741133 };
    float s = 0.0;
    slope = 0.0;
    for (int i = 0; i < 5; i++) {
        float c = centre + spread * zs[i];
        float t = clamp((c - lo) / (hi - lo), 0.0, 1.0);
        s += ws[i] * smoothstep(lo, hi, c);
        slope += ws[i] * k * t * (1.0 - t);
    }
    return s;
}

#endif  // RUGA_NOISE_MICRO_H
