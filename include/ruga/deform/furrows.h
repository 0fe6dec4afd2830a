// SPDX-License-Identifier: BSD-3-Clause
// Copyright Contributors to the Ruga Project.
//
// The microstructure's strain response (ruga_microstructure, include/ruga/body/microstructure.h): furrows grow
// deeper and narrower where the skin compresses across them, shallower and wider where it stretches (Nagano et al.
// 2015, "Skin Microstructure Deformation with Displacement Map Convolution", ACM TOG 34(4) 109; Disney Research,
// "Fast Dynamic Facial Wrinkles", 2024), on top of the stretch the pattern on Pref already undergoes. Derived in
// docs/derivations/micro-strain.md; what the code does:
//  - the normal strain across a furrow of normal n (the Worley gradient of its pair, Eq. 6), from the principal
//    stretches sigma1, sigma2 along e1, e2 (deform/strain.h, Eq. 3-5), c = n.e1, s = n.e2:
//        lambda_n^2 = (sigma1^2 c^2 + sigma2^2 s^2) / (c^2 + s^2),   eps_n = lambda_n - 1 (deadband, clamped)
//  - depth D = exp(-k eps_n) and width W = 1/D (the cross-section kept), k the Furrow Strain Gain: each step of
//    Eq. 6 widened by W, and the furrow mask 1 - C deepened by the steps' weighted D_eff - 1;
//  - the unresolved slope covariance v I becomes v M, M = 2 <exp(-4 k eps(theta)) n n^T>_theta in (e1, e2), by the
//    midpoint rule over RUGA_FURROW_ORIENTATIONS orientations.
// At rest (strains within RUGA_FURROW_DEADBAND) the pattern is exactly the static one.

#ifndef RUGA_DEFORM_FURROWS_H
#define RUGA_DEFORM_FURROWS_H

#include "ruga/core/sym2.h"
#include "ruga/deform/strain.h"
#include "ruga/filter/aastep.h"

#define RUGA_FURROW_DEADBAND 1e-6
#define RUGA_FURROW_ORIENTATIONS 8
#define RUGA_FURROW_MIN_WEIGHT 1e-4

struct ruga_furrow_strain {
    int on;          // 1 when the response is enabled and some normal strain exceeds the deadband
    float gain;      // k
    float s1sq;      // sigma1^2, sigma2^2
    float s2sq;
    vector a1;       // e1, e2 for a normal given as a gradient in the pattern's domain: c = n.a1, s = n.a2
    vector a2;
    vector t1;       // e1, e2 in the frame of the b2r's pullback (rest space, or st for the uv domain)
    vector t2;
};

// The response's setup from the deformation d: enabled (the shader's Strain Response) and gain k; uv_space: the
// pattern lives on st (its gradients are covectors of st: a = G^-1 J^T e, J the rest Jacobian, so that n.a is
// the rest-space n.e of the furrow's normal), else on the rest pose (a = e).
ruga_furrow_strain ruga_furrow_setup(int enabled, float gain, ruga_deformation d, int uv_space)
{
    ruga_furrow_strain fs;
    fs.gain = clamp(gain, 0.0, 10.0);
    fs.on = int(enabled != 0 && d.valid != 0 && fs.gain > 0.0 && isfinite(d.sigma1 + d.sigma2) &&
                (fabs(d.sigma1 - 1.0) > RUGA_FURROW_DEADBAND || fabs(d.sigma2 - 1.0) > RUGA_FURROW_DEADBAND));
    fs.s1sq = d.sigma1 * d.sigma1;
    fs.s2sq = d.sigma2 * d.sigma2;
    fs.a1 = d.stretch_dir;
    fs.a2 = d.compression_dir;
    fs.t1 = d.stretch_dir;
    fs.t2 = d.compression_dir;
    if (uv_space != 0) {
        ruga_sym2 gi = ruga_inverse(ruga_first_fundamental_form(d.dPref_ds, d.dPref_dt));
        float p = dot(d.dPref_ds, d.stretch_dir), q = dot(d.dPref_dt, d.stretch_dir);
        fs.a1 = vector(gi.a * p + gi.b * q, gi.b * p + gi.c * q, 0);
        p = dot(d.dPref_ds, d.compression_dir);
        q = dot(d.dPref_dt, d.compression_dir);
        fs.a2 = vector(gi.a * p + gi.b * q, gi.b * p + gi.c * q, 0);
        float l = ruga_hypot(d.stretch_st[0], d.stretch_st[1]);
        fs.t1 = l > 0.0 ? vector(d.stretch_st[0], d.stretch_st[1], 0) / l : vector(1, 0, 0);
        fs.t2 = vector(-fs.t1[1], fs.t1[0], 0);
        fs.on = int(fs.on != 0 && isfinite(fs.a1[0] + fs.a1[1] + fs.a2[0] + fs.a2[1]));
    }
    return fs;
}

// No response: the static pattern's steps.
ruga_furrow_strain ruga_furrow_none()
{
    ruga_furrow_strain fs;
    fs.on = 0;
    fs.gain = 0.0;
    fs.s1sq = 1.0;
    fs.s2sq = 1.0;
    fs.a1 = vector(1, 0, 0);
    fs.a2 = vector(0, 1, 0);
    fs.t1 = fs.a1;
    fs.t2 = fs.a2;
    return fs;
}

// eps with the deadband taken out and clamped (see the top).
float ruga_furrow_eps(float lambda_sq)
{
    float e = sqrt(max(lambda_sq, 0.0)) - 1.0;
    e -= clamp(e, -RUGA_FURROW_DEADBAND, RUGA_FURROW_DEADBAND);
    return clamp(e, -0.5, 1.0);
}

// The normal strain eps_n across a furrow whose normal in the pattern's domain is n (any length); 0 for a
// normal with no component on the surface.
float ruga_furrow_normal_strain(ruga_furrow_strain fs, vector n)
{
    float c = dot(n, fs.a1), s = dot(n, fs.a2);
    float den = c * c + s * s;
    if (!(den > 0.0))
        return 0.0;
    return ruga_furrow_eps((fs.s1sq * c * c + fs.s2sq * s * s) / den);
}

// One step of Eq. 6 under the response: ruga_aastep_folded(edge, x, w, soft, shape) of its furrow (normal n) widened
// by W, with the furrow's depth factor D in depth (1 with the response off: the static step itself). slope: d/dx.
float ruga_furrow_step(ruga_furrow_strain fs, vector n, float edge, float x, float w, float soft, int shape,
                       output float slope, output float depth)
{
    depth = 1.0;
    if (fs.on == 0)
        return ruga_aastep_folded(edge, x, w, soft, shape, slope);
    depth = exp(-fs.gain * ruga_furrow_normal_strain(fs, n));
    float W = 1.0 / depth;
    return ruga_aastep_folded(edge * W, x, w, soft * W, shape, slope);
}

// The unresolved slope covariance of the pattern, v I at rest, as v M: M = m1 t1 t1^T + m2 t2 t2^T (see the top),
// projected on the pulled-back tangents pT, pB of the b2r frame: (M_TT, M_TB, M_BB).
ruga_sym2 ruga_furrow_slope_tensor(ruga_furrow_strain fs, vector pT, vector pB)
{
    float m1 = 0.0, m2 = 0.0;
    for (int j = 0; j < RUGA_FURROW_ORIENTATIONS; j++) {
        float th = (j + 0.5) * M_PI / RUGA_FURROW_ORIENTATIONS;
        float c = cos(th), s = sin(th);
        float r = exp(-4.0 * fs.gain * ruga_furrow_eps(fs.s1sq * c * c + fs.s2sq * s * s));
        m1 += r * c * c;
        m2 += r * s * s;
    }
    m1 *= 2.0 / RUGA_FURROW_ORIENTATIONS;
    m2 *= 2.0 / RUGA_FURROW_ORIENTATIONS;
    float t1 = dot(pT, fs.t1), t2 = dot(pT, fs.t2), b1 = dot(pB, fs.t1), b2 = dot(pB, fs.t2);
    return ruga_sym2_make(m1 * t1 * t1 + m2 * t2 * t2, m1 * t1 * b1 + m2 * t2 * b2, m1 * b1 * b1 + m2 * b2 * b2);
}

#endif  // RUGA_DEFORM_FURROWS_H
