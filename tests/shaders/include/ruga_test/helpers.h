// SPDX-License-Identifier: BSD-3-Clause
// Copyright Contributors to the Ruga Project.
//
// Test-only helpers shared by the in-shader unit tests (tests/runner.py puts tests/shaders/include on the
// include path): functions no shader uses, kept out of include/ruga.

#ifndef RUGA_TEST_HELPERS_H
#define RUGA_TEST_HELPERS_H

#include "ruga/core/enum.h"
#include "ruga/core/hash.h"
#include "ruga/core/sym2.h"

// A stream of random numbers for one cell: state starts at hash(cell, seed), each call advances it.
float ruga_test_rand(output int state)
{
    state = ruga_hash(state + RUGA_HASH_STREAM);
    return ruga_hash_to_unit(state);
}

// Generalized symmetric eigenproblem A v = lambda B v (B SPD): l1 >= l2, B-orthonormal v1, v2.
void ruga_test_generalized_eigen(ruga_sym2 A, ruga_sym2 B, output float l1, output float l2, output vector v1,
                                 output vector v2)
{
    ruga_mat2 Linv = ruga_whitening(B);
    vector w1, w2;
    ruga_eigen(ruga_congruence(Linv, A), l1, l2, w1, w2);
    v1 = ruga_unwhiten(Linv, w1);
    v2 = ruga_unwhiten(Linv, w2);
}

// Metric code (RUGA_METRIC_*, ruga/noise/worley.h) of a name, or -1: the shaders parse it with ruga_enum.
int ruga_test_metric_id(string name)
{
    return ruga_enum_index(name, "euclidean", "squared", "manhattan", "chebyshev", "minkowski");
}

// Mean over theta of sqrt(b^2 cos^2 + a^2 sin^2) (an ellipse's perimeter / 2 pi), Ramanujan II.
float ruga_test_ellipse_mean(float a, float b)
{
    float s = a + b;
    float t = (a - b) / max(s, 1e-30);
    float hh = t * t;
    return 0.5 * s * (1.0 + 3.0 * hh / (10.0 + sqrt(4.0 - 3.0 * hh)));
}

// (4): sinusoid amplitude A (scene units) of a film of wavelength lambda (rest units), critical shortening
// eps_cr, at shortening eps; 0 below eps_cr.
float ruga_test_fold_amplitude(float eps, float eps_cr, float lambda)
{
    if (!(eps > eps_cr) || !(eps < 1.0))
        return 0.0;
    float c = (1.0 - eps) / (1.0 - eps_cr);
    // ruga_test_ellipse_mean(a, c) increases with a from c (< 1) at a = c to >= (a + c)/2: the root is in [c, 2 - c]
    float lo = c, hi = 2.0 - c;
    for (int i = 0; i < 24; i++) {
        float mid = 0.5 * (lo + hi);
        if (ruga_test_ellipse_mean(mid, c) < 1.0)
            lo = mid;
        else
            hi = mid;
    }
    float a = 0.5 * (lo + hi);
    float kappa = sqrt(max(a * a - c * c, 0.0));
    return kappa * lambda * (1.0 - eps_cr) / (2.0 * M_PI);
}

#endif  // RUGA_TEST_HELPERS_H
