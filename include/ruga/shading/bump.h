// SPDX-License-Identifier: BSD-3-Clause
// Copyright Contributors to the Ruga Project.
//
// Height gradients on the deformed surface and bumped normals, from gradients known in the rest pose or in
// parameter space (no re-evaluation of the pattern, unlike a bump node's finite differences).

#ifndef RUGA_SHADING_BUMP_H
#define RUGA_SHADING_BUMP_H

#include "ruga/deform/metric.h"

// Surface gradient on the deformed surface of a height with parameter-space derivatives (hs, ht):
// grad = Jd g^-1 (hs, ht) with Jd = [dP/ds dP/dt] and g = Jd^T Jd (Eq. 1).
vector ruga_surface_gradient(vector dP_ds, vector dP_dt, float hs, float ht)
{
    ruga_sym2 g = ruga_first_fundamental_form(dP_ds, dP_dt);
    if (ruga_metric_valid(g) == 0)
        return vector(0);
    ruga_sym2 gi = ruga_inverse(g);
    float u = gi.a * hs + gi.b * ht;
    float v = gi.b * hs + gi.c * ht;
    vector r = u * dP_ds + v * dP_dt;
    return isfinite(r[0] + r[1] + r[2]) ? r : vector(0);
}

// Parameter-space derivatives (hs, ht) of a scalar from its screen-space derivatives.
void ruga_st_derivatives(float hx, float hy, vector dst_dx, vector dst_dy, output float hs, output float ht)
{
    vector a, b;
    ruga_jacobian(vector(hx, 0, 0), vector(hy, 0, 0), dst_dx, dst_dy, a, b);
    hs = a[0];
    ht = b[0];
}

// Parameter-space derivatives (hs, ht) of the layer below a shader: its st gradient when that is connected
// (pass isconnected(gradient): OSL folds it, so the unused branch and its derivatives vanish), else the
// screen derivatives of its height mapped to st. The first avoids differentiating the layer below, which
// would make OSL run all of it with dual arithmetic.
void ruga_layer_st_gradient(float height, vector gradient, int connected, vector dst_dx, vector dst_dy,
                            output float hs, output float ht)
{
    if (connected != 0) {
        hs = gradient[0];
        ht = gradient[1];
    } else {
        ruga_st_derivatives(Dx(height), Dy(height), dst_dx, dst_dy, hs, ht);
    }
}

// The bumped normal: Nn - grad, renormalised, for a height displaced along the unit normal Nn.
normal ruga_bump_normal(normal Nn, vector grad)
{
    vector n = Nn - grad;
    float l = length(n);
    return (l > 0.0 && isfinite(l)) ? normal(n / l) : Nn;
}

#endif  // RUGA_SHADING_BUMP_H
