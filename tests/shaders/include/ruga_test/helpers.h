// SPDX-License-Identifier: BSD-3-Clause
// Copyright Contributors to the Ruga Project.
//
// Test-only helpers shared by the in-shader unit tests (tests/runner.py puts tests/shaders/include on the
// include path): functions no shader uses, kept out of include/ruga.

#ifndef RUGA_TEST_HELPERS_H
#define RUGA_TEST_HELPERS_H

#include "ruga/math/sym2.h"
#include "ruga/noise/hash.h"
#include "ruga/util/enum.h"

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

#endif  // RUGA_TEST_HELPERS_H
