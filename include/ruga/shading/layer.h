// SPDX-License-Identifier: BSD-3-Clause
// Copyright Contributors to the Ruga Project.
//
// The shading tail every layer shares once its height is known: the height's st gradient with the layer below's
// (the layer's height_gradient output, for the layer above), the bumped normal on the deformed surface, the tangent
// frame of the bump-to-roughness, and, from the unresolved slope covariance in that frame, the roughness, the
// anisotropy and its direction (shading/b2r.h). A body calls ruga_layer_bump, adds up its unresolved slopes in the
// frame it returns (pulled back to the pattern's domain by ruga_layer_pullback, or from st by ruga_layer_cov_st),
// and hands the sum to ruga_layer_roughness.

#ifndef RUGA_SHADING_LAYER_H
#define RUGA_SHADING_LAYER_H

#include "ruga/core/sym2.h"
#include "ruga/deform/metric.h"
#include "ruga/host/parameters.h"
#include "ruga/shading/b2r.h"
#include "ruga/shading/bump.h"
#include "ruga/shading/frame.h"

// The deformed surface at the shading point: the st Jacobian of P and the tangent frame T, B around the bumped
// normal (shading/frame.h).
struct ruga_layer_frame {
    vector dP_ds;
    vector dP_dt;
    vector T;
    vector B;
};

// The st gradient (bs, bt) of the layer below: its base_gradient when that is connected, else the screen
// derivatives of its base_height mapped to st (ruga_layer_st_gradient).
void ruga_layer_below_gradient(ruga_layer_inputs below, point uvp, output float bs, output float bt)
{
    ruga_layer_st_gradient(below.base_height, below.base_gradient, below.base_gradient_connected, Dx(uvp), Dy(uvp),
                           bs, bt);
}

// The layer's height_gradient, (hs + bs, ht + bt, 0) from its own st gradient (hs, ht) and the layer below's
// (bs, bt), (0, 0, 0) where that is not finite; the bumped normal from it through the st Jacobian of P (the shading
// normal where that Jacobian is unusable) and the specular normal, into o; returns the frame.
ruga_layer_frame ruga_layer_bump(point uvp, float hs, float ht, float bs, float bt, output ruga_layer_outputs o)
{
    ruga_layer_frame fr;
    float gs = hs + bs, gt = ht + bt;
    o.height_gradient = isfinite(gs + gt) ? vector(gs, gt, 0) : vector(0);
    o.bump_normal = normalize(N);
    if (ruga_jacobian(P, uvp, fr.dP_ds, fr.dP_dt) != 0)
        o.bump_normal = ruga_bump_normal(normalize(N), ruga_surface_gradient(fr.dP_ds, fr.dP_dt, o.height_gradient[0],
                                                                            o.height_gradient[1]));
    o.specular_normal = o.bump_normal;
    ruga_tangent_frame(o.bump_normal, fr.dP_ds, fr.T, fr.B);
    return fr;
}

// The frame pulled back to a pattern's domain (shading/frame.h): pT, pB such that a slope g of the pattern there
// has the component dot(g, pT) along T; the domain is the rest pose, through its st Jacobian (dPref_ds, dPref_dt), or
// with uv_space the UV map scaled by uv_scale.
void ruga_layer_pullback(ruga_layer_frame fr, int uv_space, float uv_scale, vector dPref_ds, vector dPref_dt,
                         output vector pT, output vector pB)
{
    if (uv_space != 0) {
        pT = ruga_pullback_st(fr.dP_ds, fr.dP_dt, fr.T) * uv_scale;
        pB = ruga_pullback_st(fr.dP_ds, fr.dP_dt, fr.B) * uv_scale;
    } else {
        pT = ruga_pullback(dPref_ds, dPref_dt, fr.dP_ds, fr.dP_dt, fr.T);
        pB = ruga_pullback(dPref_ds, dPref_dt, fr.dP_ds, fr.dP_dt, fr.B);
    }
}

// A slope covariance given per UV unit squared (a bump-slopes texture's) in the frame.
ruga_sym2 ruga_layer_cov_st(ruga_layer_frame fr, ruga_sym2 cov_st)
{
    return ruga_cov_st_to_frame(cov_st, ruga_pullback_st(fr.dP_ds, fr.dP_dt, fr.T),
                                ruga_pullback_st(fr.dP_ds, fr.dP_dt, fr.B));
}

// The bump-to-roughness of the unresolved slope covariance C in the frame over base_roughness (shading/b2r.h): the
// roughness, the anisotropy and its direction, into o.
void ruga_layer_roughness(float base_roughness, ruga_sym2 C, ruga_layer_frame fr, output ruga_layer_outputs o)
{
    float au, av;
    ruga_b2r(base_roughness, C, fr.T, fr.B, o.roughness, o.anisotropy, au, av, o.aniso_direction);
}

// The height along the deformed surface's unit normal, oriented like N (the unit shading normal where the Jacobian
// is degenerate): the layer's vector displacement.
vector ruga_layer_displacement(ruga_layer_frame fr, float height)
{
    normal Nn = normalize(N);
    vector nd = ruga_jacobian_normal(fr.dP_ds, fr.dP_dt);
    if (dot(nd, nd) > 0.0)
        Nn = normal(dot(nd, Nn) < 0.0 ? -nd : nd);
    return height * Nn;
}

#endif  // RUGA_SHADING_LAYER_H
