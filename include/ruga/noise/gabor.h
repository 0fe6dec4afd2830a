// SPDX-License-Identifier: BSD-3-Clause
// Copyright Contributors to the Ruga Project.
//
// Anisotropic sparse-convolution Gabor noise (Lagae, Lefebvre, Drettakis & Dutre 2009, ACM TOG 28(3) 54), 3D
// (solid, on Pref) and 2D (on st), with its analytic gradient and unit variance. The derivations are in
// docs/derivations/gabor-noise.md; what the code does:
//  - Kernel (Lagae 2009, Eq. 1): w exp(-pi a^2 |x|^2) W(x) cos(2 pi f d.x), w ~ U[-1, 1], no random phase, so the
//    noise is even in the direction d (a compression direction has no sign: no seams where it flips); a = f K(b),
//    K(b) = (2^b - 1)/(2^b + 1) sqrt(pi / ln 2) for the bandwidth b in octaves (OSL's gabornoise.cpp). The kernel
//    ends at r = sqrt(-ln 0.05 / pi) / a under the window W = (1 - |x|^2/r^2)^2 (C1 at its edge).
//  - Impulses on a grid of cell size r (r L elongated), `impulses` the expected number within one kernel's
//    radius; each kernel's phase is measured from its own impulse, so a varying direction bends the crests.
//  - Unit variance (Lagae 2009, Eq. 11) through the window's integrals RUGA_GABOR_WINDOW_C2, _C3.
//  - Elongated kernels (Crest Length L): the envelope stretched by L across d, Q = (d.x)^2 + (|x|^2 - (d.x)^2)/L^2,
//    crests coherent L times longer, the spectrum along d unchanged (Lagae 2009, Sec. 3.2).
//  - Curved crests: with the crests' curvature kappa along the tangent t, the carrier is measured across rings,
//    x_c = d.x - kappa (t.x)^2 / 2, and the envelope follows them.
//  - The subharmonic (RUGA_GABOR_SUB): the negative-weight kernels at half the carrier, unit variance by sqrt(2),
//    for period doubling (Brau et al. 2011); the phasor modes: the complex sums of Tricard et al. 2019.
// One traversal of the impulses gives the sums and their gradients (ruga_gabor_accumulate). Quoted section names
// ("Curved crests", "The subharmonic", ...) are those of the page.

#ifndef RUGA_NOISE_GABOR_H
#define RUGA_NOISE_GABOR_H

#include "ruga/core/hash.h"

#define RUGA_GABOR_TRUNCATE 0.05
#define RUGA_GABOR_WINDOW_C2 0.57366
#define RUGA_GABOR_WINDOW_C3 0.42692

struct ruga_gabor_params {
    float f;         // frequency, cycles per unit of the domain
    float a;         // envelope: exp(-pi a^2 r^2)
    float r;         // kernel radius = cell size
    float m;         // expected impulses per cell
    float norm;      // 1 / standard deviation
    float L;         // envelope elongation across d (1: isotropic)
    float kappa;     // the crests' curvature (0: straight crests; "Curved crests"), |kappa| r L < 1
    vector tc;       // the crest tangent kappa is measured along (unit, perpendicular to d; with kappa only)
    int seed;
};

float ruga_gabor_K(float bandwidth)
{
    float t = exp2(clamp(bandwidth, 0.05, 8.0));
    return (t - 1.0) / (t + 1.0) * sqrt(M_PI / M_LN2);
}

// Elongated kernel: L >= 1 (docs/derivations/gabor-noise.md, "Elongated kernels").
ruga_gabor_params ruga_gabor_setup_crest(float freq, float bandwidth, float impulses, int seed, int dims, float L)
{
    ruga_gabor_params g;
    g.f = max(freq, 1e-6);
    float K = ruga_gabor_K(bandwidth);
    g.a = g.f * K;
    g.r = sqrt(-log(RUGA_GABOR_TRUNCATE) / M_PI) / g.a;
    g.L = clamp(L, 1.0, 8.0);
    float n = clamp(impulses, 1.0, 64.0);
    g.m = (dims == 3) ? n * 3.0 * g.L / (4.0 * M_PI) : n * g.L / M_PI;
    float lambda = g.m / pow(g.r * g.L, float(dims));
    float integral = 0.5 * pow(2.0 * g.a * g.a, -0.5 * dims) * (dims == 3 ? RUGA_GABOR_WINDOW_C3 : RUGA_GABOR_WINDOW_C2)
                   * pow(g.L, float(dims - 1));
    g.norm = 1.0 / sqrt(lambda * integral / 3.0);
    g.kappa = 0.0;
    g.tc = vector(0);
    g.seed = seed;
    return g;
}

ruga_gabor_params ruga_gabor_setup(float freq, float bandwidth, float impulses, int seed, int dims)
{
    return ruga_gabor_setup_crest(freq, bandwidth, impulses, seed, dims, 1.0);
}

// Impulse count of a cell from its hash: floor(m + u), u uniform, so the mean is exactly m.
int ruga_gabor_count(float m, int state)
{
    return int(floor(m + ruga_hash_to_unit(state)));
}

// Hash of impulse s of a cell: its position from the hash's three 10-bit fields (ruga_hash_to_unit3), its weight
// from a hash of that, drawn only for impulses whose kernel reaches the point (most do not: a hash per
// number would dominate the cost).
int ruga_gabor_impulse(int state, int s)
{
    return ruga_hash(state + (s + 1) * RUGA_HASH_STREAM);
}

// What one traversal of the impulses accumulates (ruga_gabor_accumulate), by mode:
//   RUGA_GABOR_REAL    the real kernels: re = sum e cos(2 pi f xd), gre its gradient;
//   RUGA_GABOR_SUB     and the subharmonic of the negative-weight kernels (hre, hgre; "The subharmonic");
//   RUGA_GABOR_PHASOR  the complex sum (Tricard et al. 2019, "Procedural Phasor Noise", ACM TOG 38(4) 57, Eq. 3):
//                      re + i im = sum e exp(i 2 pi f xd), with the gradients of both parts;
//   RUGA_GABOR_PHASOR_HALF  and the complex sum of the same kernels at half the carrier, hre + i him
//                      (include/ruga/noise/phasor.h: period doubling).
// The modes are constants at every call site, so OSL's optimiser drops the branches a mode does not take.
#define RUGA_GABOR_REAL 0
#define RUGA_GABOR_SUB 1
#define RUGA_GABOR_PHASOR 2
#define RUGA_GABOR_PHASOR_HALF 3

struct ruga_gabor_acc {
    float re;      // sum of the real kernels (cos carriers)
    vector gre;    // its gradient
    float im;      // phasor modes: the sum of the sin carriers
    vector gim;
    float hre;     // the half-carrier sums: SUB, negative weights only (cos); PHASOR_HALF, every kernel
    vector hgre;
    float him;     // PHASOR_HALF: the half-carrier sin sum
    vector hgim;
    // While the traversal runs, each gradient is held as the sum of its x terms (in g*) and of its d terms'
    // coefficients (here), d and 1/L^2 being the same for every impulse; ruga_gabor_acc_normalise combines them.
    float dre, dim, dhre, dhim;
};

ruga_gabor_acc ruga_gabor_acc_zero()
{
    ruga_gabor_acc a;
    a.re = 0.0; a.gre = vector(0); a.im = 0.0; a.gim = vector(0);
    a.hre = 0.0; a.hgre = vector(0); a.him = 0.0; a.hgim = vector(0);
    a.dre = 0.0; a.dim = 0.0; a.dhre = 0.0; a.dhim = 0.0;
    return a;
}

// One impulse of the fold kernels: weight w = 2 u(hw) - 1, envelope exp(k Q) (1 - Q/r^2)^2 at the elongated
// squared distance Q, carrier exp(i 2 pi f xd); accumulates what `mode` asks for (above) and the gradients
// (grad Q / 2 = iL2 x + oL2 xd d, oL2 = 1 - iL2; d = grad xd, the carrier's direction): a kernel term a e(Q) c(xd)
// has the gradient a (e' c) (iL2 x + oL2 xd d) + a e c' d, kept as the vector sum of a e' c x and the scalar sum
// of a (oL2 e' c xd + e c') (ruga_gabor_acc). The half-angle modes take one sincos of the half angle and the full
// one from it (cos = 2 ch^2 - 1, sin = 2 sh ch).
void ruga_gabor_accumulate(int hw, float Q, float xd, vector x, float oL2, float k, float rinv2, float w2pi, int mode,
                           output ruga_gabor_acc acc)
{
    float w = 2.0 * ruga_hash_to_unit(hw) - 1.0;
    float win = 1.0 - Q * rinv2;
    float ew = w * exp(k * Q) * win;
    float e = ew * win;
    // e d(ln envelope)/dQ * 2 = 2 k e - 4 ew / r^2 (no division by win)
    float ede = 2.0 * k * e - 4.0 * rinv2 * ew;
    float ph = w2pi * xd;
    float c, sn;
    if (mode == RUGA_GABOR_SUB || mode == RUGA_GABOR_PHASOR_HALF) {  // the half angle, and the full one from it
        float ch, sh;
        sincos(0.5 * ph, sh, ch);
        c = 2.0 * ch * ch - 1.0;
        sn = 2.0 * sh * ch;
        float oxd = oL2 * xd;
        if (mode == RUGA_GABOR_PHASOR_HALF || w < 0.0) {
            acc.hre += e * ch;
            acc.hgre += (ede * ch) * x;
            acc.dhre += (ede * ch) * oxd - (e * 0.5 * w2pi) * sh;
        }
        if (mode == RUGA_GABOR_PHASOR_HALF) {
            acc.him += e * sh;
            acc.hgim += (ede * sh) * x;
            acc.dhim += (ede * sh) * oxd + (e * 0.5 * w2pi) * ch;
        }
    } else {
        sincos(ph, sn, c);
    }
    float edc = ede * c, ew2 = e * w2pi;
    acc.re += e * c;
    acc.gre += edc * x;
    acc.dre += edc * oL2 * xd - ew2 * sn;
    if (mode >= RUGA_GABOR_PHASOR) {
        float eds = ede * sn;
        acc.im += e * sn;
        acc.gim += eds * x;
        acc.dim += eds * oL2 * xd + ew2 * c;
    }
}

// The curved carrier ("Curved crests"): from x's components xd along d and xt along the crest tangent, the
// coordinate across the rings xc = xd - kappa xt^2 / 2. Its gradient is d, the rings' at p (below).
float ruga_gabor_curved(float kappa, float xd, float xt)
{
    return xd - 0.5 * kappa * xt * xt;
}

// The impulses of one 3D cell (the loop body of ruga_gabor3_acc, called once per cell of a row).
void ruga_gabor_cell3(ruga_gabor_params g, point p, vector d, int mode, float cx, float cy, float cz, int hyz,
                      float cell_size, float R2, float r2, float iL2, float oL2, float k, float rinv2, float w2pi,
                      output ruga_gabor_acc acc)
{
    point cell = point(cx, cy, cz);
    int state = ruga_hash(int(cx) ^ hyz);
    int n = ruga_gabor_count(g.m, state);
    for (int s = 0; s < n; s++) {
        int h = ruga_gabor_impulse(state, s);
        vector x = p - (cell + ruga_hash_to_unit3(h)) * cell_size;
        float x2 = dot(x, x);
        if (x2 >= R2)
            continue;
        float xd = dot(d, x);
        if (g.kappa != 0.0)  // the curved carrier's coordinate, across the rings ("Curved crests")
            xd = ruga_gabor_curved(g.kappa, xd, dot(g.tc, x));
        float Q = xd * xd + (x2 - xd * xd) * iL2;  // elongated: Q = x2 when L = 1
        if (Q >= r2)
            continue;
        ruga_gabor_accumulate(ruga_hash(h), Q, xd, x, oL2, k, rinv2, w2pi, mode, acc);
    }
}

// Completes the gradients (x terms over L^2 plus the d terms) and scales every sum of a traversal to unit
// variance: g.norm for the carriers (the sin sums have the cos sums' variance: sin^2 also averages to 1/2),
// sqrt(2) g.norm for SUB's half of the kernels ("The subharmonic").
void ruga_gabor_acc_normalise(ruga_gabor_params g, int mode, vector d, output ruga_gabor_acc acc)
{
    float iL2 = 1.0 / (g.L * g.L);
    acc.gre = iL2 * acc.gre + acc.dre * d;
    acc.gim = iL2 * acc.gim + acc.dim * d;
    acc.hgre = iL2 * acc.hgre + acc.dhre * d;
    acc.hgim = iL2 * acc.hgim + acc.dhim * d;
    float hn = mode == RUGA_GABOR_SUB ? g.norm * M_SQRT2 : g.norm;
    acc.re *= g.norm; acc.gre *= g.norm; acc.im *= g.norm; acc.gim *= g.norm;
    acc.hre *= hn; acc.hgre *= hn; acc.him *= hn; acc.hgim *= hn;
}

// 3D sums at p (domain units) with frequency direction d (unit), normalised; gradients with respect to p.
// The real sums are even in d (d and -d give the same pattern), the sin sums odd.
ruga_gabor_acc ruga_gabor3_acc(ruga_gabor_params g, point p, vector d, int mode)
{
    ruga_gabor_acc acc = ruga_gabor_acc_zero();
    float cell_size = g.r * g.L;
    point q = p / cell_size;
    float cx = floor(q[0]), cy = floor(q[1]), cz = floor(q[2]);
    float r2 = g.r * g.r;
    float rinv2 = 1.0 / r2;
    float R2 = cell_size * cell_size;
    float iL2 = 1.0 / (g.L * g.L);
    float oL2 = 1.0 - iL2;
    float k = -M_PI * g.a * g.a;
    float w2pi = 2.0 * M_PI * g.f;
    // ruga_cell_seed(ix, iy, iz, seed) = hash(ix ^ hash(iy ^ hash(iz ^ hash(seed)))), its inner hashes hoisted
    // out of the loops (the same bits); a cell is skipped when its nearest point is beyond the kernel radius
    // (about 6 of the 27), the per-axis squared gaps summed as the loops nest. The x offsets are written out
    // (the centre column's gap is 0): 3 loop trips a row instead of 9 a layer, the same cells and bits, and about
    // 35 ns a call less in Cycles (docs/performance.md).
    float exm = q[0] - cx, exp1 = cx + 1.0 - q[0];
    float exm2 = exm * exm, exp2_ = exp1 * exp1;
    int hseed = ruga_hash(g.seed);
    for (int l = -1; l <= 1; l++) {
        float ez = clamp(q[2], cz + l, cz + l + 1) - q[2];
        float ez2 = ez * ez;
        int hz = ruga_hash(int(cz + l) ^ hseed);
        for (int j = -1; j <= 1; j++) {
            float ey = clamp(q[1], cy + j, cy + j + 1) - q[1];
            float eyz2 = ey * ey + ez2;
            if (eyz2 >= 1.0)
                continue;
            int hyz = ruga_hash(int(cy + j) ^ hz);
            float y = cy + j, z = cz + l;
            if (exm2 + eyz2 < 1.0)
                ruga_gabor_cell3(g, p, d, mode, cx - 1, y, z, hyz, cell_size, R2, r2, iL2, oL2, k, rinv2, w2pi, acc);
            ruga_gabor_cell3(g, p, d, mode, cx, y, z, hyz, cell_size, R2, r2, iL2, oL2, k, rinv2, w2pi, acc);
            if (exp2_ + eyz2 < 1.0)
                ruga_gabor_cell3(g, p, d, mode, cx + 1, y, z, hyz, cell_size, R2, r2, iL2, oL2, k, rinv2, w2pi, acc);
        }
    }
    ruga_gabor_acc_normalise(g, mode, d, acc);
    return acc;
}

// The impulses of one 2D cell (the loop body of ruga_gabor2_acc); d2 in components 0, 1.
void ruga_gabor_cell2(ruga_gabor_params g, point p, vector d2, int mode, float cx, float cy, int hy, float cell_size,
                      float R2, float r2, float iL2, float oL2, float k, float rinv2, float w2pi,
                      output ruga_gabor_acc acc)
{
    int state = ruga_hash(int(cx) ^ hy);
    int n = ruga_gabor_count(g.m, state);
    for (int s = 0; s < n; s++) {
        int h = ruga_gabor_impulse(state, s);
        vector u = ruga_hash_to_unit3(h);
        float xx = p[0] - (cx + u[0]) * cell_size;
        float xy = p[1] - (cy + u[1]) * cell_size;
        float x2 = xx * xx + xy * xy;
        if (x2 >= R2)
            continue;
        float xd = d2[0] * xx + d2[1] * xy;
        if (g.kappa != 0.0)
            xd = ruga_gabor_curved(g.kappa, xd, g.tc[0] * xx + g.tc[1] * xy);
        float Q = xd * xd + (x2 - xd * xd) * iL2;
        if (Q >= r2)
            continue;
        ruga_gabor_accumulate(ruga_hash(h), Q, xd, vector(xx, xy, 0), oL2, k, rinv2, w2pi, mode, acc);
    }
}

// 2D sums on (p[0], p[1]); d in components 0, 1; gradients in components 0, 1.
ruga_gabor_acc ruga_gabor2_acc(ruga_gabor_params g, point p, vector d, int mode)
{
    ruga_gabor_acc acc = ruga_gabor_acc_zero();
    float cell_size = g.r * g.L;
    float qx = p[0] / cell_size, qy = p[1] / cell_size;
    float cx = floor(qx), cy = floor(qy);
    float r2 = g.r * g.r;
    float rinv2 = 1.0 / r2;
    float R2 = cell_size * cell_size;
    float iL2 = 1.0 / (g.L * g.L);
    float oL2 = 1.0 - iL2;
    float k = -M_PI * g.a * g.a;
    float w2pi = 2.0 * M_PI * g.f;
    vector d2 = vector(d[0], d[1], 0);
    float gxm = qx - cx, gxp = cx + 1.0 - qx;
    float exm2 = gxm * gxm, exp2_ = gxp * gxp;  // squared gaps to the x columns either side (the centre's is 0)
    int hz = ruga_hash(0 ^ ruga_hash(g.seed));  // ruga_cell_seed(ix, iy, 0, seed), inner hashes hoisted
    for (int j = -1; j <= 1; j++) {
        float ey = clamp(qy, cy + j, cy + j + 1) - qy;
        float ey2 = ey * ey;
        int hy = ruga_hash(int(cy + j) ^ hz);
        float y = cy + j;
        if (exm2 + ey2 < 1.0)
            ruga_gabor_cell2(g, p, d2, mode, cx - 1, y, hy, cell_size, R2, r2, iL2, oL2, k, rinv2, w2pi, acc);
        if (ey2 < 1.0)
            ruga_gabor_cell2(g, p, d2, mode, cx, y, hy, cell_size, R2, r2, iL2, oL2, k, rinv2, w2pi, acc);
        if (exp2_ + ey2 < 1.0)
            ruga_gabor_cell2(g, p, d2, mode, cx + 1, y, hy, cell_size, R2, r2, iL2, oL2, k, rinv2, w2pi, acc);
    }
    ruga_gabor_acc_normalise(g, mode, d2, acc);
    return acc;
}

// The sums of `mode` in 2 or 3 dimensions.
ruga_gabor_acc ruga_gabor_sums(ruga_gabor_params g, point p, vector d, int mode, int dims)
{
    if (dims == 2)
        return ruga_gabor2_acc(g, p, d, mode);
    return ruga_gabor3_acc(g, p, d, mode);
}

// The real noise and its gradient (the microstructure's contrast, the Gabor fold field).
float ruga_gabor3(ruga_gabor_params g, point p, vector d, output vector grad)
{
    ruga_gabor_acc a = ruga_gabor3_acc(g, p, d, RUGA_GABOR_REAL);
    grad = a.gre;
    return a.re;
}

float ruga_gabor2(ruga_gabor_params g, point p, vector d, output vector grad)
{
    ruga_gabor_acc a = ruga_gabor2_acc(g, p, d, RUGA_GABOR_REAL);
    grad = a.gre;
    return a.re;
}

#endif  // RUGA_NOISE_GABOR_H
