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
// ruga_wrinklemaps_shade() takes the shader's inputs and outputs in the structs below, whose fields carry the
// parameters' names (shaders/ruga_wrinklemaps.osl documents each; one RUGA_WRINKLE_MAP_PARAMETERS block per map),
// the four maps' parameters gathered into one array per parameter, and writes every output.
// RUGA_WRINKLEMAPS_SHADE() calls it from the parameters in scope (host/parameters.h).

#ifndef RUGA_BODY_WRINKLEMAPS_H
#define RUGA_BODY_WRINKLEMAPS_H

#include "ruga/deform/strain.h"
#include "ruga/host/parameters.h"
#include "ruga/host/setup.h"
#include "ruga/response/curves.h"
#include "ruga/shading/layer.h"
#include "ruga/shading/maps.h"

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

// The four maps' parameters, one array per parameter: map_F[I] is the parameter mapN_F of map N = I + 1 (pages
// Map 1-4).
struct ruga_wrinklemaps_map_inputs {
    string map[RUGA_MAPS];
    string map_type[RUGA_MAPS];
    float map_scale[RUGA_MAPS];
    string map_direction[RUGA_MAPS];
    float map_angle[RUGA_MAPS];
    string map_mask[RUGA_MAPS];
    int map_mask_channel[RUGA_MAPS];
    float map_region[RUGA_MAPS];
    float map_onset[RUGA_MAPS];
    float map_full[RUGA_MAPS];
    string map_curve[RUGA_MAPS];
    float map_gamma[RUGA_MAPS];
    float map_external[RUGA_MAPS];
};

// Map N's parameters into the arrays' entry I = N - 1: map_F[I] from mapN_F, field and parameter from the one
// token F (RUGA_WRINKLE_MAP_PARAMETERS in shaders/ruga_wrinklemaps.osl declares them).
#define RUGA_MAP_FIELD_IN(S, N, I, F) S.map_##F[I] = map##N##_##F;
#define RUGA_MAP_IN(S, N, I) \
    S.map[I] = map##N; \
    RUGA_MAP_FIELD_IN(S, N, I, type) RUGA_MAP_FIELD_IN(S, N, I, scale) RUGA_MAP_FIELD_IN(S, N, I, direction) \
    RUGA_MAP_FIELD_IN(S, N, I, angle) RUGA_MAP_FIELD_IN(S, N, I, mask) RUGA_MAP_FIELD_IN(S, N, I, mask_channel) \
    RUGA_MAP_FIELD_IN(S, N, I, region) RUGA_MAP_FIELD_IN(S, N, I, onset) RUGA_MAP_FIELD_IN(S, N, I, full) \
    RUGA_MAP_FIELD_IN(S, N, I, curve) RUGA_MAP_FIELD_IN(S, N, I, gamma) RUGA_MAP_FIELD_IN(S, N, I, external)

// Map N's weight, entry I = N - 1 of the weights, into the output weightN.
#define RUGA_MAP_OUT(S, N, I) weight##N = S.weight[I];

struct ruga_wrinklemaps_inputs {
    ruga_geometry_inputs geometry;
    ruga_strain_source_inputs strain;
    string weight_mode;  // page Weights
    ruga_wrinklemaps_map_inputs maps;
    ruga_layer_inputs layer;
};

struct ruga_wrinklemaps_outputs {
    ruga_layer_outputs layer;
    vector displacement;
    float weight[RUGA_MAPS];  // the outputs weight1-4
    vector slope_covariance;
    float compression;
    vector compression_dir;
    float strain_binding;
    ruga_binding_outputs binding;
};

void ruga_wrinklemaps_shade(ruga_wrinklemaps_inputs in, output ruga_wrinklemaps_outputs out)
{
    ruga_wrinklemaps_map_inputs mp = in.maps;
    int mode = ruga_enum("ruga_wrinklemaps", "weight_mode", in.weight_mode, "strain", "multiply", "external", "", "");
    ruga_binding bind = ruga_shader_bind("ruga_wrinklemaps", in.geometry, 1,
                                         "no strain: the maps' strain weights are 0");
    out.binding.rest_binding = bind.rest_source;
    out.binding.uv_binding = bind.uv_source;
    point uvp = bind.uv;

    // The deformation analysis of ruga_wrinkles (strain.h): the host's per-vertex tensor when bound, else the
    // derivatives. Only the stretches and their directions are used.
    int vertex;
    ruga_deformation d = ruga_shader_strain("ruga_wrinklemaps", bind, uvp, in.strain, RUGA_MODEL_INTRINSIC,
                                            RUGA_MEASURE_CAUCHY_GREEN, vertex);
    out.strain_binding = vertex;
    out.compression = d.compression;
    out.compression_dir = d.compression_dir;
    // the rest Jacobian in object space (analysis space is object space times bind.scale): normal maps' slopes
    vector jr_s = d.dPref_ds / bind.scale, jr_t = d.dPref_dt / bind.scale;

    float h = 0.0, hs = 0.0, ht = 0.0;
    ruga_sym2 cov = ruga_sym2_make(0, 0, 0);
    for (int i = 0; i < RUGA_MAPS; i++) {
        int from_map = ruga_enum("ruga_wrinklemaps", "map_direction", mp.map_direction[i], "angle", "map", "", "", "");
        // st's tile of the map, resolved at most once: for its recorded direction, or for the lookup below
        string f = "", wrap = "periodic";
        float ms = 0.0, mt = 0.0;
        int resolved = 0;
        if (from_map && mp.map[i] != "") {
            f = ruga_map_tile(mp.map[i], uvp, ms, mt, wrap);
            resolved = 1;
        }
        float lambda = ruga_directional_stretch(d, ruga_map_angle(f, from_map, mp.map_angle[i]));
        // a stretch within 1e-5 of 1 is the derivatives' rounding, not strain: rest gives exactly the base
        float eps = lambda > 0.0 && abs(lambda - 1.0) > 1e-5 ? 1.0 / lambda - 1.0 : 0.0;
        int curve = ruga_enum("ruga_wrinklemaps", "map_curve", mp.map_curve[i], "smooth", "linear", "", "", "");
        float w_strain = ruga_map_response(eps, mp.map_onset[i], mp.map_full[i], curve, mp.map_gamma[i]);
        float ext = clamp(mp.map_external[i], 0.0, 1.0);
        float w = mode == RUGA_WEIGHT_STRAIN ? w_strain : (mode == RUGA_WEIGHT_MULTIPLY ? w_strain * ext : ext);
        w *= clamp(mp.map_region[i], 0.0, 1.0);
        if (w > 0.0)
            w *= ruga_mask_sample(mp.map_mask[i], mp.map_mask_channel[i], uvp);
        w = isfinite(w) ? clamp(w, 0.0, 1.0) : 0.0;
        out.weight[i] = w;
        if (w <= 0.0 || mp.map[i] == "")
            continue;
        int kind = ruga_enum("ruga_wrinklemaps", "map_type", mp.map_type[i], "height", "normal", "", "", "");
        float mh;
        vector mslope;
        ruga_sym2 mcov;
        if (!resolved)
            f = ruga_map_tile(mp.map[i], uvp, ms, mt, wrap);
        if (!ruga_map_sample(f, ms, mt, wrap, kind, uvp, jr_s, jr_t, mh, mslope, mcov)) {
            warning("ruga_wrinklemaps: map \"%s\" cannot be read as a %s map (missing, unreadable, a UDIM tile "
                    "missing, or the wrong channel count); it adds nothing", mp.map[i], mp.map_type[i]);
            continue;
        }
        float k = w * mp.map_scale[i];
        if (!isfinite(k))
            continue;
        if (kind == RUGA_MAP_HEIGHT)
            h += k * mh;
        hs += k * mslope[0];
        ht += k * mslope[1];
        cov = cov + mcov * (k * k);
    }
    out.layer.height = in.layer.base_height + h;

    // The deformed surface: the bump from the analytic gradient with the layer below's, the displacement along
    // its normal, the maps' unresolved slopes in its frame and the b2r (layer.h).
    float bs, bt;
    ruga_layer_below_gradient(in.layer, uvp, bs, bt);
    ruga_layer_frame fr = ruga_layer_bump(uvp, hs, ht, bs, bt, out.layer);
    out.displacement = ruga_layer_displacement(fr, out.layer.height);
    ruga_sym2 C = ruga_layer_cov_st(fr, cov);
    if (!isfinite(C.a + C.b + C.c))
        C = ruga_sym2_make(0, 0, 0);
    out.slope_covariance = vector(C.a, C.b, C.c);
    ruga_layer_roughness(in.layer.base_roughness, C, fr, out.layer);
}

// ruga_wrinklemaps_shade() from the parameters in scope, by name, and the int base_gradient_connected
// (host/parameters.h).
#define RUGA_WRINKLEMAPS_SHADE() \
    { \
        ruga_wrinklemaps_inputs ruga_in; \
        RUGA_GEOMETRY_IN(ruga_in.geometry) \
        RUGA_STRAIN_SOURCE_IN(ruga_in.strain) \
        RUGA_IN(ruga_in, weight_mode) \
        RUGA_MAP_IN(ruga_in.maps, 1, 0) \
        RUGA_MAP_IN(ruga_in.maps, 2, 1) \
        RUGA_MAP_IN(ruga_in.maps, 3, 2) \
        RUGA_MAP_IN(ruga_in.maps, 4, 3) \
        RUGA_LAYER_IN(ruga_in.layer) \
        ruga_wrinklemaps_outputs ruga_out; \
        ruga_wrinklemaps_shade(ruga_in, ruga_out); \
        RUGA_LAYER_OUT(ruga_out.layer) \
        RUGA_OUT(ruga_out, displacement) \
        RUGA_MAP_OUT(ruga_out, 1, 0) RUGA_MAP_OUT(ruga_out, 2, 1) RUGA_MAP_OUT(ruga_out, 3, 2) \
        RUGA_MAP_OUT(ruga_out, 4, 3) \
        RUGA_OUT(ruga_out, slope_covariance) RUGA_OUT(ruga_out, compression) RUGA_OUT(ruga_out, compression_dir) \
        RUGA_OUT(ruga_out, strain_binding) \
        RUGA_BINDING_OUT(ruga_out.binding) \
    }

#endif  // RUGA_BODY_WRINKLEMAPS_H
