// SPDX-License-Identifier: BSD-3-Clause
// Copyright Contributors to the Ruga Project.
//
// What both shaders share: the parameter and output blocks they declare alike (in the style of appleseed's
// MAYA_*_PARAMETERS blocks: one definition, expanded into each shader's parameter list, so the oslquery
// interface, the MaterialX nodedefs, the USD materials and the add-on all see one text), the noise-space
// enum and the binding step with its warnings. The shader bodies (ruga/shaders/wrinkles.h,
// ruga/shaders/microstructure.h) are functions of their inputs and outputs; shaders/*.osl and the generated
// MaterialX genosl functions (tools/rugakit/emit/mtlx.py) are thin wrappers that declare the parameters and call
// them. The blocks carry no // comments (a line comment would end the macro): the help strings document them.

#ifndef RUGA_SHADERS_COMMON_H
#define RUGA_SHADERS_COMMON_H

#include "ruga/deform/binding.h"
#include "ruga/deform/strain.h"
#include "ruga/util/enum.h"

// Rest pose, UV map and their spaces (binding.h): the first four parameters of every Ruga shader.
#define RUGA_GEOMETRY_PARAMETERS \
    point Pref = point(0) \
        [[ int lockgeom = 0, string label = "Rest Position", string page = "Geometry", \
           string help = "Rest pose, bound or connected (RenderMan __Pref, USD pref, Blender rest_position, Arnold " \
                         "user data). Unbound, the shader looks up Pref, __Pref, pref and rest_position itself " \
                         "(output rest_binding says which); with none, no strain and a warning.", \
           string widget = "number" ]], \
    point st = point(0) \
        [[ int lockgeom = 0, string label = "UV", string page = "Geometry", \
           string help = "The UV map (components 0 and 1): bind the mesh's st / UV primvar. Unbound, see UV Source.", \
           string widget = "number" ]], \
    string pref_space = "object" \
        [[ string label = "Rest Space", string page = "Geometry", \
           string help = "Space the rest pose is given in. P and the rest pose are compared in object space, so " \
                         "moving, rotating or scaling the object is no strain. object: as authored (USD primvars, " \
                         "Blender attributes, Arnold user data); world/common: already transformed to world space.", \
           string widget = "popup", string options = "object|world|common", int connectable = 0 ]], \
    string uv_source = "auto" \
        [[ string label = "UV Source", string page = "Geometry", \
           string help = "Where the UV map comes from. st: the UV parameter; primvar: the st or uv primvar " \
                         "(a point or two floats); uv: the renderer's u, v (Arnold's UV set); auto: the UV " \
                         "parameter when it is bound, else the primvar, else u, v.", \
           string widget = "popup", string options = "auto|st|primvar|uv", int connectable = 0 ]]

// Where the procedural noise lives: the rest pose (3D) or the UV map (2D). PAGE: the parameters' page.
#define RUGA_NOISE_SPACE_PARAMETERS(PAGE) \
    string noise_space = "rest" \
        [[ int connectable = 0, string label = "Noise Space", string page = PAGE, \
           string help = "rest: solid 3D noise on Pref (seamless across UV charts). uv: 2D noise on st scaled by " \
                         "UV Scale (follows the UV layout, seams at UV seams).", \
           string widget = "popup", string options = "rest|uv" ]], \
    float uv_scale = 0.1 \
        [[ string label = "UV Scale", string page = PAGE, string units = "scene units", \
           string help = "For noise_space uv: rest-pose length spanned by one UV unit.", \
           float min = 1e-6, float max = 1e6, float slidermin = 0.01, float slidermax = 2, int slider = 1, string widget = "number" ]]

// Where the strain comes from (binding.h, "Per-vertex strain"): the derivatives or the host's per-vertex
// Green-Lagrange tensor. DERIVATIVES and VERTEX: what each choice means for the shader's pattern (text
// appended to the help, may be "").
#define RUGA_STRAIN_SOURCE_PARAMETERS(DERIVATIVES, VERTEX) \
    string strain_source = "auto" \
        [[ int connectable = 0, string label = "Strain Source", string page = "Analysis", \
           string help = "Where the strain comes from. derivatives: the Jacobians of P and the rest pose (constant " \
                         "per triangle of a linear mesh" DERIVATIVES "); vertex: the host's per-vertex Green-Lagrange " \
                         "strain bound to Strain Diagonal and Off-Diagonal, interpolated across the faces" VERTEX "; " \
                         "auto: vertex when they are bound, else derivatives.", \
           string widget = "popup", string options = "auto|derivatives|vertex" ]], \
    vector strain_diag = vector(-1) \
        [[ int lockgeom = 0, string label = "Strain Diagonal", string page = "Analysis", \
           string help = "Per-vertex Green-Lagrange strain E = (F^T F - I)/2 in object space, (E_xx, E_yy, E_zz): bind " \
                         "the strain_diag primvar (tools/ruga strain authors it). (-1, -1, -1), which no strain can " \
                         "be, means unbound.", \
           float min = -1, float max = 1e6, float slidermin = -0.5, float slidermax = 1, string widget = "number" ]], \
    vector strain_offdiag = vector(0) \
        [[ int lockgeom = 0, string label = "Strain Off-Diagonal", string page = "Analysis", \
           string help = "Per-vertex Green-Lagrange strain in object space, (E_xy, E_xz, E_yz): bind the " \
                         "strain_offdiag primvar, with Strain Diagonal.", \
           float min = -1e6, float max = 1e6, float slidermin = -1, float slidermax = 1, string widget = "number" ]]

// The layer below: its height and parameter-space gradient, added to this shader's. ADDED: what it is added to.
#define RUGA_LAYER_PARAMETERS(ADDED) \
    float base_height = 0 \
        [[ string label = "Base Height", string page = "Layering", \
           string help = "Another displacement source (scene units) added to " ADDED "; its derivatives " \
                         "enter the bumped normal.", \
           float min = -1e9, float max = 1e9, float slidermin = -0.001, float slidermax = 0.001, int slider = 1, string widget = "number" ]], \
    vector base_gradient = 0 \
        [[ string label = "Base Gradient", string page = "Layering", \
           string help = "Parameter-space derivatives (d/ds, d/dt) of base_height, from a layer that outputs them. " \
                         "Connected, the bump uses them instead of differentiating base_height.", \
           float min = -1e9, float max = 1e9, float slidermin = -1, float slidermax = 1, int slider = 1, string widget = "number" ]]

// The specular outputs after roughness (bump-to-roughness, docs/b2r.md).
#define RUGA_ANISOTROPY_OUTPUTS \
    output float anisotropy = 0 \
        [[ string label = "Anisotropy", float min = 0, float max = 1, \
           string help = "1 - alpha_v/alpha_u in [0, 1) of the unresolved slopes (docs/b2r.md for each renderer's " \
                         "convention)." ]], \
    output vector aniso_direction = vector(1, 0, 0) \
        [[ string label = "Anisotropy Direction", \
           string help = "Unit tangent of the larger roughness alpha_u (Principled Tangent, PxrSurface " \
                         "Anisotropy Direction)." ]], \
    output normal specular_normal = N \
        [[ string label = "Specular Normal", string help = "Normal for the specular lobe: the bumped normal." ]]

// Which rest pose and UV map the binding found: the last two outputs of every Ruga shader.
#define RUGA_BINDING_OUTPUTS \
    output float rest_binding = 0 \
        [[ string label = "Rest Binding", float min = 0, float max = 5, \
           string help = "Which rest pose was found: 0 none (no strain, a warning), 1 the Rest Position parameter, " \
                         "2 attribute Pref, 3 __Pref, 4 pref, 5 rest_position." ]], \
    output float uv_binding = 0 \
        [[ string label = "UV Binding", float min = 1, float max = 3, \
           string help = "Which UV map was used: 1 the UV parameter, 2 the st / uv primvar, 3 the renderer's u, v." ]]

// noise_space: 0 rest, 1 uv; an unknown name is an error naming the shader, and "rest" is used.
int ruga_noise_space(string shader, string name)
{
    return ruga_enum(shader, "noise_space", name, "rest", "uv", "", "", "");
}

// The binding of RUGA_GEOMETRY_PARAMETERS (binding.h): parse the two enums (errors name the shader), bind,
// and warn once (OSL drops repeats of an identical message) when the UV map falls back to u, v or no rest
// pose is found; warn_rest = 0 skips the latter, and no_rest says what the shader does without one.
ruga_binding ruga_shader_bind(string shader, point Pref, point st, string pref_space, string uv_source,
                              int warn_rest, string no_rest)
{
    // the space names are the options themselves
    string space = ruga_enum(shader, "pref_space", pref_space, "object", "world", "common", "", "") ? pref_space : "object";
    int uv_mode = ruga_enum(shader, "uv_source", uv_source, "auto", "st", "primvar", "uv", "");  // RUGA_UV_*
    ruga_binding bind = ruga_bind(P, Pref, space, st, uv_mode);
    if (uv_mode == RUGA_UV_AUTO && bind.uv_source == RUGA_UV_UV)
        warning("%s: no UV map: the UV (st) parameter is not bound and no st or uv primvar was found; using the "
                "renderer's u, v", shader);
    if (warn_rest && bind.rest_source == RUGA_REST_NONE)
        warning("%s: no rest pose: the Rest Position (Pref) parameter is not bound and no Pref, __Pref, pref or "
                "rest_position attribute was found; %s", shader, no_rest);
    return bind;
}

// The deformation analysis (strain.h) from the strain source of RUGA_STRAIN_SOURCE_PARAMETERS: the host's
// per-vertex Green-Lagrange tensor when it is bound (auto) or asked for (vertex) and usable, else the Jacobians
// of P and the rest pose. vertex: 1 when the per-vertex tensor was used (the shaders' strain_binding). Asked for
// but unusable (unbound, not finite, I + 2E not positive definite on the surface), it warns, naming the shader.
ruga_deformation ruga_shader_strain(string shader, ruga_binding bind, point uvp, string strain_source,
                                    vector strain_diag, vector strain_offdiag, int model, int measure,
                                    output int vertex)
{
    int source = ruga_enum(shader, "strain_source", strain_source, "auto", "derivatives", "vertex", "", "");
    vertex = source != RUGA_STRAIN_DERIVATIVES && bind.rest_source != RUGA_REST_NONE &&
             ruga_strain_bound(strain_diag, strain_offdiag);
    ruga_deformation d;
    if (vertex) {
        d = ruga_deformation_analysis_green(bind.p_def, bind.p_rest, uvp, strain_diag, strain_offdiag, model, measure);
        vertex = d.valid;
    }
    if (!vertex) {
        d = ruga_deformation_analysis(bind.p_def, bind.p_rest, uvp, model, measure);
        if (source == RUGA_STRAIN_VERTEX)
            warning("%s: strain_source is vertex but no usable per-vertex strain is bound (Strain Diagonal and "
                    "Off-Diagonal from the strain_diag and strain_offdiag primvars, finite, with I + 2E positive "
                    "definite); strain from the derivatives", shader);
    }
    return d;
}

#endif  // RUGA_SHADERS_COMMON_H
