// SPDX-License-Identifier: BSD-3-Clause
// Copyright Contributors to the Ruga Project.
//
// The strain responses under the include path and the name that files outside include/ still use (the in-shader
// unit tests tests/shaders/unit_folds and unit_phasor; ruga_wrinkles' Response Model help text): the code is
// ruga/response/curves.h, ruga/response/film.h and ruga/response/regions.h. New code includes those.

#ifndef RUGA_DEFORM_RESPONSE_H
#define RUGA_DEFORM_RESPONSE_H

#include "ruga/response/curves.h"
#include "ruga/response/film.h"
#include "ruga/response/regions.h"

// The physical response for the Gabor sum's Gaussian slopes (ruga_physical_response with RUGA_FOLD_FIELD_GAUSSIAN).
void ruga_physical_response_finite(float h, float r, float eps_c, float eps_s, float full, float smoothing,
                                   int finite_strain, output float f, output float f0, output float amp,
                                   output float response, output float eps_cr)
{
    float crease_r;
    ruga_physical_response(h, r, eps_c, eps_s, full, smoothing, finite_strain, RUGA_FOLD_FIELD_GAUSSIAN, 0.0, 0.35, f,
                           f0, amp, response, eps_cr, crease_r);
}

#endif  // RUGA_DEFORM_RESPONSE_H
