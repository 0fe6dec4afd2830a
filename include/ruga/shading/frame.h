// SPDX-License-Identifier: BSD-3-Clause
// Copyright Contributors to the Ruga Project.
//
// The tangent frame of the deformed surface that the bump-to-roughness works in (shading/b2r.h), and the pullbacks
// that take a direction of that frame back to parameter space or to the rest pose, where the patterns' slopes are
// known: T = dP/ds made orthogonal to the (bumped) normal, B = N x T, from the st Jacobian of P.

#ifndef RUGA_SHADING_FRAME_H
#define RUGA_SHADING_FRAME_H

#include "ruga/core/sym2.h"

// The tangent frame; returns 0 (and an arbitrary frame around N) if dP/ds is unusable.
int ruga_tangent_frame(normal Nn, vector dP_ds, output vector T, output vector B)
{
    vector t = dP_ds - dot(dP_ds, Nn) * Nn;
    float l = length(t);
    int ok = int(l > 0.0 && isfinite(l));
    if (ok != 0)
        T = t / l;
    else
        T = normalize(fabs(Nn[0]) < 0.9 ? cross(Nn, vector(1, 0, 0)) : cross(Nn, vector(0, 1, 0)));
    B = cross(Nn, T);
    return ok;
}

// Parameter-space pullback of a deformed-surface direction e: the surface gradient on the deformed surface is
// Jd g^-1 (h_s, h_t), so its component along e is (g^-1 Jd^T e) . (h_s, h_t). Returned in components 0, 1.
vector ruga_pullback_st(vector dP_ds, vector dP_dt, vector e)
{
    ruga_sym2 gi = ruga_inverse(ruga_sym2_make(dot(dP_ds, dP_ds), dot(dP_ds, dP_dt), dot(dP_dt, dP_dt)));
    float a = dot(dP_ds, e), b = dot(dP_dt, e);
    vector r = vector(gi.a * a + gi.b * b, gi.b * a + gi.c * b, 0);
    return isfinite(r[0] + r[1]) ? r : vector(0);
}

// The same in the rest domain: (h_s, h_t) = Jr^T grad_rest h, so the component along e is
// (Jr g^-1 Jd^T e) . grad_rest h.
vector ruga_pullback(vector dPref_ds, vector dPref_dt, vector dP_ds, vector dP_dt, vector e)
{
    vector p = ruga_pullback_st(dP_ds, dP_dt, e);
    return p[0] * dPref_ds + p[1] * dPref_dt;
}

#endif  // RUGA_SHADING_FRAME_H
