// SPDX-License-Identifier: BSD-3-Clause
// Copyright Contributors to the Ruga Project.
//
// The body of ruga_wrinklemaps: authored wrinkle maps (height or tangent-space normal, UDIM) blended by the
// compression along each map's own direction. The deformation analysis is ruga_wrinkles' (strain.h, Eq. 1-5,
// from the derivatives or the host's per-vertex strain); the stretch along a map's rest direction is |F r|
// (ruga_directional_stretch), its compression eps = 1/|F r| - 1, and its weight the response of that
// (ruga_map_response): a forehead map authored for raised brows answers to vertical compression, a glabella map
// to horizontal compression, on the same skin, with no curves to wire. Rig curves can still drive the weights
// (weight_mode multiply or external, the MetaHuman workflow). The weighted maps' heights, slopes and, for
// bump-slopes maps, unresolved slope covariance add: height, bump normal and bump-to-roughness as the other
// layers output them, so the procedural folds (ruga_wrinkles, base_height) and the microstructure stack on top.
//
// ruga_wrinklemaps_shade() takes the shader's inputs in declaration order, then base_gradient_connected (the
// wrapper's isconnected(base_gradient)), then the outputs in declaration order, and writes every output;
// shaders/ruga_wrinklemaps.osl declares the parameters (one RUGA_WRINKLE_MAP_PARAMETERS block per map) and calls
// it, and tools/rugakit/emit/mtlx.py generates the MaterialX genosl wrapper from the compiled interface.

#ifndef RUGA_SHADERS_WRINKLEMAPS_H
#define RUGA_SHADERS_WRINKLEMAPS_H

#include "ruga/deform/response.h"
#include "ruga/deform/strain.h"
#include "ruga/shading/b2r.h"
#include "ruga/shading/bump.h"
#include "ruga/shading/maps.h"
#include "ruga/shaders/common.h"

#define RUGA_MAPS 4
#define RUGA_WEIGHT_STRAIN 0
#define RUGA_WEIGHT_MULTIPLY 1
#define RUGA_WEIGHT_EXTERNAL 2

// The angle (radians, from +s towards +t in UV space) map i answers along: its own parameter, or with
// direction "map" the angle its file f (st's tile of it, ruga_map_tile) records (tools/ruga wrinklemap: metadata
// ruga:compression_angle, in degrees), falling back to the parameter when the file has none.
float ruga_map_angle(string f, int from_map, float angle_deg)
{
    float a = angle_deg;
    if (from_map && f != "") {
        float recorded = 0.0;
        if (gettextureinfo(f, "ruga:compression_angle", recorded) && isfinite(recorded))
            a = recorded;
    }
    return radians(a);
}

void ruga_wrinklemaps_blend(
    point Pref, point st, string pref_space, string uv_source, string strain_source, vector strain_diag,
    vector strain_offdiag, string weight_mode,
    string map[RUGA_MAPS], string map_type[RUGA_MAPS], float map_scale[RUGA_MAPS], string map_direction[RUGA_MAPS],
    float map_angle[RUGA_MAPS], string map_mask[RUGA_MAPS], int map_mask_channel[RUGA_MAPS],
    float map_region[RUGA_MAPS], float map_onset[RUGA_MAPS],
    float map_full[RUGA_MAPS], string map_curve[RUGA_MAPS], float map_gamma[RUGA_MAPS],
    float map_external[RUGA_MAPS], float base_roughness, float base_height, vector base_gradient,
    int base_gradient_connected,
    output float height, output vector height_gradient, output vector displacement, output normal bump_normal,
    output float weights[RUGA_MAPS], output float roughness, output float anisotropy, output vector aniso_direction,
    output normal specular_normal, output vector slope_covariance, output float compression,
    output vector compression_dir, output float strain_binding, output float rest_binding, output float uv_binding)
{
    int mode = ruga_enum("ruga_wrinklemaps", "weight_mode", weight_mode, "strain", "multiply", "external", "", "");
    ruga_binding bind = ruga_shader_bind("ruga_wrinklemaps", Pref, st, pref_space, uv_source, 1,
                                         "no strain: the maps' strain weights are 0");
    rest_binding = bind.rest_source;
    uv_binding = bind.uv_source;
    point uvp = bind.uv;

    // The deformation analysis of ruga_wrinkles (strain.h): the host's per-vertex tensor when bound, else the
    // derivatives. Only the stretches and their directions are used.
    int vertex;
    ruga_deformation d = ruga_shader_strain("ruga_wrinklemaps", bind, uvp, strain_source, strain_diag,
                                            strain_offdiag, RUGA_MODEL_INTRINSIC, RUGA_MEASURE_CAUCHY_GREEN, vertex);
    strain_binding = vertex;
    compression = d.compression;
    compression_dir = d.compression_dir;
    // the rest Jacobian in object space (analysis space is object space times bind.scale): normal maps' slopes
    vector jr_s = d.dPref_ds / bind.scale, jr_t = d.dPref_dt / bind.scale;

    float h = 0.0, hs = 0.0, ht = 0.0;
    ruga_sym2 cov = ruga_sym2_make(0, 0, 0);
    for (int i = 0; i < RUGA_MAPS; i++) {
        int from_map = ruga_enum("ruga_wrinklemaps", "map_direction", map_direction[i], "angle", "map", "", "", "");
        // st's tile of the map, resolved at most once: for its recorded direction, or for the lookup below
        string f = "", wrap = "periodic";
        float ms = 0.0, mt = 0.0;
        int resolved = 0;
        if (from_map && map[i] != "") {
            f = ruga_map_tile(map[i], uvp, ms, mt, wrap);
            resolved = 1;
        }
        float lambda = ruga_directional_stretch(d, ruga_map_angle(f, from_map, map_angle[i]));
        // a stretch within 1e-5 of 1 is the derivatives' rounding, not strain: rest gives exactly the base
        float eps = lambda > 0.0 && abs(lambda - 1.0) > 1e-5 ? 1.0 / lambda - 1.0 : 0.0;
        int curve = ruga_enum("ruga_wrinklemaps", "map_curve", map_curve[i], "smooth", "linear", "", "", "");
        float w_strain = ruga_map_response(eps, map_onset[i], map_full[i], curve, map_gamma[i]);
        float ext = clamp(map_external[i], 0.0, 1.0);
        float w = mode == RUGA_WEIGHT_STRAIN ? w_strain : (mode == RUGA_WEIGHT_MULTIPLY ? w_strain * ext : ext);
        w *= clamp(map_region[i], 0.0, 1.0);
        if (w > 0.0)
            w *= ruga_mask_sample(map_mask[i], map_mask_channel[i], uvp);
        w = isfinite(w) ? clamp(w, 0.0, 1.0) : 0.0;
        weights[i] = w;
        if (w <= 0.0 || map[i] == "")
            continue;
        int kind = ruga_enum("ruga_wrinklemaps", "map_type", map_type[i], "height", "normal", "", "", "");
        float mh;
        vector mslope;
        ruga_sym2 mcov;
        if (!resolved)
            f = ruga_map_tile(map[i], uvp, ms, mt, wrap);
        if (!ruga_map_sample(f, ms, mt, wrap, kind, uvp, jr_s, jr_t, mh, mslope, mcov)) {
            warning("ruga_wrinklemaps: map \"%s\" cannot be read as a %s map (missing, unreadable, a UDIM tile "
                    "missing, or the wrong channel count); it adds nothing", map[i], map_type[i]);
            continue;
        }
        float k = w * map_scale[i];
        if (!isfinite(k))
            continue;
        if (kind == RUGA_MAP_HEIGHT)
            h += k * mh;
        hs += k * mslope[0];
        ht += k * mslope[1];
        cov = cov + mcov * (k * k);
    }
    height = base_height + h;

    height_gradient = ruga_layered_gradient(hs, ht, base_height, base_gradient, base_gradient_connected, Dx(uvp),
                                            Dy(uvp));
    hs = height_gradient[0];
    ht = height_gradient[1];

    // The deformed surface: displacement along its normal, the bump from the analytic gradient, the b2r.
    vector dP_ds, dP_dt;
    normal Nn = normalize(N);
    bump_normal = Nn;
    if (ruga_jacobian(P, uvp, dP_ds, dP_dt)) {
        vector nd = ruga_jacobian_normal(dP_ds, dP_dt);
        if (dot(nd, nd) > 0.0)
            Nn = normal(dot(nd, Nn) < 0.0 ? -nd : nd);
        bump_normal = ruga_bump_normal(normalize(N), ruga_surface_gradient(dP_ds, dP_dt, hs, ht));
    }
    displacement = height * Nn;
    specular_normal = bump_normal;
    vector T, B;
    ruga_tangent_frame(bump_normal, dP_ds, T, B);
    ruga_sym2 C = ruga_cov_st_to_frame(cov, ruga_pullback_st(dP_ds, dP_dt, T), ruga_pullback_st(dP_ds, dP_dt, B));
    if (!isfinite(C.a + C.b + C.c))
        C = ruga_sym2_make(0, 0, 0);
    slope_covariance = vector(C.a, C.b, C.c);
    float au, av;
    ruga_b2r(base_roughness, C, T, B, roughness, anisotropy, au, av, aniso_direction);
}

// The formal arguments of map N in declaration order, and the values passed for them.
#define RUGA_MAP_ARGS(N) \
    string map##N, string map##N##_type, float map##N##_scale, string map##N##_direction, float map##N##_angle, \
    string map##N##_mask, int map##N##_mask_channel, float map##N##_region, float map##N##_onset, float map##N##_full, string map##N##_curve, \
    float map##N##_gamma, float map##N##_external

// One array of the four maps' parameter F: T map_F[4] = { map1_F, map2_F, map3_F, map4_F }.
#define RUGA_MAP_ARRAY(T, F) T map_##F[RUGA_MAPS] = { map1_##F, map2_##F, map3_##F, map4_##F }

// The shader's body, in the contract of the other two (inputs in declaration order, base_gradient_connected,
// the outputs in declaration order): the maps' parameters gathered into arrays for ruga_wrinklemaps_blend.
void ruga_wrinklemaps_shade(
    point Pref, point st, string pref_space, string uv_source, string strain_source, vector strain_diag,
    vector strain_offdiag, string weight_mode, RUGA_MAP_ARGS(1), RUGA_MAP_ARGS(2), RUGA_MAP_ARGS(3),
    RUGA_MAP_ARGS(4), float base_roughness, float base_height, vector base_gradient, int base_gradient_connected,
    output float height, output vector height_gradient, output vector displacement, output normal bump_normal,
    output float weight1, output float weight2, output float weight3, output float weight4, output float roughness,
    output float anisotropy, output vector aniso_direction, output normal specular_normal,
    output vector slope_covariance, output float compression, output vector compression_dir,
    output float strain_binding, output float rest_binding, output float uv_binding)
{
    string maps[RUGA_MAPS] = { map1, map2, map3, map4 };
    RUGA_MAP_ARRAY(string, type);
    RUGA_MAP_ARRAY(float, scale);
    RUGA_MAP_ARRAY(string, direction);
    RUGA_MAP_ARRAY(float, angle);
    RUGA_MAP_ARRAY(string, mask);
    RUGA_MAP_ARRAY(int, mask_channel);
    RUGA_MAP_ARRAY(float, region);
    RUGA_MAP_ARRAY(float, onset);
    RUGA_MAP_ARRAY(float, full);
    RUGA_MAP_ARRAY(string, curve);
    RUGA_MAP_ARRAY(float, gamma);
    RUGA_MAP_ARRAY(float, external);
    float w[RUGA_MAPS];
    ruga_wrinklemaps_blend(Pref, st, pref_space, uv_source, strain_source, strain_diag, strain_offdiag, weight_mode,
                           maps, map_type, map_scale, map_direction, map_angle, map_mask, map_mask_channel,
                           map_region, map_onset, map_full, map_curve, map_gamma, map_external, base_roughness,
                           base_height, base_gradient, base_gradient_connected,
                           height, height_gradient, displacement, bump_normal, w, roughness, anisotropy,
                           aniso_direction, specular_normal, slope_covariance, compression, compression_dir,
                           strain_binding, rest_binding, uv_binding);
    weight1 = w[0];
    weight2 = w[1];
    weight3 = w[2];
    weight4 = w[3];
}

#endif  // RUGA_SHADERS_WRINKLEMAPS_H
