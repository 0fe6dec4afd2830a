// SPDX-License-Identifier: BSD-3-Clause
// Copyright Contributors to the Ruga Project.
//
// Signed vector fBm with a fixed gain per octave, for domain distortion: sum_k gain^k n(lacunarity^k p + o_k),
// n = OSL's vector noise("snoise") (each component signed, about [-1, 1]), normalised by sum_k gain^k so the
// amplitude does not depend on the number of octaves. o_k are per-octave offsets drawn from the seed
// (ruga_hash_to_unit3), so seeds give independent fields and the octaves do not line up at the origin.
// Octaves finer than the footprint can resolve fade out by the footprint filter's gain at their frequency
// (include/ruga/filter/footprint.h): a warp finer than a pixel only adds aliasing.

#ifndef RUGA_NOISE_FBM_H
#define RUGA_NOISE_FBM_H

#include "ruga/core/hash.h"
#include "ruga/filter/footprint.h"

#define RUGA_FBM_MAX_OCTAVES 8

// Offset of octave k for a seed: a point in [-1000, 1000)^3 (far from the lattice of the other octaves).
vector ruga_fbm_offset(int seed, int k)
{
    return 2000.0 * (ruga_hash_to_unit3(ruga_hash(ruga_hash(seed ^ 0x5eed) + k * RUGA_HASH_STREAM)) - vector(0.5));
}

// 3D vector fBm at p (noise units). var: isotropic footprint variance in the same units (0: unfiltered).
vector ruga_fbm3(point p, int octaves, float lacunarity, float gain, int seed, float var)
{
    int n = clamp(octaves, 0, RUGA_FBM_MAX_OCTAVES);
    vector sum = vector(0);
    float amp = 1.0, freq = 1.0, norm = 0.0;
    for (int k = 0; k < n; k++) {
        float keep = ruga_filter_gain(var, freq);
        if (keep > 1e-4) {
            vector v = noise("snoise", p * freq + ruga_fbm_offset(seed, k));  // the vector noise, by the assignment
            sum += (amp * keep) * v;
        }
        norm += amp;
        amp *= gain;
        freq *= lacunarity;
    }
    return norm > 0.0 ? sum / norm : vector(0);
}

// 2D vector fBm at (p[0], p[1]); the result lies in components 0 and 1.
vector ruga_fbm2(point p, int octaves, float lacunarity, float gain, int seed, float var)
{
    int n = clamp(octaves, 0, RUGA_FBM_MAX_OCTAVES);
    vector sum = vector(0);
    float amp = 1.0, freq = 1.0, norm = 0.0;
    for (int k = 0; k < n; k++) {
        float keep = ruga_filter_gain(var, freq);
        if (keep > 1e-4) {
            vector o = ruga_fbm_offset(seed, k);
            vector v = noise("snoise", p[0] * freq + o[0], p[1] * freq + o[1]);
            sum += (amp * keep) * vector(v[0], v[1], 0);
        }
        norm += amp;
        amp *= gain;
        freq *= lacunarity;
    }
    return norm > 0.0 ? sum / norm : vector(0);
}

// ruga_fbm2 (dims 2) or ruga_fbm3 at p.
vector ruga_fbm(point p, int dims, int octaves, float lacunarity, float gain, int seed, float var)
{
    return dims == 2 ? ruga_fbm2(p, octaves, lacunarity, gain, seed, var)
                     : ruga_fbm3(p, octaves, lacunarity, gain, seed, var);
}

#ifdef RUGA_GLSL
// GLSL's Dx and Dy are finite differences over the pixel quad, where OSL differentiates the fBm exactly: the fBm's
// derivative along the step dp (noise units), by central differences a fraction of the step apart.
vector ruga_fbm_derivative(point p, vector dp, int dims, int octaves, float lacunarity, float gain, int seed,
                           float var)
{
    float h = 0.125;
    return (ruga_fbm(p + h * dp, dims, octaves, lacunarity, gain, seed, var)
            - ruga_fbm(p - h * dp, dims, octaves, lacunarity, gain, seed, var)) / (2.0 * h);
}
#endif

#endif  // RUGA_NOISE_FBM_H
