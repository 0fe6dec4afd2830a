// SPDX-License-Identifier: BSD-3-Clause
// Copyright Contributors to the Ruga Project.
//
// The microstructure's pattern terms (ruga_microstructure, include/ruga/body/microstructure.h): one octave
// of the cell pattern of Eq. 6 with analytic derivatives, the pores' mean share, and the contrast S1 of Eq. 7
// averaged over the part of the Gabor noise the footprint cannot resolve. Unit-tested against NumPy
// (tests/shaders/unit_micro).

#ifndef RUGA_NOISE_MICRO_H
#define RUGA_NOISE_MICRO_H

#include "ruga/deform/furrows.h"
#include "ruga/filter/aastep.h"
#include "ruga/noise/worley.h"

// Footprint/cell ratios between which a cell octave fades from its antialiased steps to its mean. Tuned on
// the 1-spp vs 256-spp renders of tests/shaders/micro_aa_render (0.1-0.6 and 0.25-1.5 did no better): below
// 1/4 cell per pixel the steps alone are right; past 1 cell the pixel holds several furrows of every phase and
// only the mean is.
#define RUGA_MICRO_FADE_LO 0.25
#define RUGA_MICRO_FADE_HI 1.0
#define RUGA_MICRO_MAX_OCTAVES 4

// furrow_measure codes, in the order of their options (ruga/core/enum.h): what the steps of Eq. 6 threshold.
// difference: the distance differences themselves, as the paper writes them; a furrow f_i - f_j < sigma_t is
// sigma_t wide on the line between the two feature points and widens where the two distances change alike
// (|grad(f_i - f_j)| small), into blobs where they nearly do. distance: 2 x the distance to the two cells'
// bisector, so a furrow is sigma_t wide along its whole length (and equal to the difference on the line between
// the points). Euclidean: exact, (f_i^2 - f_j^2) / |p_i - p_j|; other metrics: to first order,
// 2 (f_i - f_j) / |grad f_i - grad f_j|. A distance names its two feature points, and which point is the k-th
// nearest changes where two distances tie: the plain difference is continuous there (f_k are order statistics),
// a distance is not, unless the product of Eq. 6 vanishes at the tie. x10 and x21 change their points only where
// x21 or x10 is 0; a step on the distance to p3's bisector would change where f3 meets the unsearched f4, and a
// lone x21 where p2 and p3 swap. So the distance measure takes x10 as a distance, and blends the step on x21 to
// the difference measure's pair s(f2 - f1) s(f3 - f1), symmetric in p2 and p3 and made of order statistics, where
// p2 and p3 tie (weight smoothstep(0, sigma_t / 2, f3 - f2), zero with zero slope at the tie; the strain response
// of p2's normal is weighted alike): the mask is continuous and smooth across every swap.
#define RUGA_FURROW_DIFFERENCE 0
#define RUGA_FURROW_DISTANCE 1

// The quantity a furrow's step thresholds (see RUGA_FURROW_*) for the pair f_i >= f_j of Eq. 6, from their
// values f, their offsets to the feature points v, their domain gradients g and screen derivatives df; dx: its
// screen derivatives (Dx, Dy, 0).
float ruga_micro_furrow_x(int measure, int metric, float fi, float fj, vector vi, vector vj, vector gi, vector gj,
                          vector dfi, vector dfj, output vector dx)
{
    dx = dfi - dfj;
    if (measure != RUGA_FURROW_DISTANCE)
        return fi - fj;
    if (metric == RUGA_METRIC_EUCLIDEAN) {
        float L = length(vi - vj);
        if (L > 0.0) {
            dx = (2.0 / L) * (fi * dfi - fj * dfj);
            return (fi * fi - fj * fj) / L;
        }
    }
    float gl = length(gi - gj);
    if (!(gl > 1e-6))
        return fi - fj;
    dx *= 2.0 / gl;
    return 2.0 * (fi - fj) / gl;
}

// The threshold at which the difference measure's plateau share (ruga_worley_plateau_mean) is the distance
// measure's at sigma_t: c sigma_t, c fitted to brute-force Euclidean Worley in NumPy (jitter 0.5-1, sigma_t
// 0.02-0.2, 20000 points, the mask as ruga_micro_cells forms it: c within 0.02 of the best, 3D and 2D).
float ruga_micro_distance_threshold(float sigma_t, float jitter, int dims)
{
    float u = clamp(1.0 - jitter, 0.0, 0.5);
    float c = dims == 3 ? 0.71 + 0.3 * sigma_t + 0.17 * u : 0.75 + 0.15 * sigma_t + 0.17 * u;
    return sigma_t * c;
}

// The plateau share of the cells' edges alone (ruga_micro_cells with edges = 1) at threshold sigma_t: P(x10 >=
// sigma_t). The difference measure's is ruga_worley_edge_mean; the distance measure's (twice the distance to the
// bisector) matches the Poisson law at sigma_t c, c = 0.65 in 3D and 0.62 in 2D whatever the jitter (fitted as
// ruga_worley_edge_mean's c was), so it is that mean at the difference threshold with the same c.
float ruga_micro_edge_mean(float sigma_t, float jitter, int metric, float exponent, int dims, int measure)
{
    float t = sigma_t;
    if (measure == RUGA_FURROW_DISTANCE) {
        float J = clamp(jitter, 0.0, 1.0);
        t *= dims == 3 ? 0.65 / (0.70 + 0.20 * J) : 0.62 / (0.59 + 0.22 * J);
    }
    return ruga_worley_edge_mean(t, jitter, metric, exponent, dims);
}

// Eq. 6 for one octave at domain point q (cells) whose screen derivatives are dqx = Dx(q), dqy = Dy(q), with
// the box-filter width scale fw (0: hard steps), soft: width of the steps' ramp (0: hard steps), shape: its
// RUGA_RAMP_* (a V or U cross-section), measure: what
// the steps threshold (RUGA_FURROW_*), each furrow answering to the strain across it (furrows.h; the static
// steps when fs.on is 0). Returns d2d1 d1d0 d3d1 and, in dcells, its derivatives (Dx, Dy, 0); edges = 1 keeps
// d1d0 alone, the furrows along the cells' edges, from a search for f0 and f1 only (the finer octaves' secondary
// furrows: about half the cost). f0 is what the pores threshold, the nearest distance (or f2 - f0, 0 where three
// cells meet, when junctions is 1 and edges 0), df0 its
// derivatives; wdepth and wsum: the sums over the three furrows of (1 - s_i)(D_i - 1) and
// (1 - s_i), for D_eff - 1 (0 with the response off). Derivatives are analytic: the search runs on values only and
// each of the four distances gets its gradient from its feature point (ruga_metric_gradient), so no dual
// arithmetic is carried through the cell search; the same gradients' differences are the furrows' normals.
float ruga_micro_cells(point q, vector dqx, vector dqy, int dims, float jitter, int metric, float exponent,
                       int seed, float sigma_t, float soft, int shape, float fw, int measure, int edges, int junctions,
                       ruga_furrow_strain fs, output vector dcells, output float f0, output vector df0,
                       output float wdepth, output float wsum)
{
    int nearest = edges != 0 ? 2 : 4;
    float f[4];
    vector fv[4];
    if (dims == 3)
        ruga_worley3(q, jitter, metric, exponent, seed, nearest, f, fv);
    else
        ruga_worley2(q, jitter, metric, exponent, seed, nearest, f, fv);
    vector df[4], g[4];
    for (int k = 0; k < 4; k++) {
        g[k] = k < nearest ? ruga_metric_gradient(fv[k], f[k], metric, exponent) : vector(0);
        df[k] = vector(dot(g[k], dqx), dot(g[k], dqy), 0);
    }
    f0 = junctions != 0 && edges == 0 ? f[2] - f[0] : f[0];
    df0 = junctions != 0 && edges == 0 ? df[2] - df[0] : df[0];
    vector d21 = vector(0), d10, d31 = vector(0);
    float x10 = ruga_micro_furrow_x(measure, metric, f[1], f[0], fv[1], fv[0], g[1], g[0], df[1], df[0], d10);
    float s21 = 0.0, s10, s31 = 0.0;  // slopes of the steps; fw |(Dx x, Dy x)| is fw filterwidth(x)
    float D21 = 1.0, D10, D31 = 1.0;  // the furrows' depth factors (furrows.h)
    float d1d0 = ruga_furrow_step(fs, g[1] - g[0], sigma_t, x10, fw * length(d10), soft, shape, s10, D10);  // Eq. 6
    float d2d1 = 1.0, d3d1 = 1.0;
    if (edges != 0) {
        // the cells' edges alone (d2d1 = d3d1 = 1): no f2 or f3 was searched
    } else if (measure == RUGA_FURROW_DISTANCE) {  // continuous and smooth where p2 and p3 tie (RUGA_FURROW_* above)
        float span = max(0.5 * sigma_t, 1e-6), t = clamp((f[3] - f[2]) / span, 0.0, 1.0);
        float w = t * t * (3.0 - 2.0 * t);
        vector dw = (t > 0.0 && t < 1.0) ? (6.0 * t * (1.0 - t) / span) * (df[3] - df[2]) : vector(0);
        ruga_furrow_strain fsw = fs;
        fsw.gain *= w;  // p2's normal answers to the strain as far as the distance step counts
        float x21 = ruga_micro_furrow_x(measure, metric, f[2], f[1], fv[2], fv[1], g[2], g[1], df[2], df[1], d21);
        float sd, Dd, sa, sb;
        float dist = ruga_furrow_step(fsw, g[2] - g[1], sigma_t, x21, fw * length(d21), soft, shape, sd, Dd);
        vector da = df[2] - df[1], db = df[3] - df[1];
        float pa = ruga_aastep_folded(sigma_t, f[2] - f[1], fw * length(da), soft, shape, sa);
        float pb = ruga_aastep_folded(sigma_t, f[3] - f[1], fw * length(db), soft, shape, sb);
        d2d1 = mix(pa * pb, dist, w);
        d21 = (w * sd) * d21 + ((1.0 - w) * sa * pb) * da + ((1.0 - w) * pa * sb) * db + (dist - pa * pb) * dw;
        s21 = 1.0;  // d21 is already the step's derivative
        D21 = Dd;
        d3d1 = 1.0;
        s31 = 0.0;
        D31 = 1.0;
        d31 = vector(0);
    } else {
        float x21 = ruga_micro_furrow_x(measure, metric, f[2], f[1], fv[2], fv[1], g[2], g[1], df[2], df[1], d21);
        float x31 = ruga_micro_furrow_x(measure, metric, f[3], f[1], fv[3], fv[1], g[3], g[1], df[3], df[1], d31);
        d2d1 = ruga_furrow_step(fs, g[2] - g[1], sigma_t, x21, fw * length(d21), soft, shape, s21, D21);  // Eq. 6
        d3d1 = ruga_furrow_step(fs, g[3] - g[1], sigma_t, x31, fw * length(d31), soft, shape, s31, D31);  // Eq. 6
    }
    wdepth = 0.0;
    wsum = 0.0;
    if (fs.on != 0) {
        wdepth = (1.0 - d2d1) * (D21 - 1.0) + (1.0 - d1d0) * (D10 - 1.0) + (1.0 - d3d1) * (D31 - 1.0);
        wsum = (1.0 - d2d1) + (1.0 - d1d0) + (1.0 - d3d1);
    }
    dcells = (s21 * d1d0 * d3d1) * d21 + (d2d1 * s10 * d3d1) * d10 + (d2d1 * d1d0 * s31) * d31;
    return d2d1 * d1d0 * d3d1;
}

// Share of the domain inside the pores, P(f0 < r) averaged over the soft step's ramp [rc - a/2, rc + a/2]
// (exact: E[1 - r(f0)] = Int P(f0 < t) r'(t) dt), by 3-point Gauss-Legendre (exact for the cubic P of small
// pores in 3D); for a U ramp over its own transition (ruga_ramp_quadrature).
float ruga_micro_pore_share(float rc, float a, int shape, int metric, float exponent, int dims)
{
    if (!(a > 0.0))
        return ruga_worley_near_share(rc, metric, exponent, dims);
    if (shape == RUGA_RAMP_U) {
        float t[3], w[3];
        ruga_ramp_quadrature(rc, a, shape, t, w);
        return w[0] * ruga_worley_near_share(max(t[0], 0.0), metric, exponent, dims)
             + w[1] * ruga_worley_near_share(max(t[1], 0.0), metric, exponent, dims)
             + w[2] * ruga_worley_near_share(max(t[2], 0.0), metric, exponent, dims);
    }
    float h = 0.5 * a * 0.7745966692;
    return (5.0 * ruga_worley_near_share(max(rc - h, 0.0), metric, exponent, dims)
          + 8.0 * ruga_worley_near_share(rc, metric, exponent, dims)
          + 5.0 * ruga_worley_near_share(rc + h, metric, exponent, dims)) / 18.0;
}

// Share of the domain inside pores at the junctions, P(f2 - f0 < r) over the soft step's ramp (as above). Near a
// junction f2 - f0 grows linearly with the distance, so the share is quadratic in r: P = 1 - exp(-c r^2), c fitted to
// brute-force Worley in NumPy (Euclidean, 30000 points, r 0.02-0.3 cells, jitter 0.5-1: within 5 % of P; used for
// the other metrics too). In 3D the slice of the solid pattern crosses the cells' edges, in 2D it holds their
// vertices. A U ramp is averaged over its own transition (ruga_ramp_quadrature).
float ruga_micro_junction_share(float rc, float a, int shape, float jitter, int dims)
{
    float J = clamp(jitter, 0.0, 1.0);
    float h = 0.5 * max(a, 0.0) * 0.7745966692;
    float r[3] = { max(rc - h, 0.0), max(rc, 0.0), rc + h };
    float w[3] = { 5.0, 8.0, 5.0 };
    if (shape == RUGA_RAMP_U && a > 0.0) {
        ruga_ramp_quadrature(rc, a, shape, r, w);
        for (int i = 0; i < 3; i++) {
            r[i] = max(r[i], 0.0);
            w[i] *= 18.0;
        }
    }
    float P[3];
    for (int i = 0; i < 3; i++) {
        float c = dims == 3 ? (5.6 + 5.2 * J) * max(1.0 - r[i], 0.3) : (2.0 + 1.75 * J) * max(1.0 - 0.4 * r[i], 0.3);
        P[i] = 1.0 - exp(-c * r[i] * r[i]);
    }
    return (w[0] * P[0] + w[1] * P[1] + w[2] * P[2]) / 18.0;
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
