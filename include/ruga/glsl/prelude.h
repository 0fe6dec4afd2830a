// SPDX-License-Identifier: BSD-3-Clause
// Copyright Contributors to the Ruga Project.
//
// OSL's language mapped onto GLSL 4.00 (the version MaterialX's genglsl emits), so that the OSL headers under
// include/ruga compile as GLSL unchanged where a construct maps: tools/rugakit/emit/glsl.py runs them through a C
// preprocessor with this file included first and RUGA_GLSL defined. The types: point, vector, normal and color are
// vec3, vector2 (MaterialX's) vec2, matrix mat4, and a string parameter is the int MaterialX's GLSL generator makes
// of an enum (its index among the options); output parameters are inout (OSL's may be read before they are written).
// The builtins: Dx/Dy are dFdx/dFdy (or a footprint's combination of them), fabs abs, atan2 the two-argument atan,
// fmod C's truncated remainder (GLSL's mod floors), isfinite from isinf and isnan; warnings and errors, which need
// strings, are dropped. P and N are globals the implementation sets from its inputs before it calls a body.

#ifndef RUGA_GLSL_PRELUDE_H
#define RUGA_GLSL_PRELUDE_H

#define point vec3
#define vector vec3
#define normal vec3
#define color vec3
#define matrix mat4
#define vector2 vec2
#define string int
#define output inout

// OSL identifiers that GLSL reserves (keywords, or words reserved for future use)
#define in ruga_in_
#define out ruga_out_
#define half ruga_half_
#define filter ruga_filter_
#define sample ruga_sample_
#define smooth ruga_smooth_
#define flat ruga_flat_
#define patch ruga_patch_
#define common ruga_common_
#define partition ruga_partition_
#define active ruga_active_
#define input ruga_input_
#define long ruga_long_
#define short ruga_short_
#define fixed ruga_fixed_
#define cast ruga_cast_
#define union ruga_union_
#define enum ruga_enum_
#define inline ruga_inline_
#define static ruga_static_
#define this ruga_this_
#define template ruga_template_
#define interface ruga_interface_
#define external ruga_external_
#define buffer ruga_buffer_
#define shared ruga_shared_
#define sizeof ruga_sizeof_

// Dx/Dy: screen derivatives, or their combination along the footprint basis (ruga_bake_footprint)
#define Dx(e) (ruga_dx_basis[0] * dFdx(e) + ruga_dx_basis[1] * dFdy(e))
#define Dy(e) (ruga_dy_basis[0] * dFdx(e) + ruga_dy_basis[1] * dFdy(e))
#define fabs(x) abs(x)
#define atan2(y, x) atan(y, x)
// stdosl.h's constants, with its digits
#define M_PI 3.1415926535897932
#define M_PI_2 1.5707963267948966
#define M_PI_4 0.7853981633974483
#define M_2_PI 0.6366197723675813
#define M_2PI 6.2831853071795865
#define M_4PI 12.566370614359173
#define M_2_SQRTPI 1.1283791670955126
#define M_E 2.7182818284590452
#define M_LN2 0.6931471805599453
#define M_LN10 2.3025850929940457
#define M_LOG2E 1.4426950408889634
#define M_LOG10E 0.4342944819032518
#define M_SQRT2 1.4142135623730950
#define M_SQRT1_2 0.7071067811865475

#define warning(...)
#define error(...)

// An enum parameter arrives as its option index (MaterialX remaps the string through the nodedef's enum), so
// parsing it is the identity; core/enum.h's string parser is not compiled.
#define RUGA_CORE_ENUM_H
#define ruga_enum(shader, param, value, o0, o1, o2, o3, o4) (value)

// Spaces: P and the rest pose are both in object space here (ruga/glsl/binding.h).
#define transform(from, to, p) (p)

bool isfinite(float x) { return !isinf(x) && !isnan(x); }

void sincos(float x, inout float s, inout float c)
{
    s = sin(x);
    c = cos(x);
}

float cbrt(float x) { return sign(x) * pow(abs(x), 1.0 / 3.0); }

// C's fmod (OSL's): the remainder truncated toward zero, where GLSL's mod floors.
float fmod(float a, float b) { return a - b * trunc(a / b); }
vec3 fmod(vec3 a, float b) { return a - b * trunc(a / b); }

// OSL's signed vector noise, the noise() the GLSL bodies call (ruga/glsl/noise.h): "perlin" or "snoise" (the same
// noise in OSL) of (p, t), p or (x, y); the kind, a string, is dropped, the arguments pick the dimension.
#include "ruga/glsl/noise.h"
#define noise(kind, ...) ruga_osl_perlin(__VA_ARGS__)

// The shading point and its normal: set by the implementation from its position and normal inputs before it
// calls a body (object space from the genglsl nodegraph; ruga bake --backend glsl passes world space, as OSL's P).
vec3 P;
vec3 N;

// The screen offsets Dx and Dy step along (the screen axes unless ruga_bake_footprint sets them).
vec2 ruga_dx_basis = vec2(1.0, 0.0);
vec2 ruga_dy_basis = vec2(0.0, 1.0);

// The tangent pair (t, b) Cycles rebuilds its compact differentials on (differential_from_compact's
// make_orthonormals: t along (1, 1, 1) x n, or (-1, 1, 1) x n where n's components are all equal, b = n x t;
// measured on a bake of Dx(P) by bpy's Cycles).
void ruga_cycles_orthonormals(vec3 n, inout vec3 t, inout vec3 b)
{
    if (n.x != n.y || n.x != n.z)
        t = vec3(n.z - n.y, n.x - n.z, n.y - n.x);
    else
        t = vec3(n.z - n.y, n.x + n.z, -n.y - n.x);
    t = normalize(t);
    b = cross(n, t);
}

// The footprint of a Cycles bake, for a UV-space draw to filter as the OSL bake does: Cycles hands a baked shader
// an isotropic footprint on the surface, Dx(P) and Dy(P) = r t1 and r t2 for r = (|dP/dx| + |dP/dy|) / 4 over the
// pixel steps of the UV image (half of the mean pixel step) and t1, t2 its make_orthonormals of the geometric
// normal Ng (ruga_cycles_orthonormals; Ng here faces the shading normal N), and every other derivative follows
// through the surface. Here Dx steps the screen offset a with [dFdx(P) dFdy(P)] a = r t1 (least squares), Dy
// likewise along t2; a degenerate triangle keeps the screen axes.
void ruga_bake_footprint()
{
    vec3 px = dFdx(P), py = dFdy(P);
    float g00 = dot(px, px), g01 = dot(px, py), g11 = dot(py, py);
    float det = g00 * g11 - g01 * g01;
    vec3 n = cross(px, py);
    if (!(det > 0.0) || !(dot(n, n) > 0.0))
        return;
    float r = 0.25 * (sqrt(g00) + sqrt(g11));
    vec3 ng = normalize(n);
    if (dot(ng, N) < 0.0)
        ng = -ng;
    vec3 t1 = vec3(0.0), t2 = vec3(0.0);
    ruga_cycles_orthonormals(ng, t1, t2);
    vec2 a = vec2(dot(px, t1), dot(py, t1)) * r, b = vec2(dot(px, t2), dot(py, t2)) * r;
    ruga_dx_basis = vec2(g11 * a.x - g01 * a.y, g00 * a.y - g01 * a.x) / det;
    ruga_dy_basis = vec2(g11 * b.x - g01 * b.y, g00 * b.y - g01 * b.x) / det;
}

#endif  // RUGA_GLSL_PRELUDE_H
