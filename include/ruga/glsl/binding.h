// SPDX-License-Identifier: BSD-3-Clause
// Copyright Contributors to the Ruga Project.
//
// The GLSL host's binding (host/binding.h includes it in place of the attribute lookups): GLSL has no
// getattribute, so the rest pose and the UV map reach the shader only as node inputs bound to MaterialX
// geomprops (Pref to a geompropvalue of the rest primvar, st to UV0), and P arrives in the space the strain is
// measured in (the implementation's position input: object space, or a rigid motion of it), so there is no object
// transform to fetch.

#ifndef RUGA_GLSL_BINDING_H
#define RUGA_GLSL_BINDING_H

// The rest pose as bound (RUGA_REST_PARAM), or none when the input is constant (unbound).
int ruga_bind_rest(point Pref, output point rest)
{
    rest = Pref;
    return ruga_varies(Pref) != 0 ? RUGA_REST_PARAM : RUGA_REST_NONE;
}

// The UV map is the st input (its default geomprop is UV0): every source reads it.
int ruga_bind_uv(point st, int source, output point uv)
{
    uv = st;
    return RUGA_UV_ST;
}

// P and the rest pose are given in object space: no matrix to fetch, unit scale.
int ruga_object_space(output matrix to_object, output float scale)
{
    to_object = matrix(1.0);
    scale = 1.0;
    return 0;
}

#endif  // RUGA_GLSL_BINDING_H
