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
// RUGA_WRINKLEMAPS_SHADE() calls it from the parameters in scope (host/parameters.h). In GLSL, which has no file
// names, each map arrives as the host's textures (RUGA_MAP_TEXTURE_PARAMS: one tile, no UDIM) with what OSL asks
// the texture system about its file as inputs (RUGA_MAP_HOST_IN; HOST_INPUTS in tools/rugakit/contract/realtime.py).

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

#ifndef RUGA_GLSL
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
#endif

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
#ifdef RUGA_GLSL  // what OSL asks the texture system, from the host (the GLSL-only inputs of emit/glsl.py)
    int map_channels[RUGA_MAPS];  // mapN_channels: the bound map's channel count, 0 for none
    int map_angle_recorded[RUGA_MAPS];  // mapN_angle_recorded: 1 where the map's file records its direction
    float map_recorded_angle[RUGA_MAPS];  // mapN_recorded_angle: that direction, in degrees
    int map_mask_bound[RUGA_MAPS];  // mapN_mask_bound: 1 where a mask texture is bound
#endif
};

// Map N's parameters into the arrays' entry I = N - 1: map_F[I] from mapN_F, field and parameter from the one
// token F (RUGA_WRINKLE_MAP_PARAMETERS in shaders/ruga_wrinklemaps.osl declares them).
#define RUGA_MAP_FIELD_IN(S, N, I, F) S.map_##F[I] = map##N##_##F;
#define RUGA_MAP_IN(S, N, I) \
    S.map[I] = map##N; \
    RUGA_MAP_FIELD_IN(S, N, I, type) RUGA_MAP_FIELD_IN(S, N, I, scale) RUGA_MAP_FIELD_IN(S, N, I, direction) \
    RUGA_MAP_FIELD_IN(S, N, I, angle) RUGA_MAP_FIELD_IN(S, N, I, mask) RUGA_MAP_FIELD_IN(S, N, I, mask_channel) \
    RUGA_MAP_FIELD_IN(S, N, I, region) RUGA_MAP_FIELD_IN(S, N, I, onset) RUGA_MAP_FIELD_IN(S, N, I, full) \
    RUGA_MAP_FIELD_IN(S, N, I, curve) RUGA_MAP_FIELD_IN(S, N, I, gamma) RUGA_MAP_FIELD_IN(S, N, I, external) \
    RUGA_MAP_HOST_IN(S, N, I)
#ifdef RUGA_GLSL
#define RUGA_MAP_HOST_IN(S, N, I) \
    RUGA_MAP_FIELD_IN(S, N, I, channels) RUGA_MAP_FIELD_IN(S, N, I, angle_recorded) \
    RUGA_MAP_FIELD_IN(S, N, I, recorded_angle) RUGA_MAP_FIELD_IN(S, N, I, mask_bound)
// Map N's textures (GLSL samplers, the host's inputs mapN_image, mapN_image2, mapN_mask_image) as trailing
// arguments, their declarations among a function's parameters, and one map's (RUGA_MAP_SAMPLER_PARAMS: image,
// image2, mask_image); nothing in OSL, which looks maps up by name.
#define RUGA_MAP_TEXTURES(N) , map##N##_image, map##N##_image2, map##N##_mask_image
#define RUGA_MAP_TEXTURE_PARAMS(N) , sampler2D map##N##_image, sampler2D map##N##_image2, sampler2D map##N##_mask_image
#define RUGA_MAP_SAMPLER_PARAMS , sampler2D image, sampler2D image2, sampler2D mask_image
#else
#define RUGA_MAP_HOST_IN(S, N, I)
#define RUGA_MAP_TEXTURES(N)
#define RUGA_MAP_TEXTURE_PARAMS(N)
#define RUGA_MAP_SAMPLER_PARAMS
#endif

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

// Map i's weight before its mask: the response to the compression eps = 1/|F r| - 1 along the rest direction r
// of `angle` (radians), gated or replaced by its external weight (weight_mode), times its region.
float ruga_map_strain_weight(ruga_wrinklemaps_map_inputs mp, int i, int mode, ruga_deformation d, float angle)
{
    float lambda = ruga_directional_stretch(d, angle);
    // a stretch within 1e-5 of 1 is the derivatives' rounding, not strain: rest gives exactly the base
    float eps = lambda > 0.0 && abs(lambda - 1.0) > 1e-5 ? 1.0 / lambda - 1.0 : 0.0;
    int curve = ruga_enum("ruga_wrinklemaps", "map_curve", mp.map_curve[i], "smooth", "linear", "", "", "");
    float w_strain = ruga_map_response(eps, mp.map_onset[i], mp.map_full[i], curve, mp.map_gamma[i]);
    float ext = clamp(mp.map_external[i], 0.0, 1.0);
    float w = mode == RUGA_WEIGHT_STRAIN ? w_strain : (mode == RUGA_WEIGHT_MULTIPLY ? w_strain * ext : ext);
    return w * clamp(mp.map_region[i], 0.0, 1.0);
}

// Map i at the shading point: its weight (the output weightN) and, where it is positive and a map is given, its
// height, slope and unresolved slope covariance added to (h, hs, ht, cov), scaled by weight times Map Scale (the
// covariance by its square). The file's facts (its tile, channels, recorded direction) come from the texture
// system in OSL, from the host's inputs in GLSL (RUGA_MAP_SAMPLER_PARAMS: the map's textures).
void ruga_wrinklemaps_map(ruga_wrinklemaps_map_inputs mp, int i, int mode, ruga_deformation d, point uvp,
                          vector jr_s, vector jr_t, output float weight, output float h, output float hs,
                          output float ht, output ruga_sym2 cov RUGA_MAP_SAMPLER_PARAMS)
{
    int from_map = ruga_enum("ruga_wrinklemaps", "map_direction", mp.map_direction[i], "angle", "map", "", "", "");
#ifdef RUGA_GLSL
    int given = int(mp.map_channels[i] > 0);
    float angle = radians(from_map != 0 && given != 0 && mp.map_angle_recorded[i] != 0 ? mp.map_recorded_angle[i]
                                                                                        : mp.map_angle[i]);
#else
    // st's tile of the map, resolved at most once: for its recorded direction, or for the lookup below
    int given = mp.map[i] != "";
    string f = "", wrap = "periodic";
    float ms = 0.0, mt = 0.0;
    int resolved = 0;
    if (from_map && given) {
        f = ruga_map_tile(mp.map[i], uvp, ms, mt, wrap);
        resolved = 1;
    }
    float angle = ruga_map_angle(f, from_map, mp.map_angle[i]);
#endif
    float w = ruga_map_strain_weight(mp, i, mode, d, angle);
    if (w > 0.0)
#ifdef RUGA_GLSL
        w *= ruga_mask_sample(mask_image, mp.map_mask_bound[i], mp.map_mask_channel[i], uvp);
#else
        w *= ruga_mask_sample(mp.map_mask[i], mp.map_mask_channel[i], uvp);
#endif
    w = isfinite(w) ? clamp(w, 0.0, 1.0) : 0.0;
    weight = w;
    if (w <= 0.0 || given == 0)
        return;
    int kind = ruga_enum("ruga_wrinklemaps", "map_type", mp.map_type[i], "height", "normal", "", "", "");
    float mh = 0.0;
    vector mslope = vector(0);
    ruga_sym2 mcov = ruga_sym2_make(0, 0, 0);
#ifdef RUGA_GLSL
    int ok = ruga_map_sample(image, image2, mp.map_channels[i], kind, uvp, jr_s, jr_t, mh, mslope, mcov);
#else
    if (!resolved)
        f = ruga_map_tile(mp.map[i], uvp, ms, mt, wrap);
    int ok = ruga_map_sample(f, ms, mt, wrap, kind, uvp, jr_s, jr_t, mh, mslope, mcov);
#endif
    if (ok == 0) {
        warning("ruga_wrinklemaps: map \"%s\" cannot be read as a %s map (missing, unreadable, a UDIM tile "
                "missing, or the wrong channel count); it adds nothing", mp.map[i], mp.map_type[i]);
        return;
    }
    float k = w * mp.map_scale[i];
    if (!isfinite(k))
        return;
    if (kind == RUGA_MAP_HEIGHT)
        h += k * mh;
    hs += k * mslope[0];
    ht += k * mslope[1];
    cov = ruga_sym2_add(cov, ruga_sym2_scale(mcov, k * k));
}

// The four maps through ruga_wrinklemaps_map, each weight into out.weight (in ruga_wrinklemaps_shade). GLSL
// passes each map its own textures, so it calls it once per map; OSL loops over them, as unrolled calls would let
// its optimizer fold each map's constant angle, rounded otherwise than the loop's.
#ifdef RUGA_GLSL
#define RUGA_MAP_STEP(N, I) \
    { \
        float w = 0.0; \
        ruga_wrinklemaps_map(mp, I, mode, d, uvp, jr_s, jr_t, w, h, hs, ht, cov RUGA_MAP_TEXTURES(N)); \
        out.weight[I] = w; \
    }
#define RUGA_MAP_STEPS() RUGA_MAP_STEP(1, 0) RUGA_MAP_STEP(2, 1) RUGA_MAP_STEP(3, 2) RUGA_MAP_STEP(4, 3)
#else
#define RUGA_MAP_STEPS() \
    for (int i = 0; i < RUGA_MAPS; i++) { \
        float w = 0.0; \
        ruga_wrinklemaps_map(mp, i, mode, d, uvp, jr_s, jr_t, w, h, hs, ht, cov); \
        out.weight[i] = w; \
    }
#endif

void ruga_wrinklemaps_shade(ruga_wrinklemaps_inputs in, output ruga_wrinklemaps_outputs out
                            RUGA_MAP_TEXTURE_PARAMS(1) RUGA_MAP_TEXTURE_PARAMS(2) RUGA_MAP_TEXTURE_PARAMS(3)
                            RUGA_MAP_TEXTURE_PARAMS(4))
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
    RUGA_MAP_STEPS()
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
        ruga_wrinklemaps_shade(ruga_in, ruga_out RUGA_MAP_TEXTURES(1) RUGA_MAP_TEXTURES(2) RUGA_MAP_TEXTURES(3) \
                               RUGA_MAP_TEXTURES(4)); \
        RUGA_LAYER_OUT(ruga_out.layer) \
        RUGA_OUT(ruga_out, displacement) \
        RUGA_MAP_OUT(ruga_out, 1, 0) RUGA_MAP_OUT(ruga_out, 2, 1) RUGA_MAP_OUT(ruga_out, 3, 2) \
        RUGA_MAP_OUT(ruga_out, 4, 3) \
        RUGA_OUT(ruga_out, slope_covariance) RUGA_OUT(ruga_out, compression) RUGA_OUT(ruga_out, compression_dir) \
        RUGA_OUT(ruga_out, strain_binding) \
        RUGA_BINDING_OUT(ruga_out.binding) \
    }

#endif  // RUGA_BODY_WRINKLEMAPS_H
