// SPDX-License-Identifier: BSD-3-Clause
// Copyright Contributors to the Ruga Project.
//
// The step every body starts with: the enum parameters of the shared blocks parsed (errors name the shader), the
// rest pose and UV map bound (host/binding.h) with their warnings, the deformation analysed from the strain source
// (deform/strain.h), and the domain the procedural noise lives on.

#ifndef RUGA_HOST_SETUP_H
#define RUGA_HOST_SETUP_H

#include "ruga/core/enum.h"
#include "ruga/deform/strain.h"
#include "ruga/host/binding.h"
#include "ruga/host/parameters.h"

// noise_space: 0 rest, 1 uv; an unknown name is an error naming the shader, and "rest" is used.
int ruga_noise_space(string shader, string name)
{
    return ruga_enum(shader, "noise_space", name, "rest", "uv", "", "", "");
}

// The point the procedural noise is evaluated at, in scene units: the rest pose in analysis space (3D), or the UV
// map scaled by uv_scale, the rest-pose length of one UV unit (uv_space: 2D, in components 0 and 1).
point ruga_noise_domain(ruga_binding bind, int uv_space, float uv_scale)
{
    return uv_space != 0 ? point(bind.uv[0] * uv_scale, bind.uv[1] * uv_scale, 0) : bind.p_rest;
}

// The binding of RUGA_GEOMETRY_PARAMETERS (binding.h): parse the two enums (errors name the shader), bind,
// and warn once (OSL drops repeats of an identical message) when the UV map falls back to u, v or no rest
// pose is found; warn_rest = 0 skips the latter, and no_rest says what the shader does without one.
ruga_binding ruga_shader_bind(string shader, ruga_geometry_inputs g, int warn_rest, string no_rest)
{
#ifndef RUGA_GLSL
    // the space names are the options themselves
    string space = ruga_enum(shader, "pref_space", g.pref_space, "object", "world", "common", "", "") ? g.pref_space
                                                                                                      : "object";
#else
    string space = g.pref_space;  // GLSL: an option index, and both poses are in object space (glsl/binding.h)
#endif
    int uv_mode = ruga_enum(shader, "uv_source", g.uv_source, "auto", "st", "primvar", "uv", "");  // RUGA_UV_*
    ruga_binding bind = ruga_bind(P, g.Pref, space, g.st, uv_mode);
    if (uv_mode == RUGA_UV_AUTO && bind.uv_source == RUGA_UV_UV)
        warning("%s: no UV map: the UV (st) parameter is not bound and no st or uv primvar was found; using the "
                "renderer's u, v", shader);
    if (warn_rest != 0 && bind.rest_source == RUGA_REST_NONE)
        warning("%s: no rest pose: the Rest Position (Pref) parameter is not bound and no Pref, __Pref, pref or "
                "rest_position attribute was found; %s", shader, no_rest);
    return bind;
}

// The deformation analysis (strain.h) from the strain source of RUGA_STRAIN_SOURCE_PARAMETERS: the host's
// per-vertex Green-Lagrange tensor when it is bound (auto) or asked for (vertex) and usable, else the Jacobians
// of P and the rest pose. vertex: 1 when the per-vertex tensor was used (the shaders' strain_binding). Asked for
// but unusable (unbound, not finite, I + 2E not positive definite on the surface), it warns, naming the shader.
ruga_deformation ruga_shader_strain(string shader, ruga_binding bind, point uvp, ruga_strain_source_inputs s,
                                    int model, int measure, output int vertex)
{
    int source = ruga_enum(shader, "strain_source", s.strain_source, "auto", "derivatives", "vertex", "", "");
    vertex = int(source != RUGA_STRAIN_DERIVATIVES && bind.rest_source != RUGA_REST_NONE &&
                 ruga_strain_bound(s.strain_diag, s.strain_offdiag) != 0);
    ruga_deformation d;
    if (vertex != 0) {
        d = ruga_deformation_analysis_green(bind.p_def, bind.p_rest, uvp, s.strain_diag, s.strain_offdiag, model,
                                            measure);
        vertex = d.valid;
    }
    if (vertex == 0) {
        d = ruga_deformation_analysis(bind.p_def, bind.p_rest, uvp, model, measure);
        if (source == RUGA_STRAIN_VERTEX)
            warning("%s: strain_source is vertex but no usable per-vertex strain is bound (Strain Diagonal and "
                    "Off-Diagonal from the strain_diag and strain_offdiag primvars, finite, with I + 2E positive "
                    "definite); strain from the derivatives", shader);
    }
    return d;
}

#endif  // RUGA_HOST_SETUP_H
