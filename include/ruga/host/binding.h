// SPDX-License-Identifier: BSD-3-Clause
// Copyright Contributors to the Ruga Project.
//
// Binding: where the rest pose and the UV map come from, and the space the deformation is analysed in.
//
// Rest pose. Hosts deliver it under different names and spaces: RenderMan's `__Pref` primvar, USD's `pref`
// (UsdUtilsGetPrefName(); maya-usd writes primvars:pref), Blender's `rest_position` attribute, `Pref` in
// Arnold user data, Houdini and the Ruga harness. ruga_bind_rest() takes the shader's `Pref` parameter when
// it carries a surface (it varies across the pixel: a bound primvar or a connected layer), else looks the
// rest pose up with getattribute under those names (plain, then the ("primvar", name) form), else reports
// RUGA_REST_NONE: the caller then analyses P against itself (zero strain, never false strain) and warns once
// (OSL suppresses repeats of an identical message, ShadingSystem option "error_repeats" = 0).
//
// Spaces. P arrives in "common" space; Pref in the space the host authored it in (pref_space: object by
// default: USD primvars, Blender attributes and Arnold user data are not transformed). Both are taken to
// object space, so a rigid motion or a scale of the object's transform is no strain, and scaled by the
// object's mean scale s = |det M|^(1/3) (M: object to common) so lengths keep scene units and the wrinkle
// frequency and amplitude mean the same on a character exported in centimetres and scaled by 0.01. This
// "analysis space" is a similarity of object space: strains are unchanged by s, directions are in object
// orientation, and the patterns evaluated on the rest pose in it stay glued when the object moves.
//
// Per-vertex strain (strain_source). A linear mesh's Jacobians are constant per triangle, so the strain from
// derivatives steps at triangle edges (docs/folds.md). A host that knows the mesh can hand the shader the
// Green-Lagrange strain E = (F^T F - I)/2 per vertex, in object space (of the rest pose, whatever pref_space
// says: the space the shader compares P and the rest pose in), as two vector primvars interpolated across the
// faces, bound to the parameters of their names (lockgeom = 0, as the region masks): strain_diag (E_xx, E_yy,
// E_zz) and strain_offdiag (E_xy, E_xz, E_yz); `tools/ruga strain` authors them on a USD stage. Unbound,
// strain_diag keeps its default (-1, -1, -1), which no strain can be (E_ii = (|F e_i|^2 - 1)/2 >= -1/2). They are
// parameters, not getattribute lookups, because a lookup that finds nothing costs Cycles about 340 ns a name per
// shading sample (measured: +1350 ns for the two names in both forms, half a network's cost).
//
// UV map (uv_source). "st": the shader's `st` parameter; "primvar": getattribute of `st` / `uv` as a point
// or as float[2] (RenderMan's and USD's two-float primvar, which does not bind to a point parameter by
// name and type), else two float primvars `s` and `t`; "uv": the renderer's (u, v) (Arnold's UV set; in Cycles and RenderMan they are surface
// parameters, not the UV map); "auto": the parameter when it varies, else the primvar, else (u, v). The `st`
// parameter's default is therefore a constant: a default of point(u, v, 0) would vary and pass for a bound
// UV map.

#ifndef RUGA_HOST_BINDING_H
#define RUGA_HOST_BINDING_H

// rest_binding output values
#define RUGA_REST_NONE 0
#define RUGA_REST_PARAM 1
#define RUGA_REST_PREF 2
#define RUGA_REST___PREF 3
#define RUGA_REST_PREF_USD 4
#define RUGA_REST_POSITION 5

// strain_source values (and the strain_binding output: 0 derivatives, 1 the vertex primvars)
#define RUGA_STRAIN_AUTO 0
#define RUGA_STRAIN_DERIVATIVES 1
#define RUGA_STRAIN_VERTEX 2
#define RUGA_STRAIN_UNBOUND -1.0  // strain_diag's default, per component

// uv_source values (and the uv_binding output: 0 none, then these)
#define RUGA_UV_AUTO 0
#define RUGA_UV_ST 1
#define RUGA_UV_PRIMVAR 2
#define RUGA_UV_UV 3

// 1 when a position or UV value carries a surface across the pixel (non-zero screen derivatives). A
// parameter left at its constant default, an unbound primvar, or a missing attribute behind a connection
// are constant and read as unbound.
int ruga_varies(point p)
{
    vector dx = Dx(p), dy = Dy(p);
    return int(dot(dx, dx) > 0.0 || dot(dy, dy) > 0.0);
}

#ifndef RUGA_GLSL  // the GLSL host binds by node inputs only (ruga/glsl/binding.h)
// One attribute name, plain then in the ("primvar", name) form; with derivatives where the host has them.
int ruga_lookup_point(string name, output point value)
{
    if (getattribute(name, value))
        return 1;
    return getattribute("primvar", name, value);
}

// The rest pose as given (space of pref_space) and which binding supplied it (RUGA_REST_*).
int ruga_bind_rest(point Pref, output point rest)
{
    rest = Pref;
    if (ruga_varies(Pref))
        return RUGA_REST_PARAM;
    if (ruga_lookup_point("Pref", rest))
        return RUGA_REST_PREF;
    if (ruga_lookup_point("__Pref", rest))
        return RUGA_REST___PREF;
    if (ruga_lookup_point("pref", rest))
        return RUGA_REST_PREF_USD;
    if (ruga_lookup_point("rest_position", rest))
        return RUGA_REST_POSITION;
    rest = Pref;
    return RUGA_REST_NONE;
}

#endif

// 1 when the per-vertex strain parameters carry a tensor: strain_diag is not its default (a real one sums to at
// least -3/2, the default to -3), both are finite and within the parameters' documented range (|E| <= 1e6, a
// stretch of 1400x; beyond it the area ratio would leave its own range).
#define RUGA_STRAIN_MAX 1e6

int ruga_strain_bound(vector e_diag, vector e_off)
{
    float m = max(max(max(fabs(e_diag[0]), fabs(e_diag[1])), max(fabs(e_diag[2]), fabs(e_off[0]))),
                  max(fabs(e_off[1]), fabs(e_off[2])));
    return int(e_diag[0] + e_diag[1] + e_diag[2] > 2.25 * RUGA_STRAIN_UNBOUND && m <= RUGA_STRAIN_MAX);
}

#ifndef RUGA_GLSL
// One UV attribute name as a point or as float[2].
int ruga_lookup_uv(string name, output point value)
{
    if (ruga_lookup_point(name, value))
        return 1;
    float f[2] = { 0, 0 };
    if (getattribute(name, f) || getattribute("primvar", name, f)) {
        value = point(f[0], f[1], 0);
        return 1;
    }
    return 0;
}

// The UV map (components 0 and 1) and where it came from (RUGA_UV_ST, _PRIMVAR, _UV).
int ruga_bind_uv(point st, int source, output point uv)
{
    uv = st;
    if (source == RUGA_UV_ST || (source == RUGA_UV_AUTO && ruga_varies(st)))
        return RUGA_UV_ST;
    if (source != RUGA_UV_UV) {
        if (ruga_lookup_uv("st", uv) || ruga_lookup_uv("uv", uv))
            return RUGA_UV_PRIMVAR;
        float s = 0, t = 0;  // RenderMan's classic separate s and t float primvars
        if ((getattribute("s", s) || getattribute("primvar", "s", s)) && (getattribute("t", t) || getattribute("primvar", "t", t))) {
            uv = point(s, t, 0);
            return RUGA_UV_PRIMVAR;
        }
    }
    uv = point(u, v, 0);
    return RUGA_UV_UV;
}

// Object space and its mean length scale from one matrix fetch: M^-1 (common to object, what
// transform("object", P) fetches) and s = |det M|^(1/3) = |det M^-1|^(-1/3) (1 where the renderer has no
// object space). One fetch serves both: a renderer hands a shader a matrix by copying it (Cycles: about 35 ns a
// fetch).
int ruga_object_space(output matrix to_object, output float scale)
{
    scale = 1.0;
    if (!getmatrix("common", "object", to_object))
        return 0;
    float s = 1.0 / cbrt(fabs(determinant(to_object)));
    if (s > 0.0 && isfinite(s))
        scale = s;
    return 1;
}

#else
#include "ruga/glsl/binding.h"
#endif

// A point through an affine matrix (OSL's row-vector convention, p M): transform(matrix, point) without the
// projective divide, which an object transform does not have.
point ruga_affine_point(matrix m, point p)
{
    return point(p[0] * m[0][0] + p[1] * m[1][0] + p[2] * m[2][0] + m[3][0],
                 p[0] * m[0][1] + p[1] * m[1][1] + p[2] * m[2][1] + m[3][1],
                 p[0] * m[0][2] + p[1] * m[1][2] + p[2] * m[2][2] + m[3][2]);
}

struct ruga_binding {
    int rest_source;   // RUGA_REST_*
    int uv_source;     // RUGA_UV_ST, _PRIMVAR or _UV
    float scale;       // s: object space to analysis space
    point p_def;       // P in analysis space (object space times s)
    point p_rest;      // the rest pose in analysis space (= p_def when none was found)
    point uv;          // the UV map (components 0, 1), with derivatives
};

// Resolve the rest pose and the UV map, and bring P and the rest pose into analysis space (see the top).
ruga_binding ruga_bind(point Pdef, point Pref, string pref_space, point st, int uv_source)
{
    ruga_binding b;
    matrix to_object;
    b.p_def = Pdef;
    if (ruga_object_space(to_object, b.scale) != 0)
        b.p_def = b.scale * ruga_affine_point(to_object, Pdef);
    point rest;
    b.rest_source = ruga_bind_rest(Pref, rest);
    if (b.rest_source == RUGA_REST_NONE)
        b.p_rest = b.p_def;
    else
        b.p_rest = b.scale * transform(pref_space, "object", rest);
    b.uv_source = ruga_bind_uv(st, uv_source, b.uv);
    return b;
}

#endif  // RUGA_HOST_BINDING_H
