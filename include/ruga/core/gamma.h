// SPDX-License-Identifier: BSD-3-Clause
// Copyright Contributors to the Ruga Project.
//
// ln Gamma for the unit-ball volumes of the Minkowski metrics (include/ruga/noise/worley.h).

#ifndef RUGA_CORE_GAMMA_H
#define RUGA_CORE_GAMMA_H

// ln Gamma(x), x > 0: shift to x >= 8, then Stirling's series (error < 1e-9 there).
float ruga_lgamma(float x)
{
    float z = x, shift = 0.0;
    while (z < 8.0) {
        shift += log(z);
        z += 1.0;
    }
    float zi = 1.0 / z, zi2 = zi * zi;
    return (z - 0.5) * log(z) - z + 0.9189385332 + zi * (1.0 / 12.0 - zi2 * (1.0 / 360.0 - zi2 / 1260.0)) - shift;
}

#endif  // RUGA_CORE_GAMMA_H
