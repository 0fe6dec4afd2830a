// SPDX-License-Identifier: BSD-3-Clause
// Copyright Contributors to the Ruga Project.
//
// Texture lookups of the GLSL host (shading/maps.h includes it in place of OSL's texture()): a sampler bound by the
// host, addressed by OSL's (s, t), t = 1 - v running down the image (the sampler's row 0 is the image's top row, as
// MaterialX's image handler uploads it), wrapped periodically. The lookup is the one OSL's texture() makes through
// OpenImageIO with its default options (texturesys.cpp, texture_lookup): the footprint's ellipse from the
// derivatives of (s, t), the MIP levels its minor axis picks and their blend, probes along its major axis, and
// OpenImageIO's "smartcubic" filter (a uniform cubic B-spline of 4x4 texels on the finest level, or where the level
// is much coarser than the footprint; bilinear otherwise), with the filters' derivatives along s and t. The texels
// are read with texelFetch, so the sampler's own filter and wrap modes play no part; its MIP levels are the 2x2 box
// averages glGenerateMipmap makes (MaterialX generates them), as OpenImageIO's automip makes them for a texture
// without MIP levels of its own (a .tx's own levels may differ).

#ifndef RUGA_GLSL_TEXTURE_H
#define RUGA_GLSL_TEXTURE_H

// The uniform cubic B-spline's weights of the texels i - 1 .. i + 2 at a fraction f past texel i, and their
// derivatives along f (OpenImageIO's evalBSplineWeights and evalBSplineWeightDerivs).
void ruga_bspline_weights(float f, inout vec4 w, inout vec4 dw)
{
    float g = 1.0 - f;
    w = vec4(g * g * g / 6.0, 2.0 / 3.0 - 0.5 * f * f * (2.0 - f), 2.0 / 3.0 - 0.5 * g * g * (2.0 - g),
             f * f * f / 6.0);
    dw = vec4(-0.5 * g * g, 0.5 * f * (3.0 * f - 4.0), -0.5 * g * (3.0 * g - 4.0), 0.5 * f * f);
}

// The texel (i, j) of a MIP level, the indices wrapped periodically.
vec4 ruga_texel(sampler2D tex, ivec2 ij, int level)
{
    ivec2 size = max(textureSize(tex, level), ivec2(1));
    return texelFetch(tex, ij - size * ivec2(floor(vec2(ij) / vec2(size))), level);
}

// The B-spline lookup of a level at (s, t), added with weight k to the value and its derivatives along s and t
// (per unit of s and t): OpenImageIO's sample_bicubic.
void ruga_texture_bspline(sampler2D tex, vec2 st, int level, float k, inout vec4 value, inout vec4 d_ds,
                          inout vec4 d_dt)
{
    vec2 size = vec2(max(textureSize(tex, level), ivec2(1)));
    vec2 x = st * size - 0.5;
    vec2 base = floor(x);
    vec4 wx = vec4(0.0), dwx = vec4(0.0), wy = vec4(0.0), dwy = vec4(0.0);
    ruga_bspline_weights(x.x - base.x, wx, dwx);
    ruga_bspline_weights(x.y - base.y, wy, dwy);
    ivec2 i0 = ivec2(base) - 1;
    for (int j = 0; j < 4; j++) {
        vec4 row = vec4(0.0), drow = vec4(0.0);
        for (int i = 0; i < 4; i++) {
            vec4 c = ruga_texel(tex, i0 + ivec2(i, j), level);
            row += wx[i] * c;
            drow += dwx[i] * c;
        }
        value += k * wy[j] * row;
        d_ds += k * size.x * wy[j] * drow;
        d_dt += k * size.y * dwy[j] * row;
    }
}

// The bilinear lookup of a level at (s, t), added with weight k (OpenImageIO's sample_bilinear).
void ruga_texture_bilinear(sampler2D tex, vec2 st, int level, float k, inout vec4 value, inout vec4 d_ds,
                           inout vec4 d_dt)
{
    vec2 size = vec2(max(textureSize(tex, level), ivec2(1)));
    vec2 x = st * size - 0.5;
    vec2 base = floor(x);
    vec2 f = x - base;
    ivec2 i0 = ivec2(base);
    vec4 c00 = ruga_texel(tex, i0, level), c10 = ruga_texel(tex, i0 + ivec2(1, 0), level);
    vec4 c01 = ruga_texel(tex, i0 + ivec2(0, 1), level), c11 = ruga_texel(tex, i0 + ivec2(1, 1), level);
    vec4 upper = mix(c00, c10, f.x), lower = mix(c01, c11, f.x);
    value += k * mix(upper, lower, f.y);
    d_ds += k * size.x * mix(c10 - c00, c11 - c01, f.y);
    d_dt += k * size.y * (lower - upper);
}

// The MIP levels OpenImageIO's compute_miplevels picks for a footprint's minor axis (in units of s and t) and the
// second one's weight: the finest level where it spans at most a texel and the one before, blended; level 0 alone
// when it is within a texel there (then, if within half a texel, the aspect is redone from the major axis).
void ruga_texture_levels(sampler2D tex, float minor, float major, inout ivec2 levels, inout float blend,
                         inout float aspect)
{
    ivec2 size = max(textureSize(tex, 0), ivec2(1));
    int count = 1 + int(floor(log2(float(max(size.x, size.y)))));  // the full chain, down to one texel
    levels = ivec2(count - 1);
    blend = 0.0;
    for (int m = 0; m < count; m++) {
        ivec2 sm = max(textureSize(tex, m), ivec2(1));
        float width = minor * float(min(sm.x, sm.y));
        if (width <= 1.0) {
            levels = ivec2(max(m - 1, 0), m);
            blend = m == 0 ? 0.0 : clamp(2.0 * width - 1.0, 0.0, 1.0);
            if (m == 0 && minor * float(max(size.x, size.y)) < 0.5)
                aspect = clamp(major * float(max(size.x, size.y)) * 2.0, 1.0, 32.0);
            return;
        }
    }
}

// Probe i of n along the footprint's major axis (compute_ellipse_sampling): its position pos in [-1, 1] (of the
// reach along the axis) and its weight before normalisation (beyond two probes a Gaussian, `scale` the major axis
// over twice the reach).
float ruga_texture_probe(int i, int n, float scale, inout float pos)
{
    pos = n == 1 ? 0.0 : (n == 2 ? float(i) - 0.5 : 2.0 * (float(i) + 0.5) / float(n) - 1.0);
    float x = pos * scale;
    return n <= 2 ? 1.0 : exp(-2.0 * x * x);
}

// The map's lookup at (s, t) with the screen footprint of st (Dx, Dy of the UV map, in s and t): its value and
// derivatives along s and t, as OpenImageIO's texture_lookup makes them (the module doc; anisotropy at most 32,
// OpenImageIO's default, clamped its conservative way).
void ruga_texture(sampler2D tex, vec2 st, vec2 dst_dx, vec2 dst_dy, inout vec4 value, inout vec4 d_ds,
                  inout vec4 d_dt)
{
    value = vec4(0.0);
    d_ds = vec4(0.0);
    d_dt = vec4(0.0);
    // the footprint's ellipse (ellipse_axes): its axes' lengths and the major axis' angle
    float A = dst_dx.y * dst_dx.y + dst_dy.y * dst_dy.y;
    float B = -2.0 * (dst_dx.x * dst_dx.y + dst_dy.x * dst_dy.y);
    float C = dst_dx.x * dst_dx.x + dst_dy.x * dst_dy.x;
    float root = length(vec2(A - C, B));
    float major = min(sqrt(max(0.5 * (A + C + root), 0.0)), 1000.0);
    float minor = min(sqrt(max(0.5 * (A + C - root), 0.0)), 1000.0);
    float theta = 0.5 * atan(B, A - C) + M_PI_2;
    float aspect = minor > 0.0 ? clamp(major / minor, 1.0, 1e6) : 1e6;
    if (aspect > 32.0) {
        major = 0.5 * (major + minor * 32.0);
        minor = major / 32.0;
        aspect = 32.0;
    }
    ivec2 levels = ivec2(0);
    float blend = 0.0;
    ruga_texture_levels(tex, minor, major, levels, blend, aspect);
    // the probes along the major axis (compute_ellipse_sampling), at half the axes' full lengths
    int n = max(1, int(2.0 * aspect - 1.0));
    float reach = major - minor;
    vec2 axis = vec2(cos(theta), sin(theta)) * reach;
    float scale = reach > 0.0 ? major / (2.0 * reach) : 0.0, total = 0.0, pos = 0.0;
    for (int i = 0; i < n; i++)
        total += ruga_texture_probe(i, n, scale, pos);
    // smartcubic: bicubic on level 0 or a level under half the footprint's natural resolution (in whole texels)
    vec2 natural = 1.0 / max(max(abs(dst_dx), abs(dst_dy)), vec2(1e-8));
    for (int l = 0; l < 2; l++) {
        float lw = l == 0 ? 1.0 - blend : blend;
        if (lw <= 0.0)
            continue;
        int level = levels[l];
        vec2 sl = vec2(max(textureSize(tex, level), ivec2(1)));
        bool cubic = level == 0 || sl.x < floor(floor(natural.x) / 2.0) || sl.y < floor(floor(natural.y) / 2.0);
        for (int i = 0; i < n; i++) {
            float w = ruga_texture_probe(i, n, scale, pos);
            if (cubic)
                ruga_texture_bspline(tex, st + pos * axis, level, lw * w / total, value, d_ds, d_dt);
            else
                ruga_texture_bilinear(tex, st + pos * axis, level, lw * w / total, value, d_ds, d_dt);
        }
    }
}

#endif  // RUGA_GLSL_TEXTURE_H
