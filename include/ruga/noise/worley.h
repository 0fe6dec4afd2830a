// SPDX-License-Identifier: BSD-3-Clause
// Copyright Contributors to the Ruga Project.
//
// Worley (cellular) noise, 3D and 2D: the distances f0 <= f1 <= f2 <= f3 from a point to its four nearest
// feature points, exact in every case, in five metrics that all use every component of the difference
// (MaterialX's genosl 3D Manhattan/Chebyshev distances drop z; these do not). One feature point per unit
// cell: cell c holds c + 0.5 + jitter (u - 0.5), u = ruga_hash_to_unit3(ruga_cell_seed(c, seed)), 10 bits per
// axis (include/ruga/core/hash.h; one hash per visited cell), so tools/rugakit/reference/noise.py reproduces every
// point and distance. The 2D variant hashes cell (ix, iy, 0) and uses components 0 and 1.
//
// The search, exact for f0..f3 (docs/derivations/worley.md proves the bounds): a 3x3x3 block is not enough, not
// even for f0 (tests/shaders/micro_worley evaluates such points). f3 is at most sqrt(3.5) (Euclidean), 3.5
// (squared), 3 (Manhattan, Minkowski p >= 1), 3^(1/p) (Minkowski p < 1) and 1.5 (Chebyshev); in 2D 1.8385, 3.38,
// 2.5 and 1.5. Every metric dominates the largest component, so the four nearest points lie within 2 cells of the
// query's on every axis (Euclidean, squared, Chebyshev), 3 (Manhattan, Minkowski p >= 1) or ceil(3^(1/p)).
// Pass 1 visits the near block (the query's cell and its neighbours across its nearer faces: 8 cells, 4 in 2D),
// which bounds f3; pass 2 visits every other cell whose point box meets the cube of that reach, and skips a cell
// without hashing it when the metric of the gap from the query to the cell's point box is >= the running f3
// (whole layers and rows alike). Euclidean distances are searched squared and rooted at the end: the same bits as
// rooting each one.

#ifndef RUGA_NOISE_WORLEY_H
#define RUGA_NOISE_WORLEY_H

#include "ruga/core/gamma.h"
#include "ruga/core/hash.h"

#define RUGA_METRIC_EUCLIDEAN 0
#define RUGA_METRIC_SQUARED 1
#define RUGA_METRIC_MANHATTAN 2
#define RUGA_METRIC_CHEBYSHEV 3
#define RUGA_METRIC_MINKOWSKI 4

// Smallest Minkowski exponent accepted: the search cost grows as (3^(1/p))^3 below 1.
#define RUGA_MINKOWSKI_MIN 0.5
#define RUGA_MINKOWSKI_MAX 64.0

// Distance of a difference vector in a metric, over all three components (2D callers pass z = 0).
float ruga_metric_distance(vector d, int metric, float exponent)
{
    float ax = fabs(d[0]), ay = fabs(d[1]), az = fabs(d[2]);
    if (metric == RUGA_METRIC_SQUARED)
        return ax * ax + ay * ay + az * az;
    if (metric == RUGA_METRIC_MANHATTAN)
        return ax + ay + az;
    if (metric == RUGA_METRIC_CHEBYSHEV)
        return max(ax, max(ay, az));
    if (metric == RUGA_METRIC_MINKOWSKI) {
        // scaled by the largest component: the sum lies in [1, 3], so pow keeps float precision
        float p = clamp(exponent, RUGA_MINKOWSKI_MIN, RUGA_MINKOWSKI_MAX);
        float m = max(ax, max(ay, az));
        if (m == 0.0)
            return 0.0;
        return m * pow(pow(ax / m, p) + pow(ay / m, p) + pow(az / m, p), 1.0 / p);
    }
    return sqrt(ax * ax + ay * ay + az * az);
}

// Largest component a difference vector at metric distance d can have ((c) above).
float ruga_metric_reach(float d, int metric)
{
    return metric == RUGA_METRIC_SQUARED ? sqrt(max(d, 0.0)) : d;
}

// Gradient with respect to the query q of the distance d = ruga_metric_distance(v) to a point at v = p - q,
// for analytic derivatives of Worley distances (no dual arithmetic in the search): -grad_v d, with
//     euclidean -v/d, squared -2v, manhattan -sign(v), chebyshev -sign(v_i) e_i (i the largest |v_i|),
//     minkowski -sign(v_i) (|v_i|/d)^(p-1).
vector ruga_metric_gradient(vector v, float d, int metric, float exponent)
{
    if (metric == RUGA_METRIC_SQUARED)
        return -2.0 * v;
    if (metric == RUGA_METRIC_MANHATTAN)
        return -vector(sign(v[0]), sign(v[1]), sign(v[2]));
    if (metric == RUGA_METRIC_CHEBYSHEV) {
        float ax = fabs(v[0]), ay = fabs(v[1]), az = fabs(v[2]);
        if (ax >= ay && ax >= az)
            return vector(-sign(v[0]), 0, 0);
        return ay >= az ? vector(0, -sign(v[1]), 0) : vector(0, 0, -sign(v[2]));
    }
    if (!(d > 0.0))
        return vector(0);
    if (metric == RUGA_METRIC_MINKOWSKI) {
        float pm1 = clamp(exponent, RUGA_MINKOWSKI_MIN, RUGA_MINKOWSKI_MAX) - 1.0;
        vector g = vector(0);
        for (int i = 0; i < 3; i++)  // a zero component contributes 0 (its power is infinite for p < 1)
            if (v[i] != 0.0)
                g[i] = -sign(v[i]) * pow(fabs(v[i]) / d, pm1);
        return g;
    }
    return -v / d;
}

// Per-axis gap from x to the interval [lo, hi] (0 inside).
float ruga_worley_gap(float x, float lo, float hi)
{
    return max(0.0, max(lo - x, x - hi));
}

// The running bound of a search for the nearest 2 or 4 points: the farthest distance it keeps (a select, not an
// index: nearest may vary per octave).
float ruga_worley_bound(float f[4], int nearest)
{
    return nearest == 2 ? f[1] : f[3];
}

// Insert d, with its difference vector v (feature point - query), into the sorted f[0] <= ... <= f[n - 1] and
// fv, n = nearest (2 or 4: the nearest two are all a search for f0 and f1 keeps).
void ruga_worley_insert(float d, vector v, int nearest, output float f[4], output vector fv[4])
{
    if (d >= ruga_worley_bound(f, nearest))
        return;
    if (nearest != 2) {  // f2 and f3 first; then d < f1 is placed as in a search for two
        if (d >= f[2]) {
            f[3] = d;
            fv[3] = v;
            return;
        }
        f[3] = f[2];
        fv[3] = fv[2];
        if (d >= f[1]) {
            f[2] = d;
            fv[2] = v;
            return;
        }
        f[2] = f[1];
        fv[2] = fv[1];
    }
    if (d < f[0]) {
        f[1] = f[0];
        fv[1] = fv[0];
        f[0] = d;
        fv[0] = v;
    } else {
        f[1] = d;
        fv[1] = v;
    }
}

// Feature point of the 2D cell (cx, cy), in components 0 and 1.
point ruga_worley_point2(float cx, float cy, float jitter, int seed)
{
    vector u = ruga_hash_to_unit3(ruga_cell_seed(int(cx), int(cy), 0, seed));
    return point(cx + 0.5 + jitter * (u[0] - 0.5), cy + 0.5 + jitter * (u[1] - 0.5), 0);
}

// Visit one 3D cell whose seed's inner hashes hyz = hash(iy ^ hash(iz ^ hash(seed))) are given (the same bits
// as ruga_cell_seed, hoisted out of the loops by the caller).
void ruga_worley_visit3h(point q, float cx, float cy, float cz, int hyz, float lo, float hi, float jitter,
                         int metric, float exponent, int nearest, output float f[4], output vector fv[4])
{
    vector gap = vector(ruga_worley_gap(q[0], cx + lo, cx + hi), ruga_worley_gap(q[1], cy + lo, cy + hi),
                        ruga_worley_gap(q[2], cz + lo, cz + hi));
    if (ruga_metric_distance(gap, metric, exponent) >= ruga_worley_bound(f, nearest))
        return;
    vector u = ruga_hash_to_unit3(ruga_hash(int(cx) ^ hyz));
    vector v = point(cx + 0.5 + jitter * (u[0] - 0.5), cy + 0.5 + jitter * (u[1] - 0.5), cz + 0.5 + jitter * (u[2] - 0.5)) - q;
    ruga_worley_insert(ruga_metric_distance(v, metric, exponent), v, nearest, f, fv);
}

void ruga_worley_visit2(point q, float cx, float cy, float lo, float hi, float jitter, int metric, float exponent,
                        int seed, int nearest, output float f[4], output vector fv[4])
{
    vector gap = vector(ruga_worley_gap(q[0], cx + lo, cx + hi), ruga_worley_gap(q[1], cy + lo, cy + hi), 0);
    if (ruga_metric_distance(gap, metric, exponent) >= ruga_worley_bound(f, nearest))
        return;
    point fp = ruga_worley_point2(cx, cy, jitter, seed);
    vector v = vector(fp[0] - q[0], fp[1] - q[1], 0);
    ruga_worley_insert(ruga_metric_distance(v, metric, exponent), v, nearest, f, fv);
}

// f0..f3 at q (domain units: one cell per unit) in 3D, and fv[k], the difference vector from q to the k-th
// nearest feature point (for gradients: ruga_metric_gradient). jitter in [0, 1]; metric a RUGA_METRIC_* code;
// exponent for Minkowski; nearest: 4, or 2 for f0 and f1 only (the search bounded by f1, so fewer cells are
// visited; f[2], f[3] and their fv are then not the distances). Non-finite q gives zeros.
void ruga_worley3(point q, float jitter, int metric, float exponent, int seed, int nearest, output float f[4],
                  output vector fv[4])
{
    for (int k = 0; k < 4; k++) {
        f[k] = 1e30;
        fv[k] = vector(0);
    }
    if (!isfinite(q[0] + q[1] + q[2])) {
        for (int k = 0; k < 4; k++)
            f[k] = 0.0;
        return;
    }
    int sm = metric == RUGA_METRIC_EUCLIDEAN ? RUGA_METRIC_SQUARED : metric;  // the metric searched
    float J = clamp(jitter, 0.0, 1.0);
    float lo = 0.5 - 0.5 * J, hi = 0.5 + 0.5 * J;  // a cell's points lie in [c + lo, c + hi] per axis
    float cx = floor(q[0]), cy = floor(q[1]), cz = floor(q[2]);
    int ni = q[0] - cx < 0.5 ? -1 : 1, nj = q[1] - cy < 0.5 ? -1 : 1, nk = q[2] - cz < 0.5 ? -1 : 1;
    // (the cell seeds' inner hashes hoisted: one per z layer, one per (y, z) row; the same bits as
    // ruga_cell_seed)
    int hseed = ruga_hash(seed);
    // pass 1: the near block
    for (int kk = 0; kk < 2; kk++) {
        int hz = ruga_hash(int(cz + kk * nk) ^ hseed);
        for (int jj = 0; jj < 2; jj++) {
            int hyz = ruga_hash(int(cy + jj * nj) ^ hz);
            for (int ii = 0; ii < 2; ii++)
                ruga_worley_visit3h(q, cx + ii * ni, cy + jj * nj, cz + kk * nk, hyz, lo, hi, J, sm, exponent, nearest,
                                    f, fv);
        }
    }
    // pass 2: the rest of the cube of half-width R around q ((c) above); a z layer or (y, z) row whose gap
    // alone reaches f3 holds no nearer point and is skipped before hashing
    float R = ruga_metric_reach(ruga_worley_bound(f, nearest), sm);
    int i0 = int(floor(q[0] - R - hi) - cx), i1 = int(floor(q[0] + R - lo) - cx);
    int j0 = int(floor(q[1] - R - hi) - cy), j1 = int(floor(q[1] + R - lo) - cy);
    int k0 = int(floor(q[2] - R - hi) - cz), k1 = int(floor(q[2] + R - lo) - cz);
    for (int k = k0; k <= k1; k++) {
        float gz = ruga_worley_gap(q[2], cz + k + lo, cz + k + hi);
        if (ruga_metric_distance(vector(0, 0, gz), sm, exponent) >= ruga_worley_bound(f, nearest))
            continue;
        int hz = ruga_hash(int(cz + k) ^ hseed);
        int knear = int(k == 0 || k == nk);
        for (int j = j0; j <= j1; j++) {
            float gy = ruga_worley_gap(q[1], cy + j + lo, cy + j + hi);
            if (ruga_metric_distance(vector(0, gy, gz), sm, exponent) >= ruga_worley_bound(f, nearest))
                continue;
            int hyz = ruga_hash(int(cy + j) ^ hz);
            int jknear = int(knear != 0 && (j == 0 || j == nj));
            for (int i = i0; i <= i1; i++)
                if (!(jknear != 0 && (i == 0 || i == ni)))
                    ruga_worley_visit3h(q, cx + i, cy + j, cz + k, hyz, lo, hi, J, sm, exponent, nearest, f, fv);
        }
    }
    if (metric == RUGA_METRIC_EUCLIDEAN)
        for (int k = 0; k < 4; k++)
            f[k] = sqrt(f[k]);
}

// f0..f3 and fv at (q[0], q[1]) in 2D (fv in components 0 and 1), nearest as for ruga_worley3.
void ruga_worley2(point q, float jitter, int metric, float exponent, int seed, int nearest, output float f[4],
                  output vector fv[4])
{
    for (int k = 0; k < 4; k++) {
        f[k] = 1e30;
        fv[k] = vector(0);
    }
    if (!isfinite(q[0] + q[1])) {
        for (int k = 0; k < 4; k++)
            f[k] = 0.0;
        return;
    }
    int sm = metric == RUGA_METRIC_EUCLIDEAN ? RUGA_METRIC_SQUARED : metric;
    float J = clamp(jitter, 0.0, 1.0);
    float lo = 0.5 - 0.5 * J, hi = 0.5 + 0.5 * J;
    float cx = floor(q[0]), cy = floor(q[1]);
    int ni = q[0] - cx < 0.5 ? -1 : 1, nj = q[1] - cy < 0.5 ? -1 : 1;
    for (int jj = 0; jj < 2; jj++)
        for (int ii = 0; ii < 2; ii++)
            ruga_worley_visit2(q, cx + ii * ni, cy + jj * nj, lo, hi, J, sm, exponent, seed, nearest, f, fv);
    float R = ruga_metric_reach(ruga_worley_bound(f, nearest), sm);
    int i0 = int(floor(q[0] - R - hi) - cx), i1 = int(floor(q[0] + R - lo) - cx);
    int j0 = int(floor(q[1] - R - hi) - cy), j1 = int(floor(q[1] + R - lo) - cy);
    for (int j = j0; j <= j1; j++) {
        float gy = ruga_worley_gap(q[1], cy + j + lo, cy + j + hi);
        if (ruga_metric_distance(vector(0, gy, 0), sm, exponent) >= ruga_worley_bound(f, nearest))
            continue;
        int jnear = int(j == 0 || j == nj);
        for (int i = i0; i <= i1; i++)
            if (!(jnear != 0 && (i == 0 || i == ni)))
                ruga_worley_visit2(q, cx + i, cy + j, lo, hi, J, sm, exponent, seed, nearest, f, fv);
    }
    if (metric == RUGA_METRIC_EUCLIDEAN)
        for (int k = 0; k < 4; k++)
            f[k] = sqrt(f[k]);
}

// Statistics, for filtering: what a footprint covering many cells averages to (docs/derivations/worley.md). A
// Poisson process of unit intensity, whose k-th nearest points' ball volumes V f_k^alpha are the arrival times of a
// unit-rate process on the line whatever the metric, gives the share of plateau of Eq. 6's hard steps at threshold t
// as a one-dimensional integral (8-point Gauss-Laguerre, error < 6e-4); the jittered grid, more regular than
// Poisson, matches it at the smaller threshold t c(J), c = 0.78 + 0.17 J in 3D (within 0.015), 0.74 + 0.23 J in 2D
// (within 0.042), fitted against rugakit.reference.noise.worley. tests/shaders/micro_aa_bake checks it.

// Volume V of the metric's unit ball in dims dimensions and the exponent alpha of the volume law V f^alpha.
// Minkowski p: V = (2 Gamma(1 + 1/p))^n / Gamma(1 + n/p) (Euclidean p = 2, Manhattan p = 1, Chebyshev p -> inf).
void ruga_metric_ball(int metric, float exponent, int dims, output float V, output float alpha)
{
    float n = float(dims);
    alpha = metric == RUGA_METRIC_SQUARED ? 0.5 * n : n;
    if (metric == RUGA_METRIC_CHEBYSHEV) {
        V = pow(2.0, n);
        return;
    }
    // closed forms of the Gamma expression below for p = 2 and p = 1 (no lgamma loops per shading point)
    if (metric == RUGA_METRIC_EUCLIDEAN || metric == RUGA_METRIC_SQUARED) {
        V = dims == 3 ? 4.0 / 3.0 * M_PI : M_PI;
        return;
    }
    if (metric == RUGA_METRIC_MANHATTAN) {
        V = dims == 3 ? 4.0 / 3.0 : 2.0;
        return;
    }
    float p = clamp(exponent, RUGA_MINKOWSKI_MIN, RUGA_MINKOWSKI_MAX);  // minkowski: the only metric left
    V = exp(n * (M_LN2 + ruga_lgamma(1.0 + 1.0 / p)) - ruga_lgamma(1.0 + n / p));
}

// One Gauss-Laguerre node of the integral below, at u = ut + x (weight w applied by the caller).
float ruga_worley_plateau_term(float x, float ut, float te, float V, float alpha)
{
    float u = ut + x;
    float f = pow(u / V, 1.0 / alpha);
    return V * pow(f - te, alpha) * exp(u - V * pow(f + te, alpha));
}

// Expected hard product of Eq. 6's steps at threshold t over the whole domain (the share of plateau).
// Written without loops or arrays: with uniform parameters OSL's runtime optimizer folds it to a constant.
float ruga_worley_plateau_mean(float t, float jitter, int metric, float exponent, int dims)
{
    if (!(t > 0.0))
        return 1.0;
    float V, alpha;
    ruga_metric_ball(metric, exponent, dims, V, alpha);
    float J = clamp(jitter, 0.0, 1.0);
    float te = t * (dims == 3 ? 0.78 + 0.17 * J : 0.74 + 0.23 * J);
    float ut = V * pow(te, alpha);
    float sum = 0.3691885893 * ruga_worley_plateau_term(0.1702796323, ut, te, V, alpha)
              + 0.4187867808 * ruga_worley_plateau_term(0.9037017768, ut, te, V, alpha)
              + 0.1757949866 * ruga_worley_plateau_term(2.25108663, ut, te, V, alpha)
              + 0.03334349226 * ruga_worley_plateau_term(4.26670017, ut, te, V, alpha)
              + 0.002794536235 * ruga_worley_plateau_term(7.045905402, ut, te, V, alpha)
              + 9.076508773e-05 * ruga_worley_plateau_term(10.75851601, ut, te, V, alpha)
              + 8.485746716e-07 * ruga_worley_plateau_term(15.74067864, ut, te, V, alpha)
              + 1.048001175e-09 * ruga_worley_plateau_term(22.86313174, ut, te, V, alpha);
    return clamp(exp(-ut) * sum, 0.0, 1.0);
}

// One Gauss-Laguerre node of the integral below, at u = x (weight w applied by the caller).
float ruga_worley_edge_term(float x, float te, float V, float alpha)
{
    return exp(x - V * pow(pow(x / V, 1.0 / alpha) + te, alpha));
}

// Share of the domain whose two nearest distances differ by at least t, P(f1 - f0 >= t): for the Poisson process,
// given f0 the next arrival is exponential past V f0^alpha, so P = Int_0^inf exp(-V (f0(u) + t)^alpha + u) e^-u du,
// f0(u) = (u / V)^(1/alpha) (8-point Gauss-Laguerre); the jittered grid matches it at t c, c = 0.70 + 0.20 J in 3D,
// 0.59 + 0.22 J + 0.25 t in 2D (Euclidean, J 0.5-1, t 0.01-0.25: within 0.03 of the best c, against
// rugakit.reference.noise.worley). Written without loops, to fold to a constant as the plateau mean does.
float ruga_worley_edge_mean(float t, float jitter, int metric, float exponent, int dims)
{
    if (!(t > 0.0))
        return 1.0;
    float V, alpha;
    ruga_metric_ball(metric, exponent, dims, V, alpha);
    float J = clamp(jitter, 0.0, 1.0);
    float te = t * (dims == 3 ? 0.70 + 0.20 * J : 0.59 + 0.22 * J + 0.25 * t);
    float sum = 0.3691885893 * ruga_worley_edge_term(0.1702796323, te, V, alpha)
              + 0.4187867808 * ruga_worley_edge_term(0.9037017768, te, V, alpha)
              + 0.1757949866 * ruga_worley_edge_term(2.25108663, te, V, alpha)
              + 0.03334349226 * ruga_worley_edge_term(4.26670017, te, V, alpha)
              + 0.002794536235 * ruga_worley_edge_term(7.045905402, te, V, alpha)
              + 9.076508773e-05 * ruga_worley_edge_term(10.75851601, te, V, alpha)
              + 8.485746716e-07 * ruga_worley_edge_term(15.74067864, te, V, alpha)
              + 1.048001175e-09 * ruga_worley_edge_term(22.86313174, te, V, alpha);
    return clamp(sum, 0.0, 1.0);
}

// Share of the domain within metric distance r of a feature point: P(f0 < r).
float ruga_worley_near_share(float r, int metric, float exponent, int dims)
{
    if (!(r > 0.0))
        return 0.0;
    float V, alpha;
    ruga_metric_ball(metric, exponent, dims, V, alpha);
    return 1.0 - exp(-V * pow(r, alpha));
}

#endif  // RUGA_NOISE_WORLEY_H
