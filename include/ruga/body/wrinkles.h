// SPDX-License-Identifier: BSD-3-Clause
// Copyright Contributors to the Ruga Project.
//
// The body of ruga_wrinkles: deformation analysis of a mesh against its rest pose, and the dynamic wrinkles it
// drives. "Enhancing Mesh Deformation Realism for Synthesizing Wrinkles" (SIGGRAPH Asia 2024 Technical
// Communication): Section 1 (deformation analysis, Eq. 1-5), Section 2 (dynamic wrinkles on Pref, oriented by the
// compression direction, filtered by the pixel footprint: the phasor folds of noise/phasor.h or the Gabor sum of
// noise/folds.h), the fold response of response/film.h and response/curves.h, and the bump-to-roughness of the
// filtered-out folds (Hery, Kass & Ling 2014; shading/layer.h).
//
// ruga_wrinkles_shade() takes the shader's inputs and outputs in the structs below, whose fields carry the
// parameters' names (shaders/ruga_wrinkles.osl documents each), and writes every output. RUGA_WRINKLES_SHADE()
// calls it from the parameters in scope (host/parameters.h): shaders/ruga_wrinkles.osl and the MaterialX genosl
// wrapper of tools/rugakit/emit/mtlx.py expand it.

#ifndef RUGA_BODY_WRINKLES_H
#define RUGA_BODY_WRINKLES_H

#include "ruga/deform/strain.h"
#include "ruga/filter/footprint.h"
#include "ruga/host/parameters.h"
#include "ruga/host/setup.h"
#include "ruga/noise/folds.h"
#include "ruga/noise/gabor.h"
#include "ruga/noise/phasor.h"
#include "ruga/response/curves.h"
#include "ruga/response/film.h"
#include "ruga/response/regions.h"
#include "ruga/shading/layer.h"

// The deformation analysis (page Analysis; the strain source is ruga_strain_source_inputs).
struct ruga_wrinkles_analysis_inputs {
    string strain_model;
    string strain_measure;
    vector strain_curvature;
};

// How the folds answer to the strain: the response model, the artist curve's amplitude, frequency and shape, and
// the physical film (pages Wrinkles, Wrinkles.Physical, Wrinkles.Response).
struct ruga_wrinkles_response_inputs {
    string response_model;
    float rho;
    float omega;
    float film_thickness;
    float stiffness_ratio;
    int finite_strain;
    float compression_threshold;
    float full_compression;
    float response_gamma;
    float stretch_smoothing;
};

// A painted region's parameters, P the prefix that names them (region, region2): its mask and its material
// (page Wrinkles.Physical; shaders/ruga_wrinkles.osl declares them with RUGA_REGION_PARAMETERS).
#define RUGA_REGION_FIELDS(P) \
    float P; \
    float P##_film_thickness; \
    float P##_stiffness_ratio; \
    float P##_bandwidth; \
    float P##_crest_length;

#define RUGA_REGION_IN(S, P) \
    RUGA_IN(S, P) RUGA_IN(S, P##_film_thickness) RUGA_IN(S, P##_stiffness_ratio) RUGA_IN(S, P##_bandwidth) \
    RUGA_IN(S, P##_crest_length)

// The two painted regions blended with the material above (response/regions.h).
struct ruga_wrinkles_region_inputs {
    RUGA_REGION_FIELDS(region)
    RUGA_REGION_FIELDS(region2)
};

// The folds' morphology (page Wrinkles.Folds).
struct ruga_wrinkles_fold_inputs {
    string fold_noise;
    float crest_length;
    float crease;
    float crease_onset;
    float fold_localisation;
    float localisation_onset;
};

// The fold kernels, their filtering and their animation (pages Wrinkles.Noise, .Filtering, .Animation; the noise
// space is ruga_noise_space_inputs).
struct ruga_wrinkles_noise_inputs {
    float bandwidth;
    int impulses;
    int seed;
    float filter_width;
    float micro_movement;
    float micro_speed;
    float frame_time;
};

struct ruga_wrinkles_inputs {
    ruga_geometry_inputs geometry;
    ruga_strain_source_inputs strain;
    ruga_wrinkles_analysis_inputs analysis;
    ruga_wrinkles_response_inputs response;
    ruga_wrinkles_region_inputs regions;
    ruga_wrinkles_fold_inputs folds;
    ruga_wrinkles_noise_inputs noise;
    ruga_noise_space_inputs space;
    ruga_layer_inputs layer;
    vector base_slope_covariance;  // the layer below's unresolved slopes (page Layering)
};

// The deformation analysis' outputs: the paper's tension map, the principal strains and their directions.
struct ruga_wrinkles_strain_outputs {
    color tension;
    float stretch;
    float compression;
    vector stretch_dir;
    vector compression_dir;
    float area_ratio;
    float strain_binding;
};

struct ruga_wrinkles_outputs {
    ruga_layer_outputs layer;
    vector displacement;
    float wrinkle_amount;
    vector slope_covariance;
    ruga_wrinkles_strain_outputs strain;
    ruga_binding_outputs binding;
};

void ruga_wrinkles_shade(ruga_wrinkles_inputs in, output ruga_wrinkles_outputs out)
{
    int model = ruga_enum("ruga_wrinkles", "strain_model", in.analysis.strain_model, "intrinsic", "paper", "", "",
                          "");
    int measure = ruga_enum("ruga_wrinkles", "strain_measure", in.analysis.strain_measure, "cauchy_green",
                            "euler_almansi", "", "", "");
    int response = ruga_enum("ruga_wrinkles", "response_model", in.response.response_model, "physical", "artist", "",
                             "", "");
    int uv_space = ruga_noise_space("ruga_wrinkles", in.space.noise_space);
    int phasor = int(ruga_enum("ruga_wrinkles", "fold_noise", in.folds.fold_noise, "phasor", "gabor", "", "", "") ==
                     RUGA_FOLD_NOISE_PHASOR);
    float uv_scale = in.space.uv_scale;

    // Binding: the rest pose and the UV map as the host delivers them, P and rest in object space (binding.h)
    ruga_binding bind = ruga_shader_bind("ruga_wrinkles", in.geometry, 1, "no strain, no wrinkles");
    out.binding.rest_binding = bind.rest_source;
    out.binding.uv_binding = bind.uv_source;
    point uvp = bind.uv;

    // Section 1: deformation analysis (Eq. 1-5), in analysis space; the strain from the host's per-vertex
    // tensor when it supplies one (binding.h, strain_source), else from the derivatives
    int vertex;
    ruga_deformation d = ruga_shader_strain("ruga_wrinkles", bind, uvp, in.strain, model, measure, vertex);
    out.strain.strain_binding = vertex;
    out.strain.stretch = d.stretch;
    out.strain.compression = d.compression;
    out.strain.tension = color(out.strain.stretch, out.strain.compression, 0);
    out.strain.stretch_dir = d.stretch_dir;
    out.strain.compression_dir = d.compression_dir;
    out.strain.area_ratio = d.area_ratio;

    // Section 2: dynamic wrinkles. Amplitude and frequency from the strain response (artist curve, or the
    // film-on-foundation mechanics: film.h), fold fields (phasor.h, or folds.h's Gabor sum) faded by the
    // footprint filter; a region mask or two blend up to three physical materials (regions.h).
    point q = ruga_noise_domain(bind, uv_space, uv_scale);
    vector dir = uv_space != 0 ? d.compression_st : d.compression_dir;
    if (uv_space != 0) {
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
    if (vertex != 0 && uv_space == 0) {
        vector t = cross(d.n_rest, dir);
        float tl = length(t);
        kappa = dot(in.analysis.strain_curvature, dir) / bind.scale;
        if (tl > 0.0 && isfinite(kappa))
            crest_dir = t / tl;
        else
            kappa = 0.0;
    }
    ruga_wrinkles_response_inputs rs = in.response;
    ruga_wrinkles_region_inputs rg = in.regions;
    ruga_wrinkles_fold_inputs fo = in.folds;
    ruga_wrinkles_noise_inputs nz = in.noise;
    float w0, w1, w2;
    ruga_region_weights(int(response == RUGA_RESPONSE_PHYSICAL), rg.region, rg.region2, w0, w1, w2);
    float h = 0.0;
    vector grad_q = vector(0);  // gradient of the wrinkle height in the noise domain
    float fk[3], ak[3], var_k[3], hk2[3];
    hk2[0] = 0.0; hk2[1] = 0.0; hk2[2] = 0.0;
    out.wrinkle_amount = 0.0;
    for (int k = 0; k < 3; k++) {
        float wk = k == 0 ? w0 : (k == 1 ? w1 : w2);
        fk[k] = 1.0; ak[k] = 1.0; var_k[k] = 0.0;
        if (wk <= 0.0)
            continue;
        float f, f_grid, amp, resp, s, beta = 0.0;
        if (response == RUGA_RESPONSE_PHYSICAL) {
            float eps_cr, hf, rf;
            ruga_region_material(k, rs.film_thickness, rs.stiffness_ratio, rg.region_film_thickness,
                                 rg.region_stiffness_ratio, rg.region2_film_thickness, rg.region2_stiffness_ratio, hf,
                                 rf);
            float crease_r;
            ruga_physical_response(hf, rf, d.compression, d.stretch, rs.full_compression, rs.stretch_smoothing,
                                   rs.finite_strain, phasor != 0 ? RUGA_FOLD_FIELD_PROFILE : RUGA_FOLD_FIELD_GAUSSIAN,
                                   fo.crease, fo.crease_onset, f, f_grid, amp, resp, eps_cr, crease_r);
            // the phasor profile's crease ratio from the mechanics (film.h); the Gabor profile's sharpness
            // grows from the critical strain to Full Compression
            s = phasor != 0 ? crease_r : ruga_fold_sharpness(d.compression, eps_cr / (1.0 - eps_cr), rs.full_compression,
                                                        fo.crease);
            beta = ruga_fold_localisation(max(d.compression, 0.0) / (1.0 + max(d.compression, 0.0)),
                                          fo.localisation_onset, fo.fold_localisation);
            amp *= ruga_fold_localised_gain(beta);
        } else {
            f = clamp(rs.omega, 1e-3, 1e5);
            f_grid = f;
            resp = ruga_wrinkle_response(d.compression, d.stretch, rs.compression_threshold, rs.full_compression,
                                         rs.response_gamma, rs.stretch_smoothing);
            amp = clamp(rs.rho, 0.0, 1.0) * resp;
            s = ruga_fold_sharpness(d.compression, rs.compression_threshold, rs.full_compression, fo.crease);
        }
        float gain, removed = 0.0, f_removed = f;
        vector gq;
        ruga_gabor_params g;
        // the fold kernel per material: each region has its own bandwidth and crest length (artist mode: k = 0)
        float bw = ruga_region_value(k, nz.bandwidth, rg.region_bandwidth, rg.region2_bandwidth);
        float crest = ruga_region_value(k, fo.crest_length, rg.region_crest_length, rg.region2_crest_length);
        float hk;
        if (phasor != 0) {
            hk = ruga_fold_field_phasor(amp, f, f_grid, s, beta, bw, float(nz.impulses), nz.seed, crest,
                                        uv_space != 0 ? 2 : 3, q, dir, kappa, crest_dir, Dx(q), Dy(q), nz.filter_width,
                                        nz.micro_movement, nz.frame_time * nz.micro_speed, gq, gain, removed,
                                        f_removed, g);
        } else {
            hk = ruga_fold_field_gabor(amp, f, f_grid, s, beta, bw, float(nz.impulses), nz.seed, crest,
                                       uv_space != 0 ? 2 : 3, q, dir, kappa, crest_dir, Dx(q), Dy(q), nz.filter_width,
                                       nz.micro_movement, nz.frame_time * nz.micro_speed, gq, gain, g);
            removed = max(1.0 - gain * gain, 0.0);
        }
        h += wk * hk;
        hk2[k] = hk;
        grad_q += wk * gq;
        out.wrinkle_amount += wk * (amp > 0.0 ? min(resp, 1.0) : 0.0) * gain;  // 0 with rho = 0
        fk[k] = f_removed;  // the slopes the filter removed are at f (Gabor), at the harmonics' mean (phasor)
        ak[k] = g.a;
        var_k[k] = wk * wk * amp * amp * removed;  // what the filter removed
    }
    out.layer.height = in.layer.base_height + h;

    // The bump from the analytic gradient: parameter-space derivatives of the wrinkle height through the rest
    // Jacobian (or st directly), plus the layer below's (its base_gradient when connected, else Dx/Dy of
    // base_height) and the masks' own slope, onto the deformed surface (layer.h).
    float hs = uv_space != 0 ? grad_q[0] * uv_scale : dot(grad_q, d.dPref_ds);
    float ht = uv_space != 0 ? grad_q[1] * uv_scale : dot(grad_q, d.dPref_dt);
    float bs, bt;
    ruga_layer_below_gradient(in.layer, uvp, bs, bt);
#ifdef RUGA_GLSL  // the weights' screen derivatives by the chain rule from the masks' (regions.h)
    float w1x, w2x, w1y, w2y;
    int physical = int(response == RUGA_RESPONSE_PHYSICAL);
    ruga_region_weight_steps(physical, rg.region, rg.region2, Dx(rg.region), Dx(rg.region2), w1x, w2x);
    ruga_region_weight_steps(physical, rg.region, rg.region2, Dy(rg.region), Dy(rg.region2), w1y, w2y);
#endif
    if (w0 < 1.0) {  // the masks' own slope: d/d(s,t) of w0 h0 + w1 h1 + w2 h2 adds (h1 - h0) dw1 + (h2 - h0) dw2
        float ws, wt, vs, vt;
#ifdef RUGA_GLSL
        ruga_st_derivatives(w1x, w1y, Dx(uvp), Dy(uvp), ws, wt);
        ruga_st_derivatives(w2x, w2y, Dx(uvp), Dy(uvp), vs, vt);
#else
        ruga_st_derivatives(Dx(w1), Dy(w1), Dx(uvp), Dy(uvp), ws, wt);
        ruga_st_derivatives(Dx(w2), Dy(w2), Dx(uvp), Dy(uvp), vs, vt);
#endif
        bs += (hk2[1] - hk2[0]) * ws + (hk2[2] - hk2[0]) * vs;
        bt += (hk2[1] - hk2[0]) * wt + (hk2[2] - hk2[0]) * vt;
    }
    ruga_layer_frame fr = ruga_layer_bump(uvp, hs, ht, bs, bt, out.layer);
    out.displacement = ruga_layer_displacement(fr, out.layer.height);

    // Bump-to-roughness: what the filter removed (variance amp^2 (1 - gain^2) of a unit-variance noise) becomes
    // slope variance in the deformed tangent frame, from the Gabor spectrum (centre f along dir, spread g.a).
    ruga_sym2 C = ruga_sym2_make(0, 0, 0);
    if (var_k[0] + var_k[1] + var_k[2] > 0.0) {
        vector pT, pB;  // the deformed tangent frame pulled back to the noise domain
        ruga_layer_pullback(fr, uv_space, uv_scale, d.dPref_ds, d.dPref_dt, pT, pB);
        for (int k = 0; k < 3; k++)
            if (var_k[k] > 0.0)
                C = ruga_sym2_add(C, ruga_pattern_slope_cov(var_k[k], fk[k], ak[k], dir, pT, pB));
    }
    // the layer below's unresolved slopes (authored maps: ruga_wrinklemaps), in the same tangent frame
    vector bc = in.base_slope_covariance;
    if (isfinite(bc[0] + bc[1] + bc[2]))
        C = ruga_sym2_add(C, ruga_sym2_make(bc[0], bc[1], bc[2]));
    out.slope_covariance = vector(C.a, C.b, C.c);
    ruga_layer_roughness(in.layer.base_roughness, C, fr, out.layer);
}

// ruga_wrinkles_shade() from the parameters in scope, by name, and the int base_gradient_connected
// (host/parameters.h).
#define RUGA_WRINKLES_SHADE() \
    { \
        ruga_wrinkles_inputs ruga_in; \
        RUGA_GEOMETRY_IN(ruga_in.geometry) \
        RUGA_STRAIN_SOURCE_IN(ruga_in.strain) \
        RUGA_IN(ruga_in.analysis, strain_model) RUGA_IN(ruga_in.analysis, strain_measure) \
        RUGA_IN(ruga_in.analysis, strain_curvature) \
        RUGA_IN(ruga_in.response, response_model) RUGA_IN(ruga_in.response, rho) RUGA_IN(ruga_in.response, omega) \
        RUGA_IN(ruga_in.response, film_thickness) RUGA_IN(ruga_in.response, stiffness_ratio) \
        RUGA_IN(ruga_in.response, finite_strain) RUGA_IN(ruga_in.response, compression_threshold) \
        RUGA_IN(ruga_in.response, full_compression) RUGA_IN(ruga_in.response, response_gamma) \
        RUGA_IN(ruga_in.response, stretch_smoothing) \
        RUGA_REGION_IN(ruga_in.regions, region) \
        RUGA_REGION_IN(ruga_in.regions, region2) \
        RUGA_IN(ruga_in.folds, fold_noise) RUGA_IN(ruga_in.folds, crest_length) RUGA_IN(ruga_in.folds, crease) \
        RUGA_IN(ruga_in.folds, crease_onset) RUGA_IN(ruga_in.folds, fold_localisation) \
        RUGA_IN(ruga_in.folds, localisation_onset) \
        RUGA_IN(ruga_in.noise, bandwidth) RUGA_IN(ruga_in.noise, impulses) RUGA_IN(ruga_in.noise, seed) \
        RUGA_IN(ruga_in.noise, filter_width) RUGA_IN(ruga_in.noise, micro_movement) \
        RUGA_IN(ruga_in.noise, micro_speed) RUGA_IN(ruga_in.noise, frame_time) \
        RUGA_NOISE_SPACE_IN(ruga_in.space) \
        RUGA_LAYER_IN(ruga_in.layer) \
        RUGA_IN(ruga_in, base_slope_covariance) \
        ruga_wrinkles_outputs ruga_out; \
        ruga_wrinkles_shade(ruga_in, ruga_out); \
        RUGA_LAYER_OUT(ruga_out.layer) \
        RUGA_OUT(ruga_out, displacement) RUGA_OUT(ruga_out, wrinkle_amount) RUGA_OUT(ruga_out, slope_covariance) \
        RUGA_OUT(ruga_out.strain, tension) RUGA_OUT(ruga_out.strain, stretch) \
        RUGA_OUT(ruga_out.strain, compression) RUGA_OUT(ruga_out.strain, stretch_dir) \
        RUGA_OUT(ruga_out.strain, compression_dir) RUGA_OUT(ruga_out.strain, area_ratio) \
        RUGA_OUT(ruga_out.strain, strain_binding) \
        RUGA_BINDING_OUT(ruga_out.binding) \
    }

#endif  // RUGA_BODY_WRINKLES_H
