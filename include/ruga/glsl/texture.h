// SPDX-License-Identifier: BSD-3-Clause
// Copyright Contributors to the Ruga Project.
//
// Texture lookups of the GLSL host (shading/maps.h includes it in place of OSL's texture()): a sampler bound by the
// host, addressed by OSL's (s, t), t = 1 - v running down the image (the sampler's row 0 is the image's top row, as
// MaterialX's image handler uploads it), wrapped periodically. Where the footprint is at most a texel, the lookup is
// the one OSL's texture() makes there through OpenImageIO (its default "smartcubic" filter: a uniform cubic B-spline
// of the 4x4 texels around the point, on the full-resolution level), with its derivatives along s and t, so that a
// map's slopes are the B-spline's, not a bilinear filter's piecewise-constant ones; past a texel, the GPU's
// trilinear filter of the sampler's mipmaps along the footprint (Dx, Dy of st), with derivatives from those.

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

// The texel (i, j) of level 0, the indices wrapped periodically.
vec4 ruga_texel(sampler2D tex, ivec2 ij)
{
    ivec2 size = max(textureSize(tex, 0), ivec2(1));
    return texelFetch(tex, ij - size * ivec2(floor(vec2(ij) / vec2(size))), 0);
}

// The B-spline lookup of level 0 at (s, t): the value and its derivatives along s and t (per unit of s and t).
void ruga_texture_bspline(sampler2D tex, vec2 st, inout vec4 value, inout vec4 d_ds, inout vec4 d_dt)
{
    vec2 size = vec2(max(textureSize(tex, 0), ivec2(1)));
    vec2 x = st * size - 0.5;
    vec2 base = floor(x);
    vec4 wx = vec4(0.0), dwx = vec4(0.0), wy = vec4(0.0), dwy = vec4(0.0);
    ruga_bspline_weights(x.x - base.x, wx, dwx);
    ruga_bspline_weights(x.y - base.y, wy, dwy);
    ivec2 i0 = ivec2(base) - 1;
    value = vec4(0.0);
    d_ds = vec4(0.0);
    d_dt = vec4(0.0);
    for (int j = 0; j < 4; j++) {
        vec4 row = vec4(0.0), drow = vec4(0.0);
        for (int i = 0; i < 4; i++) {
            vec4 c = ruga_texel(tex, i0 + ivec2(i, j));
            row += wx[i] * c;
            drow += dwx[i] * c;
        }
        value += wy[j] * row;
        d_ds += wy[j] * drow;
        d_dt += dwy[j] * row;
    }
    d_ds *= size.x;
    d_dt *= size.y;
}

// The map's lookup at (s, t) with the screen footprint of st (Dx, Dy of the UV map, in s and t): its value and
// derivatives along s and t (the module doc: the B-spline within a texel, the GPU's mipmaps beyond one).
void ruga_texture(sampler2D tex, vec2 st, vec2 dst_dx, vec2 dst_dy, inout vec4 value, inout vec4 d_ds,
                  inout vec4 d_dt)
{
    // the mipmapped lookup and its derivatives first, in uniform control flow (screen derivatives need it)
    value = textureGrad(tex, st, dst_dx, dst_dy);
    vec4 vx = Dx(value), vy = Dy(value);
    float det = dst_dx.x * dst_dy.y - dst_dx.y * dst_dy.x;
    d_ds = vec4(0.0);
    d_dt = vec4(0.0);
    if (abs(det) > 0.0) {  // through the inverse of st's screen derivatives
        d_ds = (vx * dst_dy.y - vy * dst_dx.y) / det;
        d_dt = (vy * dst_dx.x - vx * dst_dy.x) / det;
    }
    vec2 size = vec2(max(textureSize(tex, 0), ivec2(1)));
    if (max(length(dst_dx * size), length(dst_dy * size)) <= 1.0)
        ruga_texture_bspline(tex, st, value, d_ds, d_dt);
}

#endif  // RUGA_GLSL_TEXTURE_H
