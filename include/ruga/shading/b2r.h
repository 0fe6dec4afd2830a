// SPDX-License-Identifier: BSD-3-Clause
// Copyright Contributors to the Ruga Project.
//
// Bump-to-roughness (Hery, Kass & Ling 2014, "Geometry into Shading", Pixar Technical Memo 14-04): the part of a
// height field that the pixel footprint cannot resolve becomes microfacet slope variance, i.e. roughness and
// anisotropy, instead of sparkling (unfiltered bump) or vanishing (filtered bump).
//
// Conventions, shared by the shaders so their covariances add:
//   tangent frame  T = dP/ds made orthogonal to N, B = N x T (deformed surface, from the st Jacobian:
//                  shading/frame.h);
//   slope covariance C = E[grad h grad h^T] of the unresolved height in that frame, stored as (C_TT, C_TB, C_BB);
//   roughness r is "perceptual" (alpha = r^2), as in Cycles' Principled BSDF, PxrSurface and OpenPBR.
// A Beckmann/GGX surface of roughness alpha has slope variance alpha^2/2 per axis (Beckmann: exactly; GGX: the
// same second moment of the matched Beckmann lobe, which is the approximation TM 14-04 makes), so
//   Sigma = (alpha0^2 / 2) I + C,   alpha_u,v = sqrt(2 * eig(Sigma)),   alpha = sqrt(alpha_u alpha_v).

#ifndef RUGA_SHADING_B2R_H
#define RUGA_SHADING_B2R_H

#include "ruga/core/sym2.h"
#include "ruga/shading/frame.h"

// Slope covariance of a narrow-band height with variance `var` and spectrum centred at frequency f (cycles per
// unit) along the unit direction d of its domain, with Gaussian spectral spread a (the Gabor envelope: the power
// spectrum ~ exp(-2 pi |k - f d|^2 / a^2) has variance a^2 / (4 pi) per axis):
//   E[(grad h . u)(grad h . w)] = (2 pi)^2 var [ f^2 (d.u)(d.w) + a^2/(4 pi) (u.w) ].
// For a pure sinusoid A sin(2 pi f d.x): var = A^2/2, a = 0, i.e. (2 pi f A)^2 / 2 along d and 0 across.
// u, w are the domain directions whose slopes are wanted.
float ruga_narrowband_slope_cov(float var, float f, float a, vector d, vector u, vector w)
{
    float k2 = 4.0 * M_PI * M_PI * var;
    return k2 * (f * f * dot(d, u) * dot(d, w) + a * a / (4.0 * M_PI) * dot(u, w));
}

// Tangent-frame slope covariance of a narrow-band rest-domain pattern (see ruga_narrowband_slope_cov).
ruga_sym2 ruga_pattern_slope_cov(float var, float f, float a, vector d, vector pT, vector pB)
{
    return ruga_sym2_make(ruga_narrowband_slope_cov(var, f, a, d, pT, pT),
                          ruga_narrowband_slope_cov(var, f, a, d, pT, pB),
                          ruga_narrowband_slope_cov(var, f, a, d, pB, pB));
}

// Roughness from base roughness r0 (perceptual) and the unresolved slope covariance C (tangent frame T, B):
// roughness (perceptual, sqrt(sqrt(alpha_u alpha_v))), anisotropy = 1 - alpha_v/alpha_u in [0, 1), alpha_u >=
// alpha_v, and the direction of alpha_u on the surface. C = 0 returns r0 and 0 exactly.
void ruga_b2r(float r0, ruga_sym2 C, vector T, vector B, output float roughness, output float anisotropy,
              output float alpha_u, output float alpha_v, output vector direction)
{
    float base = clamp(r0, 0.0, 1.0);
    float a0 = base * base;
    direction = T;
    int finite = int(isfinite(C.a) && isfinite(C.b) && isfinite(C.c));
    if (finite == 0 || (C.a == 0.0 && C.b == 0.0 && C.c == 0.0)) {
        roughness = base;
        anisotropy = 0.0;
        alpha_u = a0;
        alpha_v = a0;
        return;
    }
    ruga_sym2 S = ruga_sym2_make(0.5 * a0 * a0 + max(C.a, 0.0), C.b, 0.5 * a0 * a0 + max(C.c, 0.0));
    float l1, l2;
    vector e1, e2;
    ruga_eigen(S, l1, l2, e1, e2);
    alpha_u = sqrt(2.0 * max(l1, 0.0));
    alpha_v = sqrt(2.0 * max(l2, 0.0));
    float alpha = sqrt(alpha_u * alpha_v);
    roughness = clamp(sqrt(alpha), 0.0, 1.0);
    anisotropy = alpha_u > 0.0 ? clamp(1.0 - alpha_v / alpha_u, 0.0, 1.0) : 0.0;
    vector d = e1[0] * T + e1[1] * B;
    float dl = length(d);
    direction = dl > 0.0 ? d / dl : T;
}

// Tangent-frame covariance from a parameter-space one: C_ij = p_i^T C_st p_j with p = ruga_pullback_st(e_i).
ruga_sym2 ruga_cov_st_to_frame(ruga_sym2 c, vector pT, vector pB)
{
    float tt = pT[0] * (c.a * pT[0] + c.b * pT[1]) + pT[1] * (c.b * pT[0] + c.c * pT[1]);
    float tb = pT[0] * (c.a * pB[0] + c.b * pB[1]) + pT[1] * (c.b * pB[0] + c.c * pB[1]);
    float bb = pB[0] * (c.a * pB[0] + c.b * pB[1]) + pB[1] * (c.b * pB[0] + c.c * pB[1]);
    return ruga_sym2_make(tt, tb, bb);
}

#endif  // RUGA_SHADING_B2R_H
