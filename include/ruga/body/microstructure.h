// SPDX-License-Identifier: BSD-3-Clause
// Copyright Contributors to the Ruga Project.
//
// The body of ruga_microstructure: the static microstructure under the dynamic wrinkles (skin furrows and
// pores, leather grain, rubber stipple) of "Enhancing Mesh Deformation Realism for Synthesizing Wrinkles"
// (SIGGRAPH Asia 2024 Technical Communication): a cell pattern from the differences of the four nearest
// Worley distances, each through a step s(sigma_t, x) (Eq. 6), times a smoothstep contrast S1 of an
// anisotropic Gabor noise (Eq. 7):
//     d2d1 = s(sigma_t, f2 - f1),  d1d0 = s(sigma_t, f1 - f0),  d3d1 = s(sigma_t, f3 - f1)      (Eq. 6)
//     eta = S1 d2d1 d1d0 d3d1                                                                   (Eq. 7)
// Ruga's reading and additions, each documented where it is computed:
//  - S1 = smoothstep(eps_l, eps_u, 1/2 + tau_s xi_g): xi_g has unit variance, so tau_s is the contrast
//    (standard deviation) of the signal the window [eps_l, eps_u] cuts.
//  - s is antialiased (include/ruga/filter/aastep.h) and, once the footprint spans cells, faded to the
//    pattern's known mean (include/ruga/noise/worley.h); S1 is filtered through the Gabor filter gain.
//  - Multifractal: octaves of the cell pattern at lacunarity^k the density, combined as a multiplicative
//    cascade C = prod_k (1 - gain^k (1 - cells_k)): finer, shallower furrows cut into the plateaus. By default
//    (fine_furrows edges) the finer octaves are skin's secondary furrows, which subdivide the primary lines'
//    polygons into plateaus: the cells' edges alone, cells_k = d1d0 (a search for f0 and f1 only, about half an
//    octave's cost); fine_furrows cells draws them as the first.
//  - The domain is distorted by a vector fBm; pores are pits within pore_radius of octave 0's feature points
//    (inside the plateaus), or where f2 - f0 < pore_radius (at the junctions, where three cells meet).
//  - height = base_height + micro_height, micro_height = A (eta - 1) - pore_depth pore: plateaus at 0,
//    furrows down to -A, with A lowered where the wrinkles fold the skin (wrinkle_flattening).
//  - The furrows answer to the strain across them (include/ruga/deform/furrows.h, Nagano et al. 2015): deeper
//    and narrower under compression, shallower and wider under stretch, and the unresolved slopes with them.
// f3 - f1 >= f2 - f1 always, so d3d1 >= d2d1 and, with hard steps, d3d1 changes nothing; with the antialiased
// steps it deepens the junctions where three distances meet. It is kept as the paper writes it.
//
// ruga_microstructure_shade() takes the shader's inputs and outputs in the structs below, whose fields carry the
// parameters' names (shaders/ruga_microstructure.osl documents each), and writes every output.
// RUGA_MICROSTRUCTURE_SHADE() calls it from the parameters in scope (host/parameters.h). In GLSL, which has no file
// names, the baked height arrives as the host's two textures of it (RUGA_HEIGHT_MAP_TEXTURE_PARAMS: one tile, no
// UDIM) with its channel count (RUGA_HEIGHT_MAP_HOST_IN; tools/rugakit/contract/realtime.py, HOST_INPUTS).

#ifndef RUGA_BODY_MICROSTRUCTURE_H
#define RUGA_BODY_MICROSTRUCTURE_H

#include "ruga/deform/furrows.h"
#include "ruga/deform/metric.h"
#include "ruga/filter/aastep.h"
#include "ruga/filter/footprint.h"
#include "ruga/host/parameters.h"
#include "ruga/host/setup.h"
#include "ruga/noise/fbm.h"
#include "ruga/noise/gabor.h"
#include "ruga/noise/micro.h"
#include "ruga/noise/worley.h"
#include "ruga/shading/b2r.h"
#include "ruga/shading/bump.h"
#include "ruga/shading/layer.h"
#include "ruga/shading/maps.h"

// The cell pattern of Eq. 6 and its octaves (pages Cells, Cells.Multifractal; the noise space is
// ruga_noise_space_inputs).
struct ruga_microstructure_cell_inputs {
    float cell_density;
    float jitter;
    string metric;
    float exponent;
    float sigma_t;
    float furrow_profile;
    string furrow_shape;
    string furrow_measure;
    float cell_anisotropy;
    int cell_octaves;
    float cell_lacunarity;
    float cell_gain;
    float cell_width_gain;
    string fine_furrows;
    int seed;
};

// The domain distortion (page Cells.Distortion).
struct ruga_microstructure_distortion_inputs {
    float distortion;
    float distortion_scale;
    int distortion_octaves;
    float distortion_lacunarity;
    float distortion_gain;
};

// S1 of Eq. 7 (page Contrast).
struct ruga_microstructure_contrast_inputs {
    float tau_s;
    float eps_l;
    float eps_u;
    float gabor_frequency;
    float gabor_bandwidth;
    int gabor_impulses;
    vector direction;
    vector compression_dir;
};

// The pores (page Pores).
struct ruga_microstructure_pore_inputs {
    float pore_radius;
    float pore_depth;
    string pore_placement;
};

// The furrows' strain response (page Strain; the strain source is ruga_strain_source_inputs).
struct ruga_microstructure_response_inputs {
    int strain_response;
    float furrow_strain_gain;
    float stretch;       // the linked strain (page Strain.Linked): a ruga_wrinkles layer's analysis
    float compression;
    vector stretch_dir;
};

// The relief: its depth, what the wrinkles below hand it, and a baked height (pages Layering, Layering.Baked).
struct ruga_microstructure_relief_inputs {
    float micro_amplitude;
    float wrinkle_amount;
    float wrinkle_flattening;
    vector slope_covariance;
    string height_map;
    float height_map_scale;
#ifdef RUGA_GLSL  // what OSL asks the texture system, from the host (contract.realtime.HOST_INPUTS)
    int height_map_channels;  // the bound map's channel count, 0 for none
#endif
};

// The baked height's real-time inputs: its channel count into the relief inputs, and its textures (GLSL samplers,
// the host's inputs height_map_image and height_map_image2) as trailing arguments and their declarations among a
// function's parameters; nothing in OSL, which looks the map up by name.
#ifdef RUGA_GLSL
#define RUGA_HEIGHT_MAP_HOST_IN(S) RUGA_IN(S, height_map_channels)
#define RUGA_HEIGHT_MAP_TEXTURES , height_map_image, height_map_image2
#define RUGA_HEIGHT_MAP_TEXTURE_PARAMS , sampler2D height_map_image, sampler2D height_map_image2
#else
#define RUGA_HEIGHT_MAP_HOST_IN(S)
#define RUGA_HEIGHT_MAP_TEXTURES
#define RUGA_HEIGHT_MAP_TEXTURE_PARAMS
#endif

struct ruga_microstructure_inputs {
    ruga_geometry_inputs geometry;
    ruga_microstructure_cell_inputs cells;
    ruga_noise_space_inputs space;
    ruga_microstructure_distortion_inputs distortion;
    ruga_microstructure_contrast_inputs contrast;
    ruga_microstructure_pore_inputs pores;
    ruga_microstructure_response_inputs response;
    ruga_strain_source_inputs strain;
    ruga_microstructure_relief_inputs relief;
    ruga_layer_inputs layer;
    float filter_width;  // page Filtering
};

struct ruga_microstructure_outputs {
    ruga_layer_outputs layer;
    float micro_height;
    float cells;
    ruga_binding_outputs binding;
};

// What every octave of the cascade shares: the warped domain point (cells) and its screen derivatives, the
// footprint in cells, the codes of the metric, measure and pore placement, and the first octave's anisotropy and
// pores (ruga_microstructure_shade).
struct ruga_micro_octave_setup {
    point q;
    vector dqx;
    vector dqy;
    float footprint;
    float fw;
    int dims;
    int metric;
    int measure;
    int shape;
    int junctions;
    float lacunarity;
    float width_gain;
    float profile;
    float kappa_ref;
    float rc;
    float soft_pore;
    int pores;  // 1 when the pores have a depth
    float shrink;
    vector adir;
    int fine_edges;  // 1: the octaves past the first draw their cells' edges alone (fine_furrows edges)
};

// The cascade's running state: the product C of the octaves' masks and the pores (with their analytic screen
// derivatives), the next octave's scale, depth and furrow width, the unresolved slope variance, and the furrows'
// weighted depth factors (for D_eff - 1, furrows.h).
struct ruga_micro_cascade {
    float C;
    vector dC;
    float pore;
    vector dpore;
    float scale;
    float depth;
    float sig_k;
    float soft_k;
    float unresolved;    // sum over octaves of (depth * scale)^2 x the share of their slopes the pixel loses
    float plateau_mean;  // the last octave's, shared while the widths are (-1: none yet)
    float wdepth;
    float wsum;
};

// Octave k of Eq. 6's cascade at cs.scale the density, multiplied into cs.C. It fades to its mean plateau share
// once the footprint spans its cells (ruga_worley_plateau_mean), and is not evaluated at all when fully faded. Its
// furrows are sigma_t x cell_width_gain^k wide in its own cells.
void ruga_micro_octave(int k, ruga_micro_octave_setup os, ruga_microstructure_cell_inputs cl,
                       ruga_furrow_strain fs, output ruga_micro_cascade cs)
{
    int seed_k = ruga_hash(cl.seed, k);
    int edges = int(k > 0 && os.fine_edges != 0);  // the cells' edges alone (Finer Octaves)
    float fade = os.fw > 0.0 ? ruga_fade_to_mean(os.footprint * cs.scale, 1.0, RUGA_MICRO_FADE_LO, RUGA_MICRO_FADE_HI)
                             : 0.0;
    float local = 1.0, f0 = 1e30, wd = 0.0, ws = 0.0;
    vector dlocal = vector(0), df0 = vector(0);
    if (fade < 1.0) {
        point qk = os.q * cs.scale;
        vector dxk = os.dqx * cs.scale, dyk = os.dqy * cs.scale;
        ruga_furrow_strain fsk = fs;
        if (k == 0 && os.shrink > 0.0) {
            qk -= os.shrink * dot(vector(qk), os.adir) * os.adir;
            dxk -= os.shrink * dot(dxk, os.adir) * os.adir;
            dyk -= os.shrink * dot(dyk, os.adir) * os.adir;
            fsk.a1 -= os.shrink * dot(fsk.a1, os.adir) * os.adir;
            fsk.a2 -= os.shrink * dot(fsk.a2, os.adir) * os.adir;
        }
        local = ruga_micro_cells(qk, dxk, dyk, os.dims, cl.jitter, os.metric, cl.exponent, seed_k, cs.sig_k,
                                 cs.soft_k, os.shape, os.fw, os.measure, edges, int(k == 0 && os.junctions != 0), fsk,
                                 dlocal, f0, df0, wd, ws);
        float wk = cs.depth * (1.0 - fade);
        cs.wdepth += wk * wd;
        cs.wsum += wk * ws;
    }
    if (fade > 0.0 && (cs.plateau_mean < 0.0 || os.width_gain != 1.0 || k == 1)) {  // shared while widths and kinds are
        if (edges != 0)
            cs.plateau_mean = ruga_micro_edge_mean(cs.sig_k, cl.jitter, os.metric, cl.exponent, os.dims, os.measure);
        else
            cs.plateau_mean = ruga_worley_plateau_mean(os.measure == RUGA_FURROW_DISTANCE ?
                                                       ruga_micro_distance_threshold(cs.sig_k, cl.jitter, os.dims)
                                                       : cs.sig_k, cl.jitter, os.metric, cl.exponent, os.dims);
    }
    float mean = fade > 0.0 ? cs.plateau_mean : 1.0;
    if (fs.on != 0)  // the faded share of the deficit answers to no strain (its mean is kept: furrows.h)
        cs.wsum += cs.depth * fade * (1.0 - mean);
    float c = mix(local, mean, fade);
    float factor = 1.0 - cs.depth * (1.0 - c);
    cs.dC = cs.dC * factor + (cs.C * cs.depth * (1.0 - fade)) * dlocal;  // product rule; fade is footprint-only
    cs.C *= factor;
    cs.unresolved += (cs.depth * cs.scale) * (cs.depth * cs.scale) * (1.0 - (1.0 - fade) * (1.0 - fade))
                   * (os.kappa_ref / max(cs.sig_k, 0.01));
    if (k == 0 && os.rc > 0.0 && os.pores != 0) {
        float local_pore = 0.0, slope = 0.0;
        if (fade < 1.0)
            local_pore = 1.0 - ruga_aastep_folded(os.rc, f0, os.fw * length(df0), os.soft_pore, os.shape, slope);
        float mean_pore = 0.0;
        if (fade > 0.0)
            mean_pore = os.junctions != 0 ? ruga_micro_junction_share(os.rc, os.soft_pore, os.shape, cl.jitter, os.dims)
                                     : ruga_micro_pore_share(os.rc, os.soft_pore, os.shape, os.metric,
                                                             cl.exponent, os.dims);
        cs.pore = mix(local_pore, mean_pore, fade);
        cs.dpore = (-(1.0 - fade) * slope) * df0;
    }
    cs.scale *= os.lacunarity;
    cs.depth *= clamp(cl.cell_gain, 0.0, 1.0);
    cs.sig_k *= os.width_gain;
    cs.soft_k = 2.0 * cs.sig_k * os.profile;
}

void ruga_microstructure_shade(ruga_microstructure_inputs in, output ruga_microstructure_outputs out
                               RUGA_HEIGHT_MAP_TEXTURE_PARAMS)
{
    ruga_microstructure_cell_inputs cl = in.cells;
    ruga_microstructure_distortion_inputs dis = in.distortion;
    ruga_microstructure_contrast_inputs con = in.contrast;
    ruga_microstructure_pore_inputs po = in.pores;
    ruga_microstructure_relief_inputs rel = in.relief;
    int metric_id = ruga_enum("ruga_microstructure", "metric", cl.metric, "euclidean", "squared", "manhattan",
                              "chebyshev", "minkowski");  // RUGA_METRIC_*
    int measure = ruga_enum("ruga_microstructure", "furrow_measure", cl.furrow_measure, "difference", "distance", "",
                            "", "");  // RUGA_FURROW_*
    int shape = ruga_enum("ruga_microstructure", "furrow_shape", cl.furrow_shape, "V", "U", "", "", "");  // RUGA_RAMP_*
    int junctions = ruga_enum("ruga_microstructure", "pore_placement", po.pore_placement, "plateaus", "junctions", "",
                              "", "");
    int uv_space = ruga_noise_space("ruga_microstructure", in.space.noise_space);
    int dims = uv_space != 0 ? 2 : 3;
    // Binding (binding.h): without a rest pose the pattern sits on P in object space (it slides where the
    // surface deforms) and a warning says so.
    ruga_binding bind = ruga_shader_bind("ruga_microstructure", in.geometry, int(uv_space == 0),
                                         "the pattern follows P in object space");
    out.binding.rest_binding = bind.rest_source;
    out.binding.uv_binding = bind.uv_source;
    point uvp = bind.uv, rest = bind.p_rest;
    float fw = max(in.filter_width, 0.0);

    // The strain response (furrows.h): the deformation analysis of ruga_wrinkles (strain.h; the host's
    // per-vertex tensor when bound), read only when the response is on and a rest pose was found; or, linked, a
    // ruga_wrinkles layer's own, which the network hands over instead of this layer repeating it.
    vector dPref_ds, dPref_dt;  // the rest Jacobian: the contrast's direction, the b2r pullback, the linked strain
    int have_rest = ruga_jacobian(rest, uvp, dPref_ds, dPref_dt);
    ruga_furrow_strain fs = ruga_furrow_none();
    if (in.response.strain_response != 0 && bind.rest_source != RUGA_REST_NONE) {
        ruga_deformation d;
        vector sdir = in.response.stretch_dir;
        if (dot(sdir, sdir) > 0.0) {
            d = ruga_deformation_linked(in.response.stretch, in.response.compression, sdir, con.compression_dir,
                                        dPref_ds, dPref_dt);
            d.valid = int(d.valid != 0 && have_rest != 0);
        } else {
            int vertex;
            d = ruga_shader_strain("ruga_microstructure", bind, uvp, in.strain, RUGA_MODEL_INTRINSIC,
                                   RUGA_MEASURE_CAUCHY_GREEN, vertex);
        }
        fs = ruga_furrow_setup(in.response.strain_response, in.response.furrow_strain_gain, d, uv_space);
    }

    // The pattern's domain in scene units (rest pose, or st scaled), and in cells.
    point base = ruga_noise_domain(bind, uv_space, in.space.uv_scale);
    float density = clamp(cl.cell_density, 1e-6, 1e7);
    point q = base * density;
    vector dqx = Dx(q), dqy = Dy(q);
    float footprint = fw * max(length(dqx), length(dqy));  // pixel width along its long axis, in cells
    if (!isfinite(footprint))
        footprint = 0.0;

    // Domain distortion (vector fBm in cells), its octaves filtered by the footprint, and the distorted domain's
    // screen derivatives: OSL differentiates the fBm; GLSL's Dx and Dy would difference it across the pixel quad,
    // so there the fBm's derivatives are taken along Dx(q) and Dy(q) (ruga_fbm_derivative).
    point qd = q;
    vector dqdx = dqx, dqdy = dqy;
    if (dis.distortion > 0.0 && dis.distortion_octaves > 0) {
        float ds = max(dis.distortion_scale, 1e-3);
        float var = RUGA_BOX_VARIANCE * (footprint * ds) * (footprint * ds);
        qd = q + dis.distortion * ruga_fbm(q * ds, dims, dis.distortion_octaves, dis.distortion_lacunarity,
                                           dis.distortion_gain, cl.seed, var);
#ifdef RUGA_GLSL
        dqdx = dqx + dis.distortion * ruga_fbm_derivative(q * ds, dqx * ds, dims, dis.distortion_octaves,
                                                          dis.distortion_lacunarity, dis.distortion_gain, cl.seed,
                                                          var);
        dqdy = dqy + dis.distortion * ruga_fbm_derivative(q * ds, dqy * ds, dims, dis.distortion_octaves,
                                                          dis.distortion_lacunarity, dis.distortion_gain, cl.seed,
                                                          var);
#else
        dqdx = Dx(qd);
        dqdy = Dy(qd);
#endif
    }

    // Eq. 6 per octave, in a multiplicative cascade (ruga_micro_octave), one call per octave.
    ruga_micro_octave_setup os;
    os.q = qd;
    os.dqx = dqdx;
    os.dqy = dqdy;
    os.footprint = footprint;
    os.fw = fw;
    os.dims = dims;
    os.metric = metric_id;
    os.measure = measure;
    os.shape = shape;
    os.junctions = junctions;
    os.lacunarity = max(cl.cell_lacunarity, 1.0);
    os.width_gain = clamp(cl.cell_width_gain, 0.1, 10.0);
    os.profile = clamp(cl.furrow_profile, 0.0, 1.0);
    float sig = max(cl.sigma_t, 0.0);
    os.kappa_ref = max(sig, 0.01);  // the b2r's 1/sigma_t (below), per octave relative to the first
    os.rc = max(po.pore_radius, 0.0) * density;  // pore radius in cells, as a metric value
    if (metric_id == RUGA_METRIC_SQUARED)
        os.rc *= os.rc;
    os.soft_pore = 2.0 * os.rc * os.profile;
    os.pores = int(po.pore_depth > 0.0);
    os.fine_edges = int(ruga_enum("ruga_microstructure", "fine_furrows", cl.fine_furrows, "edges", "cells", "", "",
                                  "") == 0);

    // The primary lines along the region's: the first octave's domain compressed along Direction by
    // 1/cell_anisotropy, a constant linear map M = I - (1 - 1/a) d d^T, so its cells (and the pores in them) are
    // drawn out along d; M is symmetric, so a furrow's normal n in that domain is M n outside it, and the
    // strain response's frame is taken through M (furrows.h: n.a = n.(M a) there).
    os.shrink = 1.0 - 1.0 / clamp(cl.cell_anisotropy, 1.0, 8.0);
    os.adir = uv_space != 0 ? vector(con.direction[0], con.direction[1], 0) : con.direction;
    float alen = length(os.adir);
    if (os.shrink > 0.0 && alen > 0.0 && isfinite(alen))
        os.adir /= alen;
    else
        os.shrink = 0.0;

    ruga_micro_cascade cs;
    cs.C = 1.0;
    cs.dC = vector(0);
    cs.pore = 0.0;
    cs.dpore = vector(0);
    cs.scale = 1.0;
    cs.depth = 1.0;
    cs.sig_k = sig;
    cs.soft_k = 2.0 * sig * os.profile;
    cs.unresolved = 0.0;
    cs.plateau_mean = -1.0;
    cs.wdepth = 0.0;
    cs.wsum = 0.0;
    // The first octave written out, the others looped: its index is then a constant, so what depends only on
    // parameters folds to a constant per material and its own terms (the anisotropy, the pores) are not in the
    // finer octaves' code; one looped copy for those keeps the shader small where nothing folds (every input
    // connected), which a copy per octave would not.
    int octaves = clamp(cl.cell_octaves, 1, RUGA_MICRO_MAX_OCTAVES);
    ruga_micro_octave(0, os, cl, fs, cs);
    for (int k = 1; k < octaves; k++)
        ruga_micro_octave(k, os, cl, fs, cs);
    float C = cs.C, pore = cs.pore, unresolved = cs.unresolved, wdepth = cs.wdepth, wsum = cs.wsum;
    vector dC = cs.dC, dpore = cs.dpore;
    float kappa_ref = os.kappa_ref;

    // S1 of Eq. 7: the contrast window on the anisotropic Gabor noise, oriented by the compression direction
    // when one is connected, else by Direction, projected onto the rest surface (3D) or given in st (uv).
    float S1_slope;
    float S1 = ruga_micro_contrast(0.0, 1.0, 0.0, con.eps_l, con.eps_u, S1_slope);  // tau_s = 0: constant
    vector dS1 = vector(0);
    if (con.tau_s != 0.0) {
        int connected = int(dot(con.compression_dir, con.compression_dir) > 0.0);
        vector d = connected != 0 ? con.compression_dir : con.direction;
        if (uv_space != 0) {
            if (connected != 0 && have_rest != 0) {  // rest-space direction -> st: least squares through the Jacobian
                ruga_sym2 g = ruga_first_fundamental_form(dPref_ds, dPref_dt);
                ruga_sym2 gi = ruga_inverse(g);
                float a = dot(d, dPref_ds), b = dot(d, dPref_dt);
                d = vector(gi.a * a + gi.b * b, gi.b * a + gi.c * b, 0);
            }
            d = vector(d[0], d[1], 0);
        } else if (have_rest != 0) {
            vector n = ruga_jacobian_normal(dPref_ds, dPref_dt);
            d -= dot(d, n) * n;
        }
        float dl = length(d);
        if (dl > 1e-12 && isfinite(dl))
            d /= dl;
        else if (uv_space == 0 && have_rest != 0)
            d = normalize(dPref_ds);
        else
            d = vector(1, 0, 0);
        float f = clamp(con.gabor_frequency, 1e-3, 1e6);
        float g = 1.0;
        if (fw > 0.0)
            g = ruga_filter_gain(ruga_footprint_variance(Dx(base), Dy(base), d, fw), f);
        float xi = 0.0;
        vector grad = vector(0);  // d xi / d base, analytic (the Gabor noise returns it)
        if (g > 1e-3) {  // below, the footprint sees only the mean of S1
            int gseed = ruga_hash(cl.seed, 0x6ab0);
            ruga_gabor_params gp = ruga_gabor_setup(f, con.gabor_bandwidth, float(con.gabor_impulses), gseed, dims);
            xi = uv_space != 0 ? ruga_gabor2(gp, base, d, grad) : ruga_gabor3(gp, base, d, grad);
        }
        S1 = ruga_micro_contrast(xi, g, con.tau_s, con.eps_l, con.eps_u, S1_slope);
        dS1 = S1_slope * vector(dot(grad, Dx(base)), dot(grad, Dy(base)), 0);
    }
    out.cells = S1 * C;  // Eq. 7 (with the cascade)
    vector dcells = dS1 * C + S1 * dC;
    if (wsum > RUGA_FURROW_MIN_WEIGHT) {  // the strain response deepens or flattens the furrow mask 1 - C (furrows.h)
        float extra = wdepth / wsum;
        out.cells -= extra * (1.0 - C);
        dcells += extra * dC;
    }

    // Layering: the micro relief below the plateaus, flattened where the wrinkles fold the skin (the
    // flattening varies slowly and is held constant in the derivatives).
    float keep = 1.0 - clamp(rel.wrinkle_flattening, 0.0, 1.0) * clamp(rel.wrinkle_amount, 0.0, 1.0);
    float A = max(rel.micro_amplitude, 0.0), pd = max(po.pore_depth, 0.0);
    out.micro_height = keep * (A * (out.cells - 1.0) - pd * pore);
    out.layer.height = in.layer.base_height + out.micro_height;
    vector dmicro = keep * (A * dcells - pd * dpore);  // (Dx, Dy) of micro_height

    // A baked height (maps.h: the moments of a bump-slopes texture, filtered over the footprint): its mean joins
    // the relief, its resolved slope (per UV unit) the bump, its unresolved slope covariance (per UV unit squared)
    // the bump-to-roughness below; scaled by the map's scale and flattened like the relief. OSL reads the file by
    // name; GLSL the host's textures of it, of height_map_channels channels (0: none bound).
    float map_h = 0.0, map_k = keep * rel.height_map_scale;
    vector map_slope = vector(0);
    ruga_sym2 map_cov = ruga_sym2_make(0, 0, 0);
    int have_map = 0;
#ifdef RUGA_GLSL
    int given = int(rel.height_map_channels > 0);
    int read = given != 0 ? ruga_moments_lookup(height_map_image, height_map_image2, rel.height_map_channels, uvp,
                                                map_h, map_slope, map_cov) : 0;
#else
    int given = rel.height_map != "";
    int read = given ? ruga_moments_lookup(rel.height_map, uvp, 0.0, map_h, map_slope, map_cov) : 0;
#endif
    if (given != 0) {
        have_map = int(read != 0 && isfinite(map_k));
        if (have_map != 0) {
            out.micro_height += map_k * map_h;
            out.layer.height = in.layer.base_height + out.micro_height;
        } else
            warning("ruga_microstructure: height_map \"%s\" cannot be read as a bump-slopes texture (missing, "
                    "unreadable, fewer than six channels, or its scale is not finite); no baked height",
                    rel.height_map);
    }

    // The bump from the analytic screen derivatives of micro_height, mapped to st derivatives, plus the layer
    // below's (its height_gradient when connected, else Dx/Dy of base_height), onto the deformed surface (layer.h).
    float hs, ht;
    ruga_st_derivatives(dmicro[0], dmicro[1], Dx(uvp), Dy(uvp), hs, ht);
    if (have_map != 0) {
        hs += map_k * map_slope[0];
        ht += map_k * map_slope[1];
    }
    float bs, bt;
    ruga_layer_below_gradient(in.layer, uvp, bs, bt);
    ruga_layer_frame fr = ruga_layer_bump(uvp, hs, ht, bs, bt, out.layer);

    // Bump-to-roughness (docs/b2r.md). This layer's unresolved slopes are estimated, not analytic: a cell octave of
    // relief A at cell density n has slope variance kappa (A n)^2 per axis. kappa = 22 at sigma_t = 0.05, measured on
    // a resolved 1 cm bake (V furrows, pores; np.gradient), and scales as 1/sigma_t, since furrow slopes grow as
    // 1/sigma_t while their area shrinks as sigma_t (each octave with its own sigma_t). A faded octave (fade f)
    // keeps (1 - f)^2 of its slope variance. Isotropic in the rest surface, or shaped by the strain response
    // (furrows.h), pulled back to the deformed frame, then added to the wrinkles' analytic covariance (input
    // slope_covariance).
    float amp = keep * max(rel.micro_amplitude, 0.0) * density;
    float kappa = 22.0 * 0.05 / kappa_ref;
    float var_micro = kappa * amp * amp * unresolved;
    ruga_sym2 Cm = ruga_sym2_make(0, 0, 0);
    if (var_micro > 0.0 && isfinite(var_micro)) {
        vector pT, pB;
        ruga_layer_pullback(fr, uv_space, in.space.uv_scale, dPref_ds, dPref_dt, pT, pB);
        if (fs.on != 0)
            Cm = ruga_sym2_scale(ruga_furrow_slope_tensor(fs, pT, pB), var_micro);
        else
            Cm = ruga_sym2_make(var_micro * dot(pT, pT), var_micro * dot(pT, pB), var_micro * dot(pB, pB));
    }
    if (have_map != 0)
        Cm = ruga_sym2_add(Cm, ruga_sym2_scale(ruga_layer_cov_st(fr, map_cov), map_k * map_k));
    ruga_sym2 Cw = ruga_sym2_make(rel.slope_covariance[0], rel.slope_covariance[1], rel.slope_covariance[2]);
    ruga_layer_roughness(in.layer.base_roughness, ruga_sym2_add(Cw, Cm), fr, out.layer);
}

// ruga_microstructure_shade() from the parameters in scope, by name, and the int base_gradient_connected
// (host/parameters.h).
#define RUGA_MICROSTRUCTURE_SHADE() \
    { \
        ruga_microstructure_inputs ruga_in; \
        RUGA_GEOMETRY_IN(ruga_in.geometry) \
        RUGA_IN(ruga_in.cells, cell_density) RUGA_IN(ruga_in.cells, jitter) RUGA_IN(ruga_in.cells, metric) \
        RUGA_IN(ruga_in.cells, exponent) RUGA_IN(ruga_in.cells, sigma_t) RUGA_IN(ruga_in.cells, furrow_profile) \
        RUGA_IN(ruga_in.cells, furrow_shape) RUGA_IN(ruga_in.cells, furrow_measure) RUGA_IN(ruga_in.cells, cell_anisotropy) \
        RUGA_IN(ruga_in.cells, cell_octaves) RUGA_IN(ruga_in.cells, cell_lacunarity) \
        RUGA_IN(ruga_in.cells, cell_gain) RUGA_IN(ruga_in.cells, cell_width_gain) \
        RUGA_IN(ruga_in.cells, fine_furrows) RUGA_IN(ruga_in.cells, seed) \
        RUGA_NOISE_SPACE_IN(ruga_in.space) \
        RUGA_IN(ruga_in.distortion, distortion) RUGA_IN(ruga_in.distortion, distortion_scale) \
        RUGA_IN(ruga_in.distortion, distortion_octaves) RUGA_IN(ruga_in.distortion, distortion_lacunarity) \
        RUGA_IN(ruga_in.distortion, distortion_gain) \
        RUGA_IN(ruga_in.contrast, tau_s) RUGA_IN(ruga_in.contrast, eps_l) RUGA_IN(ruga_in.contrast, eps_u) \
        RUGA_IN(ruga_in.contrast, gabor_frequency) RUGA_IN(ruga_in.contrast, gabor_bandwidth) \
        RUGA_IN(ruga_in.contrast, gabor_impulses) RUGA_IN(ruga_in.contrast, direction) \
        RUGA_IN(ruga_in.contrast, compression_dir) \
        RUGA_IN(ruga_in.pores, pore_radius) RUGA_IN(ruga_in.pores, pore_depth) RUGA_IN(ruga_in.pores, pore_placement) \
        RUGA_IN(ruga_in.response, strain_response) RUGA_IN(ruga_in.response, furrow_strain_gain) \
        RUGA_IN(ruga_in.response, stretch) RUGA_IN(ruga_in.response, compression) \
        RUGA_IN(ruga_in.response, stretch_dir) \
        RUGA_STRAIN_SOURCE_IN(ruga_in.strain) \
        RUGA_IN(ruga_in.relief, micro_amplitude) RUGA_IN(ruga_in.relief, wrinkle_amount) \
        RUGA_IN(ruga_in.relief, wrinkle_flattening) RUGA_IN(ruga_in.relief, slope_covariance) \
        RUGA_IN(ruga_in.relief, height_map) RUGA_IN(ruga_in.relief, height_map_scale) \
        RUGA_HEIGHT_MAP_HOST_IN(ruga_in.relief) \
        RUGA_LAYER_IN(ruga_in.layer) \
        RUGA_IN(ruga_in, filter_width) \
        ruga_microstructure_outputs ruga_out; \
        ruga_microstructure_shade(ruga_in, ruga_out RUGA_HEIGHT_MAP_TEXTURES); \
        RUGA_LAYER_OUT(ruga_out.layer) \
        RUGA_OUT(ruga_out, micro_height) RUGA_OUT(ruga_out, cells) \
        RUGA_BINDING_OUT(ruga_out.binding) \
    }

#endif  // RUGA_BODY_MICROSTRUCTURE_H
