// SPDX-License-Identifier: BSD-3-Clause
// Copyright Contributors to the Ruga Project.
//
// Deformation analysis: strain tensors (Eq. 2), principal stretches and engineering strains (Eq. 3, Eq. 4),
// principal directions lifted to 3D with the rest basis (Eq. 5).
//
// Two models (parameter strain_model):
//   "paper"     F = g G^-1, B = F F^T, e = (I - B^-1)/2 (Eq. 2); eigenvalues of B are sigma^4 when the UV
//               map is conformal, hence the fourth roots of Eq. 3. Directions are B's eigenvectors in the
//               Euclidean parameter plane. Exact only for conformal UVs (G = c^2 I); otherwise the UV layout's
//               own stretch leaks into the result.
//   "intrinsic" the exact principal stretches of the surface map: g v = lambda G v, lambda = sigma^2,
//               solved by whitening with the Cholesky factor G = L L^T: C = L^-1 g L^-T, v = L^-T w. The
//               result depends only on the two surfaces, not on how the UV layout is stretched.
// Two measures (parameter strain_measure): "cauchy_green" eigensolves B (or C) itself (Eq. 3);
// "euler_almansi" eigensolves e = (I - X^-1)/2 and recovers lambda = 1/(1 - 2 mu) (Eq. 4). The map mu ->
// lambda is monotone, so both give the same directions and, up to rounding, the same strains.

#ifndef RUGA_DEFORM_STRAIN_H
#define RUGA_DEFORM_STRAIN_H

#include "ruga/core/sym2.h"
#include "ruga/deform/metric.h"

// strain_model and strain_measure codes, in the order of their options (ruga/core/enum.h)
#define RUGA_MODEL_INTRINSIC 0
#define RUGA_MODEL_PAPER 1
#define RUGA_MEASURE_CAUCHY_GREEN 0
#define RUGA_MEASURE_EULER_ALMANSI 1

// Principal stretches are clamped to [1/RUGA_SIGMA_MAX, RUGA_SIGMA_MAX] so extreme deformations (1e-6 or
// 1e6 area ratios) give large but finite strains.
#define RUGA_SIGMA_MAX 1e6
#define RUGA_REST_RATIO 1e-12
#define RUGA_DEFORMED_RATIO 1e-30

struct ruga_deformation {
    int valid;              // 1 when both fundamental forms were usable
    float stretch;          // eps_s = sigma1 - 1
    float compression;      // eps_c = 1/sigma2 - 1 (positive when compressed, negative when all stretched)
    float sigma1;           // principal stretches, sigma1 >= sigma2
    float sigma2;
    float area_ratio;       // sqrt(det g / det G) = sigma1 * sigma2
    vector stretch_st;      // principal directions in parameter space (components 0, 1)
    vector compression_st;
    vector stretch_dir;     // the same lifted to the rest pose (Eq. 5), unit length
    vector compression_dir;
    vector dPref_ds;        // rest Jacobian [dPref/ds dPref/dt]
    vector dPref_dt;
    vector dP_ds;           // deformed Jacobian [dP/ds dP/dt]
    vector dP_dt;
    vector n_rest;          // unit normals of the rest and deformed Jacobians (n_p, n_q)
    vector n_def;
};

// Eigenvalues lambda1 >= lambda2 and directions of the SPD tensor X, through X itself (Cauchy-Green, Eq. 3)
// or through the Euler-Almansi tensor e = (I - X^-1)/2 (Eq. 4): lambda = 1/(1 - 2 mu).
void ruga_principal(ruga_sym2 X, int measure, output float l1, output float l2, output vector v1, output vector v2)
{
    if (measure == RUGA_MEASURE_EULER_ALMANSI) {
        ruga_sym2 e = ruga_sym2_scale(ruga_sym2_sub(ruga_sym2_make(1, 0, 1), ruga_inverse(X)), 0.5);
        float mu1, mu2;
        ruga_eigen(e, mu1, mu2, v1, v2);
        // mu < 1/2 for SPD X; guard the division against rounding at the extremes
        l1 = 1.0 / max(1.0 - 2.0 * mu1, 1e-30);
        l2 = 1.0 / max(1.0 - 2.0 * mu2, 1e-30);
    } else {
        ruga_eigen(X, l1, l2, v1, v2);
    }
}

// A unit tangent fallback for degenerate input: the rest Jacobian's first usable column, else world X.
void ruga_fallback_directions(vector a, vector b, vector n, output vector d1, output vector d2)
{
    d1 = vector(1, 0, 0);
    if (length(a) > 0.0 && isfinite(length(a)))
        d1 = normalize(a);
    else if (length(b) > 0.0 && isfinite(length(b)))
        d1 = normalize(b);
    vector c = cross(n, d1);
    d2 = (length(c) > 0.0 && isfinite(length(c))) ? normalize(c) : (fabs(d1[2]) < 0.9 ? normalize(cross(vector(0, 0, 1), d1)) : vector(0, 1, 0));
}

// The deformation record for the two Jacobians with zero strain (valid = 0): what degenerate input yields.
ruga_deformation ruga_deformation_none(vector dPref_ds, vector dPref_dt, vector dP_ds, vector dP_dt)
{
    ruga_deformation r;
    r.dPref_ds = dPref_ds;
    r.dPref_dt = dPref_dt;
    r.dP_ds = dP_ds;
    r.dP_dt = dP_dt;
    r.n_rest = ruga_jacobian_normal(dPref_ds, dPref_dt);
    r.n_def = ruga_jacobian_normal(dP_ds, dP_dt);
    r.valid = 0;
    r.stretch = 0;
    r.compression = 0;
    r.sigma1 = 1;
    r.sigma2 = 1;
    r.area_ratio = 1;
    r.stretch_st = vector(1, 0, 0);
    r.compression_st = vector(0, 1, 0);
    ruga_fallback_directions(dPref_ds, dPref_dt, r.n_rest, r.stretch_dir, r.compression_dir);
    return r;
}

// Strain from the two first fundamental forms G (rest) and g (deformed) over the UV map (Eq. 1), with their
// determinants; the rest Jacobian lifts the directions (Eq. 5). The deformed Jacobian is only recorded.
ruga_deformation ruga_strain_from_forms(ruga_sym2 G, float detG, ruga_sym2 g, float detg, vector dPref_ds,
                                        vector dPref_dt, vector dP_ds, vector dP_dt, int model, int measure)
{
    ruga_deformation r = ruga_deformation_none(dPref_ds, dPref_dt, dP_ds, dP_dt);
    // The rest pose must be a proper surface (principal lengths within 1e6 of each other); the deformed one
    // may be squashed or stretched up to the 1e6 clamp of the principal stretches in either direction.
    if (ruga_metric_valid(G, detG, RUGA_REST_RATIO) == 0 || ruga_metric_valid(g, detg, RUGA_DEFORMED_RATIO) == 0)
        return r;

    float l1, l2, root;
    vector v1, v2;
    if (model == RUGA_MODEL_PAPER) {
        ruga_mat2 F = ruga_mat2_mul(ruga_mat2_from_sym(g), ruga_mat2_from_sym(ruga_inverse(G)));  // Eq. 2
        ruga_sym2 B = ruga_mul_transpose(F);                                         // Eq. 2
        ruga_principal(B, measure, l1, l2, v1, v2);
        root = 0.25;  // eigenvalues of B are sigma^4 (Eq. 3)
    } else {
        ruga_mat2 Linv = ruga_whitening(G);
        ruga_sym2 C = ruga_congruence(Linv, g);  // C = L^-1 g L^-T, similar to G^-1 g
        vector w1, w2;
        ruga_principal(C, measure, l1, l2, w1, w2);
        v1 = ruga_unwhiten(Linv, w1);  // v = L^-T w: G-orthonormal
        v2 = ruga_unwhiten(Linv, w2);
        root = 0.5;  // eigenvalues of C are sigma^2
    }
    // sigma1 from the larger eigenvalue (accurate); sigma2 from sigma1 sigma2 = sqrt(det g / det G) in both
    // models (det B = det(F)^2 = (det g / det G)^2 for the paper's), which keeps its relative accuracy where
    // l2 << l1 and the float eigenvalue l2 would be rounding noise.
    float ar = sqrt(detg / detG);
    float s1 = clamp(pow(max(l1, 0.0), root), 1.0 / RUGA_SIGMA_MAX, RUGA_SIGMA_MAX);
    float s2 = clamp(ar / s1, 1.0 / RUGA_SIGMA_MAX, RUGA_SIGMA_MAX);
    vector d1 = v1[0] * dPref_ds + v1[1] * dPref_dt;  // Eq. 5, with the rest basis
    vector d2 = v2[0] * dPref_ds + v2[1] * dPref_dt;
    float n1 = length(d1), n2 = length(d2);
    if (!(isfinite(s1) && isfinite(s2) && n1 > 0.0 && n2 > 0.0 && isfinite(n1) && isfinite(n2) && isfinite(ar)))
        return r;
    r.valid = 1;
    r.sigma1 = s1;
    r.sigma2 = s2;
    r.stretch = s1 - 1.0;        // Eq. 3 / Eq. 4: eps_s
    r.compression = 1.0 / s2 - 1.0;  // eps_c
    r.area_ratio = ar;
    r.stretch_st = v1;
    r.compression_st = v2;
    r.stretch_dir = d1 / n1;
    r.compression_dir = d2 / n2;
    return r;
}

// Strain of the map rest -> deformed from the two Jacobians (columns d/ds, d/dt).
ruga_deformation ruga_strain_from_jacobians(vector dPref_ds, vector dPref_dt, vector dP_ds, vector dP_dt,
                                            int model, int measure)
{
    ruga_sym2 G = ruga_first_fundamental_form(dPref_ds, dPref_dt);  // Eq. 1, rest
    ruga_sym2 g = ruga_first_fundamental_form(dP_ds, dP_dt);        // Eq. 1, deformed
    // determinants as squared cross products: no cancellation, so sigma2 of extreme squashes stays accurate
    vector cr = cross(dPref_ds, dPref_dt), cd = cross(dP_ds, dP_dt);
    return ruga_strain_from_forms(G, dot(cr, cr), g, dot(cd, cd), dPref_ds, dPref_dt, dP_ds, dP_dt, model, measure);
}

// C a for the symmetric 3x3 C = I + 2 E, E given as its diagonal (xx, yy, zz) and off-diagonal (xy, xz, yz).
vector ruga_cauchy_green_apply(vector e_diag, vector e_off, vector a)
{
    return a + 2.0 * vector(e_diag[0] * a[0] + e_off[0] * a[1] + e_off[1] * a[2],
                            e_off[0] * a[0] + e_diag[1] * a[1] + e_off[2] * a[2],
                            e_off[1] * a[0] + e_off[2] * a[1] + e_diag[2] * a[2]);
}

// Strain from a host-supplied Green-Lagrange tensor E = (F^T F - I)/2 of the rest pose (3x3, in the space of
// the rest Jacobian a = dX/ds, b = dX/dt, up to scale): for a rest tangent w, |F w|^2 = w^T (I + 2 E) w, so the
// deformed first fundamental form is g = J^T (I + 2 E) J with J = [a b] (Eq. 1 without the deformed Jacobian).
// A per-vertex E interpolated across the triangles makes the strain and its directions continuous where
// the Jacobians of a linear mesh are constant per triangle (docs/folds.md).
ruga_deformation ruga_strain_from_green(vector a, vector b, vector e_diag, vector e_off, vector dP_ds,
                                        vector dP_dt, int model, int measure)
{
    ruga_sym2 G = ruga_first_fundamental_form(a, b);
    vector Ca = ruga_cauchy_green_apply(e_diag, e_off, a), Cb = ruga_cauchy_green_apply(e_diag, e_off, b);
    ruga_sym2 g = ruga_sym2_make(dot(a, Ca), 0.5 * (dot(a, Cb) + dot(b, Ca)), dot(b, Cb));
    vector cr = cross(a, b);
    return ruga_strain_from_forms(G, dot(cr, cr), g, ruga_det(g), a, b, dP_ds, dP_dt, model, measure);
}

// The deformation as a ruga_wrinkles layer hands it on (its outputs stretch = sigma1 - 1, compression = 1/sigma2 - 1
// and the unit stretch_dir, compression_dir on the rest surface), with the rest Jacobian [dPref/ds dPref/dt] for
// the directions in st (least squares, G^-1 J^T e): the fields a layer above reads in place of its own analysis.
// valid = 0 where the values are not finite or a stretch is not positive.
ruga_deformation ruga_deformation_linked(float stretch, float compression, vector stretch_dir, vector compression_dir,
                                         vector dPref_ds, vector dPref_dt)
{
    ruga_deformation d;
    d.stretch = stretch;
    d.compression = compression;
    d.sigma1 = 1.0 + stretch;
    d.sigma2 = compression > -1.0 ? 1.0 / (1.0 + compression) : 0.0;
    d.area_ratio = d.sigma1 * d.sigma2;
    d.stretch_dir = stretch_dir;
    d.compression_dir = compression_dir;
    d.dPref_ds = dPref_ds;
    d.dPref_dt = dPref_dt;
    ruga_sym2 gi = ruga_inverse(ruga_first_fundamental_form(dPref_ds, dPref_dt));
    float a = dot(dPref_ds, stretch_dir), b = dot(dPref_dt, stretch_dir);
    d.stretch_st = vector(gi.a * a + gi.b * b, gi.b * a + gi.c * b, 0);
    a = dot(dPref_ds, compression_dir);
    b = dot(dPref_dt, compression_dir);
    d.compression_st = vector(gi.a * a + gi.b * b, gi.b * a + gi.c * b, 0);
    d.dP_ds = vector(0);
    d.dP_dt = vector(0);
    d.n_rest = vector(0);
    d.n_def = vector(0);
    d.valid = int(d.sigma1 > 0.0 && d.sigma2 > 0.0 && isfinite(d.sigma1 + d.sigma2) &&
                  isfinite(dot(stretch_dir, compression_dir)));
    return d;
}

// The full analysis in the shading context: Jacobians of the UV map at the rest pose (Pref) and the deformed
// pose (P) from screen-space derivatives (metric.h), then the strain. Degenerate input yields valid = 0 with zero
// strain.
ruga_deformation ruga_deformation_analysis(point Pdef, point Prest, point st, int model, int measure)
{
    vector a, b, c, d;
    ruga_jacobian(Prest, st, a, b);
    ruga_jacobian(Pdef, st, c, d);
    return ruga_strain_from_jacobians(a, b, c, d, model, measure);
}

// The same with the strain from the host's per-vertex Green-Lagrange tensor (ruga_strain_from_green), given in
// object space (binding.h); analysis space is a similarity of it, whose scale cancels in g G^-1. The deformed
// Jacobian is still taken from P (bump, displacement, b2r).
ruga_deformation ruga_deformation_analysis_green(point Pdef, point Prest, point st, vector e_diag, vector e_off,
                                                 int model, int measure)
{
    vector a, b, c, d;
    ruga_jacobian(Prest, st, a, b);
    ruga_jacobian(Pdef, st, c, d);
    return ruga_strain_from_green(a, b, e_diag, e_off, c, d, model, measure);
}

// Directional stretch: lambda = |F r| for the unit rest tangent r along the parameter-space direction
// u = (cos theta, sin theta) (r = J_rest u / |J_rest u|). In the principal frame of the rest surface (Eq. 5:
// stretch_dir, compression_dir, orthonormal there) F r has length sqrt(sigma1^2 cos^2 phi + sigma2^2 sin^2 phi),
// phi the angle of r from stretch_dir; so it holds for the strain from the derivatives and from the per-vertex
// tensor alike. 1 where the analysis is invalid (no strain).
float ruga_directional_stretch(ruga_deformation d, float theta)
{
    vector r = cos(theta) * d.dPref_ds + sin(theta) * d.dPref_dt;
    float l = length(r);
    if (d.valid == 0 || !(l > 0.0))
        return 1.0;
    r /= l;
    float c = dot(r, d.stretch_dir), s = dot(r, d.compression_dir);
    float n = c * c + s * s;  // 1 up to rounding (r lies in the rest tangent plane)
    return n > 0.0 ? sqrt((d.sigma1 * d.sigma1 * c * c + d.sigma2 * d.sigma2 * s * s) / n) : 1.0;
}

#endif  // RUGA_DEFORM_STRAIN_H
