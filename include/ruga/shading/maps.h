// SPDX-License-Identifier: BSD-3-Clause
// Copyright Contributors to the Ruga Project.
//
// Authored and baked maps at a shading point (ruga_wrinklemaps' maps, ruga_microstructure's height_map): filtered
// texture lookups of a height map (its height, resolved slope and, from a bump-slopes texture, the unresolved
// slope covariance), a tangent-space normal map (its slope) or a mask. OSL looks a map up by its file name: a name
// holding <UDIM> is resolved here to the tile 1001 + floor(u) + 10 floor(v) of st, looked up at st's fraction in
// that tile (clamped: no bleeding across tiles), the Mari convention, so every renderer reads the same tile
// whatever its texture system does with the token. GLSL has no file names: the host binds each map's textures as
// samplers and passes what OSL asks the texture system (the channel count, the recorded direction) as inputs, one
// tile wrapped periodically (ruga/glsl/texture.h). The decoding of what a lookup returns (ruga_map_normal_slope,
// ruga_map_moments) is shared. A baked height (ruga_moments_lookup: ruga_microstructure's height_map, one periodic
// tile, no UDIM) is looked up by name in OSL and through ruga_map_sample's textures in GLSL.

#ifndef RUGA_SHADING_MAPS_H
#define RUGA_SHADING_MAPS_H

#include "ruga/core/sym2.h"
#include "ruga/shading/bump.h"
#ifdef RUGA_GLSL
#include "ruga/glsl/texture.h"
#endif

#define RUGA_MAP_HEIGHT 0
#define RUGA_MAP_NORMAL 1

// A tangent-space normal map's texel c (RGB, x along +s, y along +t, OpenGL convention) -> the slope
// -(n_x, n_y)/n_z per unit of rest length, times the rest Jacobian's lengths per UV unit (0 where n_z <= 1e-3).
vector ruga_map_normal_slope(color c, vector dPref_ds, vector dPref_dt)
{
    vector n = 2.0 * vector(c) - 1.0;
    if (!(n[2] > 1e-3))
        return vector(0);
    return vector(-n[0] / n[2] * length(dPref_ds), -n[1] / n[2] * length(dPref_dt), 0);
}

// A bump-slopes map's filtered moments (tools/ruga b2r: m1 = (h, h_u, h_v), m2 = (h_u^2, h_v^2, h_u h_v), v down
// the image) -> its height, its slope per UV unit and the unresolved slope covariance per UV unit squared.
void ruga_map_moments(color m1, color m2, output float h, output vector slope, output ruga_sym2 cov)
{
    h = m1[0];
    float hu = m1[1], hv = m1[2];
    slope = vector(hu, -hv, 0);
    cov = ruga_sym2_make(max(m2[0] - hu * hu, 0.0), -(m2[2] - hu * hv), max(m2[1] - hv * hv, 0.0));
}

#ifdef RUGA_GLSL
// One map at st from its textures (the host's: `image` its first three channels, `image2` a bump-slopes map's
// last three), of `channels` channels (0: none bound), as the OSL ruga_map_sample below: height, slope per UV
// unit and unresolved slope covariance. Returns 0 (all outputs 0) when no map of a usable channel count is bound.
int ruga_map_sample(sampler2D image, sampler2D image2, int channels, int kind, point st, vector dPref_ds,
                    vector dPref_dt, output float h, output vector slope, output ruga_sym2 cov)
{
    h = 0.0;
    slope = vector(0);
    cov = ruga_sym2_make(0, 0, 0);
    vec2 p = vec2(st[0], 1.0 - st[1]), px = vec2(Dx(st)[0], -Dx(st)[1]), py = vec2(Dy(st)[0], -Dy(st)[1]);
    vec4 c = vec4(0.0), c_ds = vec4(0.0), c_dt = vec4(0.0);
    if (kind == RUGA_MAP_NORMAL) {
        if (channels < 3)
            return 0;
        ruga_texture(image, p, px, py, c, c_ds, c_dt);
        slope = ruga_map_normal_slope(c.rgb, dPref_ds, dPref_dt);
        return 1;
    }
    if (channels >= 6) {
        vec4 m2 = vec4(0.0);
        ruga_texture(image, p, px, py, c, c_ds, c_dt);
        ruga_texture(image2, p, px, py, m2, c_ds, c_dt);
        ruga_map_moments(c.rgb, m2.rgb, h, slope, cov);
        return 1;
    }
    if (channels != 1)
        return 0;
    ruga_texture(image, p, px, py, c, c_ds, c_dt);
    h = c.r;
    slope = vector(c_ds.r, -c_dt.r, 0);  // d/dt = -d/dv: t runs down the image
    return 1;
}

// A mask texture's channel `channel` (0-3) at st: 1 where none is bound (bound 0), as the OSL ruga_mask_sample.
float ruga_mask_sample(sampler2D mask, int bound, int channel, point st)
{
    if (bound == 0)
        return 1.0;
    vec4 c = vec4(0.0), c_ds = vec4(0.0), c_dt = vec4(0.0);
    vec2 px = vec2(Dx(st)[0], -Dx(st)[1]), py = vec2(Dy(st)[0], -Dy(st)[1]);
    ruga_texture(mask, vec2(st[0], 1.0 - st[1]), px, py, c, c_ds, c_dt);
    return clamp(c[clamp(channel, 0, 3)], 0.0, 1.0);
}

// A baked height's bump-slopes map (ruga_microstructure's height_map, tools/ruga b2r: six channels, the host's
// `image` its first three, `image2` its last three) at st, as the OSL ruga_moments_lookup below: height, resolved
// slope and unresolved slope covariance per UV unit. `channels` is the bound map's channel count; returns 0 (all
// outputs 0) unless it is six or more, the count whose moments OSL's lookup decodes.
int ruga_moments_lookup(sampler2D image, sampler2D image2, int channels, point st, output float h,
                        output vector mean_st, output ruga_sym2 cov_st)
{
    return ruga_map_sample(image, image2, channels >= 6 ? channels : 0, RUGA_MAP_HEIGHT, st, vector(0), vector(0), h,
                           mean_st, cov_st);
}
#else

// The file of st's UDIM tile and the lookup coordinates in it (t = 1 - v: OIIO's t runs down the image);
// a name without <UDIM> is one tile over [0, 1]^2, wrapped periodically.
string ruga_map_tile(string file, point st, output float s, output float t, output string wrap)
{
    string parts[2];
    if (split(file, parts, "<UDIM>", 2) < 2) {
        s = st[0];
        t = 1.0 - st[1];
        wrap = "periodic";
        return file;
    }
    float fu = floor(st[0]), fv = floor(st[1]);
    int tile = 1001 + int(clamp(fu, 0.0, 9.0)) + 10 * int(max(fv, 0.0));
    s = st[0] - fu;
    t = 1.0 - (st[1] - fv);
    wrap = "clamp";
    return concat(parts[0], format("%d", tile), parts[1]);
}

// One map at st, in its tile f (ruga_map_tile: the file, the lookup coordinates s, t and the wrap mode): height
// (scene units per unit of the map), its slope per UV unit (dh/ds, dh/dt) and the unresolved slope covariance per
// UV unit squared. Height maps: a bump-slopes texture (tools/ruga b2r: six channels, the moments of the filtered
// footprint, docs/b2r.md) gives all three (ruga_map_moments); a plain one-channel map its filtered height and the
// slope of that (texture derivatives over st), with no covariance. Normal maps give their slope
// (ruga_map_normal_slope). Returns 0 (all outputs 0) when the file is missing, unreadable or of the wrong channel
// count.
int ruga_map_sample(string f, float s, float t, string wrap, int kind, point st, vector dPref_ds, vector dPref_dt,
                    output float h, output vector slope, output ruga_sym2 cov)
{
    h = 0.0;
    slope = vector(0);
    cov = ruga_sym2_make(0, 0, 0);
    if (f == "")
        return 0;
    int exists = 0, nch = 0;
    gettextureinfo(f, "exists", exists);
    if (!exists || !gettextureinfo(f, "channels", nch))
        return 0;
    if (kind == RUGA_MAP_NORMAL) {
        if (nch < 3)
            return 0;
        color c = texture(f, s, t, "wrap", wrap);
        slope = ruga_map_normal_slope(c, dPref_ds, dPref_dt);
        return 1;
    }
    if (nch >= 6) {
        color m1 = texture(f, s, t, "firstchannel", 0, "wrap", wrap);
        color m2 = texture(f, s, t, "firstchannel", 3, "wrap", wrap);
        ruga_map_moments(m1, m2, h, slope, cov);
        return 1;
    }
    if (nch != 1)
        return 0;
    h = texture(f, s, t, "wrap", wrap);
    float hs, ht;  // the texture's screen derivatives through the inverse of st's
    ruga_st_derivatives(Dx(h), Dy(h), Dx(st), Dy(st), hs, ht);
    slope = vector(hs, ht, 0);
    return 1;
}

// A mask texture's channel `channel` (0-3) at st (1 where there is none; 0 when it cannot be read).
float ruga_mask_sample(string file, int channel, point st)
{
    if (file == "")
        return 1.0;
    float s, t;
    string wrap;
    string f = ruga_map_tile(file, st, s, t, wrap);
    int exists = 0;
    gettextureinfo(f, "exists", exists);
    if (!exists)
        return 0.0;
    float m = texture(f, s, t, "firstchannel", clamp(channel, 0, 3), "wrap", wrap);
    return clamp(m, 0.0, 1.0);
}

// Slope moments from a bump-slopes texture (tools/ruga b2r: channels h, dh/du, dh/dv, dh/du^2, dh/dv^2,
// dh/du dh/dv, per UV unit, v = 1 - t) at st, filtered over the shader's footprint (texture() takes it from
// the derivatives of st; `blur` widens it), decoded by ruga_map_moments. Returns 0 when the file is missing,
// unreadable or has fewer than six channels (all outputs 0). mean_st = (E[h_s], E[h_t]) is the resolved slope
// (for the bump); cov_st the unresolved slope covariance.
int ruga_moments_lookup(string file, point st, float blur, output float h, output vector mean_st,
                        output ruga_sym2 cov_st)
{
    h = 0.0;
    mean_st = vector(0);
    cov_st = ruga_sym2_make(0, 0, 0);
    if (file == "")
        return 0;
    int exists = 0, nch = 0;
    gettextureinfo(file, "exists", exists);
    if (!exists || !gettextureinfo(file, "channels", nch) || nch < 6)
        return 0;
    float s = st[0], t = 1.0 - st[1];
    color m1 = texture(file, s, t, "firstchannel", 0, "wrap", "periodic", "blur", blur);
    color m2 = texture(file, s, t, "firstchannel", 3, "wrap", "periodic", "blur", blur);
    ruga_map_moments(m1, m2, h, mean_st, cov_st);
    return 1;
}

#endif  // RUGA_GLSL

#endif  // RUGA_SHADING_MAPS_H
