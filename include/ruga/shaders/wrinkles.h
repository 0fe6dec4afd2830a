// SPDX-License-Identifier: BSD-3-Clause
// Copyright Contributors to the Ruga Project.
//
// The body of ruga_wrinkles: deformation analysis of a mesh against its rest pose, and the dynamic wrinkles it
// drives. "Enhancing Mesh Deformation Realism for Synthesizing Wrinkles" (SIGGRAPH Asia 2024 Technical
// Communication): Section 1 (deformation analysis, Eq. 1-5), Section 2 (dynamic wrinkles: solid anisotropic
// Gabor noise on Pref, oriented by the compression direction, filtered by the pixel footprint), the fold
// response and morphology of include/ruga/deform/response.h and include/ruga/noise/folds.h, and the
// bump-to-roughness of the filtered-out folds (Hery, Kass & Ling 2014).
//
// ruga_wrinkles_shade() takes the shader's inputs in declaration order, then base_gradient_connected (the
// wrapper's isconnected(base_gradient): a function cannot ask whether its argument is connected), then the
// outputs in declaration order, and writes every output. shaders/ruga_wrinkles.osl declares the parameters
// and calls it; tools/rugakit/emit/mtlx.py generates the MaterialX genosl wrapper from the compiled interface.

#ifndef RUGA_SHADERS_WRINKLES_H
#define RUGA_SHADERS_WRINKLES_H

#include "ruga/deform/response.h"
#include "ruga/deform/strain.h"
#include "ruga/filter/footprint.h"
#include "ruga/noise/folds.h"
#include "ruga/noise/gabor.h"
#include "ruga/noise/phasor.h"
#include "ruga/shading/b2r.h"
#include "ruga/shading/bump.h"
#include "ruga/shaders/common.h"

void ruga_wrinkles_shade(
    point Pref, point st, string pref_space, string uv_source, string strain_model, string strain_measure,
    string strain_source, vector strain_diag, vector strain_offdiag, vector strain_curvature,
    float rho, float omega, string response_model, float film_thickness, float stiffness_ratio, int finite_strain,
    float region, float region_film_thickness, float region_stiffness_ratio, float region_bandwidth,
    float region_crest_length, float region2, float region2_film_thickness, float region2_stiffness_ratio,
    float region2_bandwidth, float region2_crest_length, string fold_noise, float crest_length, float crease,
    float crease_onset, float fold_localisation, float localisation_onset,
    float compression_threshold, float full_compression, float response_gamma, float stretch_smoothing,
    float bandwidth, int impulses, int seed, string noise_space, float uv_scale, float filter_width,
    float micro_movement, float micro_speed, float frame_time, float base_roughness, float base_height,
    vector base_gradient, vector base_slope_covariance, int base_gradient_connected,
    output float height, output vector height_gradient, output vector displacement, output normal bump_normal,
    output float wrinkle_amount, output float roughness, output float anisotropy, output vector aniso_direction,
    output normal specular_normal, output vector slope_covariance, output color tension, output float stretch,
    output float compression, output vector stretch_dir, output vector compression_dir, output float area_ratio,
    output float strain_binding,
    output float rest_binding, output float uv_binding)
{
    int model = ruga_enum("ruga_wrinkles", "strain_model", strain_model, "intrinsic", "paper", "", "", "");
    int measure = ruga_enum("ruga_wrinkles", "strain_measure", strain_measure, "cauchy_green", "euler_almansi", "", "",
                            "");
    int response = ruga_enum("ruga_wrinkles", "response_model", response_model, "physical", "artist", "", "", "");
    int uv_space = ruga_noise_space("ruga_wrinkles", noise_space);
    int phasor = ruga_enum("ruga_wrinkles", "fold_noise", fold_noise, "phasor", "gabor", "", "", "") ==
                 RUGA_FOLD_NOISE_PHASOR;

    // Binding: the rest pose and the UV map as the host delivers them, P and rest in object space (binding.h)
    ruga_binding bind = ruga_shader_bind("ruga_wrinkles", Pref, st, pref_space, uv_source, 1, "no strain, no wrinkles");
    rest_binding = bind.rest_source;
    uv_binding = bind.uv_source;
    point uvp = bind.uv;

    // Section 1: deformation analysis (Eq. 1-5), in analysis space; the strain from the host's per-vertex
    // tensor when it supplies one (binding.h, strain_source), else from the derivatives
    int vertex;
    ruga_deformation d = ruga_shader_strain("ruga_wrinkles", bind, uvp, strain_source, strain_diag, strain_offdiag,
                                            model, measure, vertex);
    strain_binding = vertex;
    stretch = d.stretch;
    compression = d.compression;
    tension = color(stretch, compression, 0);
    stretch_dir = d.stretch_dir;
    compression_dir = d.compression_dir;
    area_ratio = d.area_ratio;

    // Section 2: dynamic wrinkles. Amplitude and frequency from the strain response (artist curve, or the
    // film-on-foundation mechanics: response.h), fold fields (phasor.h, or folds.h's Gabor sum) faded by the
    // footprint filter; a region mask or two blend up to three physical materials (response.h).
    point q = uv_space ? point(uvp[0] * uv_scale, uvp[1] * uv_scale, 0) : bind.p_rest;
    vector dir = uv_space ? d.compression_st : d.compression_dir;
    if (uv_space) {
        float l = ruga_hypot(dir[0], dir[1]);
        dir = l > 0.0 ? dir / l : vector(1, 0, 0);
    }
    // The crests' curvature (gabor.h, "Curved crests"), from the host's per-vertex curvature of the compression
    // field, kappa d in object space (strain_curvature; sign-free as d is): interpolated across the faces it is
    // continuous. From derivatives there is none (the direction is constant per triangle), and the derivatives of
    // the interpolated strain would give one constant per triangle, whose steps show as seams of the long kernels
    // (docs/folds.md). Curvature is 1/length: analysis space is object space times bind.scale.
    float kappa = 0.0;
    vector crest_dir = vector(0);
    if (vertex && !uv_space) {
        vector t = cross(d.n_rest, dir);
        float tl = length(t);
        kappa = dot(strain_curvature, dir) / bind.scale;
        if (tl > 0.0 && isfinite(kappa))
            crest_dir = t / tl;
        else
            kappa = 0.0;
    }
    float w0, w1, w2;
    ruga_region_weights(response == RUGA_RESPONSE_PHYSICAL, region, region2, w0, w1, w2);
    float h = 0.0;
    vector grad_q = vector(0);  // gradient of the wrinkle height in the noise domain
    float fk[3], ak[3], var_k[3], hk2[3] = { 0, 0, 0 };
    wrinkle_amount = 0.0;
    for (int k = 0; k < 3; k++) {
        float wk = k == 0 ? w0 : (k == 1 ? w1 : w2);
        fk[k] = 1.0; ak[k] = 1.0; var_k[k] = 0.0;
        if (wk <= 0.0)
            continue;
        float f, f_grid, amp, resp, s, beta = 0.0;
        if (response == RUGA_RESPONSE_PHYSICAL) {
            float eps_cr, hf, rf;
            ruga_region_material(k, film_thickness, stiffness_ratio, region_film_thickness, region_stiffness_ratio,
                                 region2_film_thickness, region2_stiffness_ratio, hf, rf);
            float crease_r;
            ruga_physical_response_fold(hf, rf, d.compression, d.stretch, full_compression, stretch_smoothing,
                                        finite_strain, phasor ? RUGA_FOLD_FIELD_PROFILE : RUGA_FOLD_FIELD_GAUSSIAN,
                                        crease, crease_onset, f, f_grid, amp, resp, eps_cr, crease_r);
            // the phasor profile's crease ratio from the mechanics (response.h); the Gabor profile's sharpness
            // grows from the critical strain to Full Compression
            s = phasor ? crease_r : ruga_fold_sharpness(d.compression, eps_cr / (1.0 - eps_cr), full_compression, crease);
            beta = ruga_fold_localisation(max(d.compression, 0.0) / (1.0 + max(d.compression, 0.0)),
                                          localisation_onset, fold_localisation);
            amp *= ruga_fold_localised_gain(beta);
        } else {
            f = clamp(omega, 1e-3, 1e5);
            f_grid = f;
            resp = ruga_wrinkle_response(d.compression, d.stretch, compression_threshold, full_compression,
                                         response_gamma, stretch_smoothing);
            amp = clamp(rho, 0.0, 1.0) * resp;
            s = ruga_fold_sharpness(d.compression, compression_threshold, full_compression, crease);
        }
        float gain, removed = 0.0, f_removed = f;
        vector gq;
        ruga_gabor_params g;
        // the fold kernel per material: each region has its own bandwidth and crest length (artist mode: k = 0)
        float bw = ruga_region_value(k, bandwidth, region_bandwidth, region2_bandwidth);
        float crest = ruga_region_value(k, crest_length, region_crest_length, region2_crest_length);
        float hk;
        if (phasor) {
            hk = ruga_fold_field_phasor(amp, f, f_grid, s, beta, bw, float(impulses), seed, crest, uv_space ? 2 : 3, q,
                                        dir, kappa, crest_dir, Dx(q), Dy(q), filter_width, micro_movement,
                                        frame_time * micro_speed, gq, gain, removed, f_removed, g);
        } else {
            hk = ruga_fold_field_localised(amp, f, f_grid, s, beta, bw, float(impulses), seed, crest, uv_space ? 2 : 3,
                                           q, dir, kappa, crest_dir, Dx(q), Dy(q), filter_width, micro_movement,
                                           frame_time * micro_speed, gq, gain, g);
            removed = max(1.0 - gain * gain, 0.0);
        }
        h += wk * hk;
        hk2[k] = hk;
        grad_q += wk * gq;
        wrinkle_amount += wk * (amp > 0.0 ? min(resp, 1.0) : 0.0) * gain;  // 0 with rho = 0
        fk[k] = f_removed;  // the slopes the filter removed are at f (Gabor), at the harmonics' mean (phasor)
        ak[k] = g.a;
        var_k[k] = wk * wk * amp * amp * removed;  // what the filter removed
    }
    height = base_height + h;

    // The deformed Jacobian in common space (the analysis ran in object space): bump, displacement, b2r.
    vector dP_ds, dP_dt;
    ruga_jacobian(P, uvp, dP_ds, dP_dt);

    // The normal the height displaces along: the deformed normal (n_q), oriented like N.
    normal Nn = normalize(N);
    vector nd = ruga_jacobian_normal(dP_ds, dP_dt);
    if (dot(nd, nd) > 0.0)
        Nn = normal(dot(nd, Nn) < 0.0 ? -nd : nd);
    displacement = height * Nn;

    // Bumped normal from the analytic gradient: parameter-space derivatives of the wrinkle height through
    // the rest Jacobian (or st directly), plus base_height's own (its base_gradient when connected, else
    // Dx/Dy of base_height), onto the deformed surface.
    float hs = uv_space ? grad_q[0] * uv_scale : dot(grad_q, d.dPref_ds);
    float ht = uv_space ? grad_q[1] * uv_scale : dot(grad_q, d.dPref_dt);
    float bs, bt;
    ruga_layer_st_gradient(base_height, base_gradient, base_gradient_connected, Dx(uvp), Dy(uvp), bs, bt);
    if (w0 < 1.0) {  // the masks' own slope: d/d(s,t) of w0 h0 + w1 h1 + w2 h2 adds (h1 - h0) dw1 + (h2 - h0) dw2
        float ws, wt, vs, vt;
        ruga_st_derivatives(Dx(w1), Dy(w1), Dx(uvp), Dy(uvp), ws, wt);
        ruga_st_derivatives(Dx(w2), Dy(w2), Dx(uvp), Dy(uvp), vs, vt);
        bs += (hk2[1] - hk2[0]) * ws + (hk2[2] - hk2[0]) * vs;
        bt += (hk2[1] - hk2[0]) * wt + (hk2[2] - hk2[0]) * vt;
    }
    height_gradient = vector(hs + bs, ht + bt, 0);
    if (!isfinite(height_gradient[0] + height_gradient[1]))
        height_gradient = vector(0);
    vector grad = ruga_surface_gradient(dP_ds, dP_dt, hs + bs, ht + bt);
    bump_normal = ruga_bump_normal(normalize(N), grad);
    specular_normal = bump_normal;

    // Bump-to-roughness: what the filter removed (variance amp^2 (1 - gain^2) of a unit-variance noise) becomes
    // slope variance in the deformed tangent frame, from the Gabor spectrum (centre f along dir, spread g.a).
    vector T, B;
    ruga_tangent_frame(bump_normal, dP_ds, T, B);
    ruga_sym2 C = ruga_sym2_make(0, 0, 0);
    if (var_k[0] + var_k[1] + var_k[2] > 0.0) {
        vector pT, pB;  // the deformed tangent frame pulled back to the noise domain
        if (uv_space) {
            pT = ruga_pullback_st(dP_ds, dP_dt, T) * uv_scale;
            pB = ruga_pullback_st(dP_ds, dP_dt, B) * uv_scale;
        } else {
            pT = ruga_pullback(d.dPref_ds, d.dPref_dt, dP_ds, dP_dt, T);
            pB = ruga_pullback(d.dPref_ds, d.dPref_dt, dP_ds, dP_dt, B);
        }
        for (int k = 0; k < 3; k++) {
            if (var_k[k] > 0.0) {
                ruga_sym2 Ck = ruga_pattern_slope_cov(var_k[k], fk[k], ak[k], dir, pT, pB);
                C = ruga_sym2_make(C.a + Ck.a, C.b + Ck.b, C.c + Ck.c);
            }
        }
    }
    // the layer below's unresolved slopes (authored maps: ruga_wrinklemaps), in the same tangent frame
    if (isfinite(base_slope_covariance[0] + base_slope_covariance[1] + base_slope_covariance[2]))
        C = C + ruga_sym2_make(base_slope_covariance[0], base_slope_covariance[1], base_slope_covariance[2]);
    slope_covariance = vector(C.a, C.b, C.c);
    float au, av;
    ruga_b2r(base_roughness, C, T, B, roughness, anisotropy, au, av, aniso_direction);
}

#endif  // RUGA_SHADERS_WRINKLES_H
