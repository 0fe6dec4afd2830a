// SPDX-License-Identifier: BSD-3-Clause
// Copyright Contributors to the Ruga Project.
//
// Jacobians of the UV map from screen-space derivatives, and first fundamental forms (Eq. 1).

#ifndef RUGA_DEFORM_METRIC_H
#define RUGA_DEFORM_METRIC_H

#include "ruga/core/sym2.h"

// Relative threshold below which the screen-to-UV system is treated as singular. It compares the determinant
// with the product of the column lengths (|sin| of the angle between the columns), so it does not depend on
// the scene's units. 1e-6 is ~10 float ulps: below it the solve is rounding noise.
#define RUGA_SINGULAR_SIN 1e-6

// Solve [dX/dx dX/dy] = J [dst/dx dst/dy] for J = [dX/ds dX/dt] (3x2), given the screen-space derivatives
// of any point-valued quantity X (P or Pref) and of the UV map st. Returns 0 (and zero columns) when the UV
// footprint is degenerate (collapsed UVs, zero derivatives, non-finite values).
int ruga_jacobian(vector dXdx, vector dXdy, vector dstdx, vector dstdy, output vector dXds, output vector dXdt)
{
    float sx = dstdx[0], tx = dstdx[1];
    float sy = dstdy[0], ty = dstdy[1];
    float det = sx * ty - sy * tx;
    float scale = ruga_hypot(sx, tx) * ruga_hypot(sy, ty);
    dXds = vector(0);
    dXdt = vector(0);
    if (!(scale > 0.0) || !isfinite(det) || !isfinite(scale) || fabs(det) <= RUGA_SINGULAR_SIN * scale)
        return 0;
    // inverse of [[sx sy] [tx ty]] is [[ty -sy] [-tx sx]] / det
    dXds = (dXdx * ty - dXdy * tx) / det;
    dXdt = (dXdy * sx - dXdx * sy) / det;
    return int(isfinite(dXds[0] + dXds[1] + dXds[2] + dXdt[0] + dXdt[1] + dXdt[2]));
}

// The same from a point and the st it is parameterised by, using Dx/Dy.
int ruga_jacobian(point X, point st, output vector dXds, output vector dXdt)
{
    return ruga_jacobian(Dx(X), Dy(X), Dx(st), Dy(st), dXds, dXdt);
}

// First fundamental form of a Jacobian [dXds dXdt] (Eq. 1): G = J^T J.
ruga_sym2 ruga_first_fundamental_form(vector dXds, vector dXdt)
{
    return ruga_sym2_make(dot(dXds, dXds), dot(dXds, dXdt), dot(dXdt, dXdt));
}

// A fundamental form is usable when it is finite and positive definite beyond rounding. `det` is passed in
// because the caller can compute it without cancellation, as |dX/ds x dX/dt|^2. The test is scale-free:
// det / trace^2 = l1 l2 / (l1 + l2)^2, about the eigenvalue ratio l2/l1 when that is small, so `ratio`
// bounds how anisotropic the metric may be (1e-12: principal lengths within a factor 1e6).
int ruga_metric_valid(ruga_sym2 m, float det, float ratio)
{
    float tr = m.a + m.c;
    return int(isfinite(det) && isfinite(tr) && m.a > 0.0 && m.c > 0.0 && det > ratio * tr * tr);
}

int ruga_metric_valid(ruga_sym2 m)
{
    return ruga_metric_valid(m, ruga_det(m), 1e-12);
}

// Unit surface normal of a Jacobian (zero vector when degenerate).
vector ruga_jacobian_normal(vector dXds, vector dXdt)
{
    vector n = cross(dXds, dXdt);
    float l = length(n);
    return (l > 0.0 && isfinite(l)) ? n / l : vector(0);
}

#endif  // RUGA_DEFORM_METRIC_H
