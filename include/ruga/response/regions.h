// SPDX-License-Identifier: BSD-3-Clause
// Copyright Contributors to the Ruga Project.
//
// Painted skin regions: three physical materials, 0 (Film Thickness / Stiffness Ratio), 1 (Region Film Thickness
// / Region Stiffness Ratio) and 2 (Region 2 ...), blended by two masks (a primvar or a texture channel each) as a
// partition of unity:
//     w1 = clamp(region, 0, 1),  w2 = clamp(region2, 0, 1),  both scaled by 1/(w1 + w2) where w1 + w2 > 1,
//     w0 = 1 - w1 - w2
// so an RGB mask painted with R = region, G = region2, B = 1 - R - G (the base) means one material per channel.
// Non-finite masks read as 0; outside the physical model everything is material 0 (the artist curve has one).
// The weights keep their derivatives (the bump adds sum_k h_k grad w_k = (h1 - h0) grad w1 + (h2 - h0) grad w2).

#ifndef RUGA_RESPONSE_REGIONS_H
#define RUGA_RESPONSE_REGIONS_H

void ruga_region_weights(int physical, float region, float region2, output float w0, output float w1,
                         output float w2)
{
    w1 = (physical != 0 && isfinite(region)) ? clamp(region, 0.0, 1.0) : 0.0;
    w2 = (physical != 0 && isfinite(region2)) ? clamp(region2, 0.0, 1.0) : 0.0;
    float s = w1 + w2;
    if (s > 1.0) {
        w1 /= s;
        w2 /= s;
    }
    w0 = max(1.0 - w1 - w2, 0.0);
}

#ifdef RUGA_GLSL
// GLSL's Dx and Dy difference across the pixel quad, which straddles the kinks of the clamps and of the
// normalisation (where w1 + w2 reaches 1), where OSL differentiates the weights on the pixel's own side. The steps
// dw1, dw2 of w1 and w2 for steps dr1, dr2 of the masks (their screen derivatives: exact, the masks being
// interpolated linearly across each triangle), by the chain rule through ruga_region_weights on this pixel's side.
void ruga_region_weight_steps(int physical, float region, float region2, float dr1, float dr2, output float dw1,
                              output float dw2)
{
    float c1 = (physical != 0 && isfinite(region)) ? clamp(region, 0.0, 1.0) : 0.0;
    float c2 = (physical != 0 && isfinite(region2)) ? clamp(region2, 0.0, 1.0) : 0.0;
    float d1 = (c1 > 0.0 && c1 < 1.0) ? dr1 : 0.0;
    float d2 = (c2 > 0.0 && c2 < 1.0) ? dr2 : 0.0;
    float s = c1 + c2;
    dw1 = d1;
    dw2 = d2;
    if (s > 1.0) {  // w_i = c_i / s
        dw1 = (d1 * c2 - c1 * d2) / (s * s);
        dw2 = (d2 * c1 - c2 * d1) / (s * s);
    }
}
#endif

// Value v_k of material k (0: the material above, 1: Region, 2: Region 2).
float ruga_region_value(int k, float v0, float v1, float v2)
{
    return k == 0 ? v0 : (k == 1 ? v1 : v2);
}

// Material k's (film thickness, stiffness ratio) of the three above.
void ruga_region_material(int k, float h0, float r0, float h1, float r1, float h2, float r2, output float h,
                          output float r)
{
    h = ruga_region_value(k, h0, h1, h2);
    r = ruga_region_value(k, r0, r1, r2);
}

#endif  // RUGA_RESPONSE_REGIONS_H
