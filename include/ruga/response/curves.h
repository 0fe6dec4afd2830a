// SPDX-License-Identifier: BSD-3-Clause
// Copyright Contributors to the Ruga Project.
//
// Response curves: how a compression drives an amplitude where no mechanics sets it. The artist model of
// ruga_wrinkles (paper Section 2: wrinkles appear where the skin is compressed and flatten where it is stretched)
// and the weight of an authored wrinkle map of ruga_wrinklemaps. The physical model is response/film.h.

#ifndef RUGA_RESPONSE_CURVES_H
#define RUGA_RESPONSE_CURVES_H

// response_model's options in the order ruga_enum takes them: a value it does not know falls back to the first,
// the default
#define RUGA_RESPONSE_PHYSICAL 0
#define RUGA_RESPONSE_ARTIST 1

// Amplitude factor in [0, 1]:
//   compression response  c = clamp((eps_c - threshold) / (full - threshold), 0, 1) ^ gamma
//       no wrinkles below `threshold`, full amplitude at `full`, `gamma` shapes the growth between;
//   stretch smoothing      1 / (1 + smoothing * max(eps_s, 0))
//       stretching the surface flattens the pattern (smoothing 5: a 20% stretch halves it).
float ruga_wrinkle_response(float eps_c, float eps_s, float threshold, float full, float gamma, float smoothing)
{
    float t = max(threshold, 0.0);
    float span = max(full - t, 1e-6);
    float c = clamp((eps_c - t) / span, 0.0, 1.0);
    if (c <= 0.0)
        return 0.0;
    c = pow(c, clamp(gamma, 0.05, 20.0));
    return c / (1.0 + max(smoothing, 0.0) * max(eps_s, 0.0));
}

// An authored wrinkle map's weight in [0, 1] from the compression along its own direction, eps = 1/lambda - 1
// (lambda the stretch along it, ruga_directional_stretch): t = clamp((eps - onset) / (full - onset), 0, 1),
// then the curve, smooth (3t^2 - 2t^3: no kink at either end) or linear, raised to gamma. 0 at rest and
// whenever the compression along the map's direction stays below its onset.
#define RUGA_MAP_CURVE_SMOOTH 0
#define RUGA_MAP_CURVE_LINEAR 1

float ruga_map_response(float eps, float onset, float full, int curve, float gamma)
{
    float span = max(full - onset, 1e-6);
    float t = clamp((eps - onset) / span, 0.0, 1.0);
    if (!(t > 0.0))
        return 0.0;
    if (curve == RUGA_MAP_CURVE_SMOOTH)
        t = t * t * (3.0 - 2.0 * t);
    return pow(t, clamp(gamma, 0.05, 20.0));
}

#endif  // RUGA_RESPONSE_CURVES_H
