// SPDX-License-Identifier: BSD-3-Clause
// Copyright Contributors to the Ruga Project.
//
// What the shaders share at their interface: the parameter and output blocks they declare alike (in the style of
// appleseed's MAYA_*_PARAMETERS blocks: one definition, expanded into each shader's parameter list, so the oslquery
// interface, the MaterialX nodedefs, the USD materials and the add-on all see one text), and the structs the
// bodies take them in. The blocks carry no // comments (a line comment would end the macro): the help strings
// document them.
//
// A body (include/ruga/body/<shader>.h) is a function <shader>_shade(inputs, outputs) of two structs that group
// its parameters by what they are; RUGA_<SHADER>_SHADE() fills the inputs from the parameters in scope, by name,
// calls it and writes the outputs back. shaders/<shader>.osl and the MaterialX genosl wrapper
// (tools/rugakit/emit/mtlx.py) both expand it where they declare the parameters, so no argument order is kept by
// hand. tests/tools/test_osl_bodies.py checks each gathering against the compiled interface.

#ifndef RUGA_HOST_PARAMETERS_H
#define RUGA_HOST_PARAMETERS_H

// RUGA_IN(S, N): the parameter N into the field N of struct S; RUGA_OUT(S, N): the field N of S into the output N.
// The field and the parameter are one token, so no value can reach another field.
#define RUGA_IN(S, N) S.N = N;
#define RUGA_OUT(S, N) N = S.N;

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

// RUGA_GEOMETRY_PARAMETERS as a body takes them.
struct ruga_geometry_inputs {
    point Pref;
    point st;
    string pref_space;
    string uv_source;
};

#define RUGA_GEOMETRY_IN(S) RUGA_IN(S, Pref) RUGA_IN(S, st) RUGA_IN(S, pref_space) RUGA_IN(S, uv_source)

// RUGA_STRAIN_SOURCE_PARAMETERS as a body takes them.
struct ruga_strain_source_inputs {
    string strain_source;
    vector strain_diag;
    vector strain_offdiag;
};

#define RUGA_STRAIN_SOURCE_IN(S) RUGA_IN(S, strain_source) RUGA_IN(S, strain_diag) RUGA_IN(S, strain_offdiag)

// RUGA_NOISE_SPACE_PARAMETERS as a body takes them.
struct ruga_noise_space_inputs {
    string noise_space;
    float uv_scale;
};

#define RUGA_NOISE_SPACE_IN(S) RUGA_IN(S, noise_space) RUGA_IN(S, uv_scale)

// The layer below (RUGA_LAYER_PARAMETERS, or parameters of the same names): its height and st gradient, whether the
// gradient is connected (the wrapper's int base_gradient_connected: isconnected(base_gradient) in the .osl), and
// the specular roughness of the smooth surface.
struct ruga_layer_inputs {
    float base_height;
    vector base_gradient;
    int base_gradient_connected;
    float base_roughness;
};

#define RUGA_LAYER_IN(S) \
    RUGA_IN(S, base_height) RUGA_IN(S, base_gradient) RUGA_IN(S, base_gradient_connected) RUGA_IN(S, base_roughness)

// What every layer outputs: its height (the layer below's included), that height's st gradient for the layer
// above, and the shading it implies (shading/layer.h writes all but the height; RUGA_ANISOTROPY_OUTPUTS).
struct ruga_layer_outputs {
    float height;
    vector height_gradient;
    normal bump_normal;
    float roughness;
    float anisotropy;
    vector aniso_direction;
    normal specular_normal;
};

#define RUGA_LAYER_OUT(S) \
    RUGA_OUT(S, height) RUGA_OUT(S, height_gradient) RUGA_OUT(S, bump_normal) RUGA_OUT(S, roughness) \
    RUGA_OUT(S, anisotropy) RUGA_OUT(S, aniso_direction) RUGA_OUT(S, specular_normal)

// RUGA_BINDING_OUTPUTS.
struct ruga_binding_outputs {
    float rest_binding;
    float uv_binding;
};

#define RUGA_BINDING_OUT(S) RUGA_OUT(S, rest_binding) RUGA_OUT(S, uv_binding)

#endif  // RUGA_HOST_PARAMETERS_H
