// SPDX-License-Identifier: BSD-3-Clause
// Copyright Contributors to the Ruga Project.
//
// Antialiased steps: a step s(edge, x) averaged over the pixel footprint, like stdosl.h's aastep(edge, s)
// (a linear ramp of width filterwidth(edge) + filterwidth(s)), but exact for a box filter of a given width w:
// for an x that is linear across the footprint the average over [x - w/2, x + w/2] of a step is a linear
// ramp of width w; of the folded quantities here (x = |y|) it is not, see ruga_aastep_folded. filterwidth(x) =
// |(Dx x, Dy x)| is the box width that matches the variance of x over a square pixel. A width of 0 gives the
// step itself.
//
// The steps may be soft, r(t) = phi((t - t0) / b) on a ramp starting at t0 = edge - a/2 (a = 0: the hard step),
// in one of two shapes, both 1/2 at edge:
//     RUGA_RAMP_V: phi(s) = clamp(s, 0, 1), b = a: a linear ramp of width a centred on edge; as the cross-section
//                  of a furrow whose step thresholds the distance across it, a V;
//     RUGA_RAMP_U: phi(s) = clamp(s, 0, 1)^2, b = a / sqrt(2): a parabola with zero slope at t0, so the furrow is
//                  a U, round-bottomed with steep walls, reaching the plateau at t0 + b, before the V does.
// The box filter of r is exact too, through its antiderivative H (0 left of the ramp):
//     V: H(t) = b s^2 / 2 inside,  t - t0 - b/2 = t - edge right of it;
//     U: H(t) = b s^3 / 3 inside,  t - t0 - 2b/3 right of it,
// as (H(x + w/2) - H(x - w/2)) / w.

#ifndef RUGA_FILTER_AASTEP_H
#define RUGA_FILTER_AASTEP_H

// Below this width (relative to |x| + |edge| + a) the filtered value is the unfiltered one to float precision.
#define RUGA_AASTEP_MIN_WIDTH 1e-5

#define RUGA_RAMP_V 0
#define RUGA_RAMP_U 1

// The ramp's start t0 and length b for a soft step of width a centred on edge.
void ruga_ramp(float edge, float a, int shape, output float t0, output float b)
{
    t0 = edge - 0.5 * a;
    b = shape == RUGA_RAMP_U ? a * M_SQRT1_2 : a;
}

// The soft step r itself.
float ruga_soft_step(float edge, float x, float a, int shape)
{
    if (!(a > 0.0))
        return step(edge, x);
    if (shape != RUGA_RAMP_U)
        return clamp((x - edge) / a + 0.5, 0.0, 1.0);
    float t0, b;
    ruga_ramp(edge, a, shape, t0, b);
    float s = clamp((x - t0) / b, 0.0, 1.0);
    return s * s;
}

// Its derivative dr/dx (0 off the ramp and for the hard step).
float ruga_soft_step_slope(float edge, float x, float a, int shape)
{
    if (!(a > 0.0))
        return 0.0;
    if (shape != RUGA_RAMP_U) {
        float r = clamp((x - edge) / a + 0.5, 0.0, 1.0);
        return (r > 0.0 && r < 1.0) ? 1.0 / a : 0.0;
    }
    float t0, b;
    ruga_ramp(edge, a, shape, t0, b);
    float s = (x - t0) / b;
    return (s > 0.0 && s < 1.0) ? 2.0 * s / b : 0.0;
}

// H above: the antiderivative of the soft step (H = 0 left of the ramp).
float ruga_soft_step_integral(float edge, float t, float a, int shape)
{
    float t0, b;
    ruga_ramp(edge, a, shape, t0, b);
    if (t <= t0)
        return 0.0;
    if (shape == RUGA_RAMP_U && a > 0.0) {
        if (t < t0 + b) {
            float s = (t - t0) / b;
            return b * s * s * s / 3.0;
        }
        return t - t0 - 2.0 * b / 3.0;
    }
    if (a > 0.0 && t < edge + 0.5 * a)
        return (t - t0) * (t - t0) / (2.0 * a);
    return t - edge;
}

// Nodes t and weights w of a 3-point Gauss-Legendre rule for the mean of g(t) over the soft step's transition,
// E[g] = Int g(t) r'(t) dt for a = width > 0: uniform on [edge - a/2, edge + a/2] (V), density 2s/b on [t0, t0 + b]
// (U: ruga_ramp); exact for g of degree 5 (V) and 4 (U).
void ruga_ramp_quadrature(float edge, float a, int shape, output float t[3], output float w[3])
{
    float s[3] = { 0.1127016654, 0.5, 0.8872983346 };
    float gl[3] = { 5.0 / 18.0, 8.0 / 18.0, 5.0 / 18.0 };
    float t0, b;
    ruga_ramp(edge, a, shape, t0, b);
    for (int i = 0; i < 3; i++) {
        t[i] = t0 + b * s[i];
        w[i] = shape == RUGA_RAMP_U ? 2.0 * s[i] * gl[i] : gl[i];
    }
}

// Antiderivative from 0 of the folded soft step r(|y|): odd in y.
float ruga_folded_integral(float edge, float y, float a, int shape)
{
    float F = ruga_soft_step_integral(edge, fabs(y), a, shape) - ruga_soft_step_integral(edge, 0.0, a, shape);
    return y < 0.0 ? -F : F;
}

// Box-filtered (soft) step of a folded quantity x = |y| >= 0 with a kink at 0: Worley distances and their
// differences (f1 - f0 is 0 on the Voronoi boundary and grows on both sides of it). Across the footprint y
// runs linearly over [x - w/2, x + w/2] and the value is the mean of r(|y|) there, so a footprint wider than
// the band {|y| < edge} sees the band's true share, where the plain ramp would count the far side of the
// kink as band and fade to 1/2. shape: RUGA_RAMP_V or RUGA_RAMP_U.
// slope: the derivative with respect to x at fixed w, (r(|x + w/2|) - r(|x - w/2|)) / w (the folded
// integral's derivative is r(|y|)), for analytic derivatives without dual arithmetic; 0 where clamped.
float ruga_aastep_folded(float edge, float x, float w, float a, int shape, output float slope)
{
    if (!(w > RUGA_AASTEP_MIN_WIDTH * (fabs(x) + fabs(edge) + a))) {
        slope = ruga_soft_step_slope(edge, x, a, shape);
        return ruga_soft_step(edge, x, a, shape);
    }
    float lo = x - 0.5 * w, hi = x + 0.5 * w;
    float m = (ruga_folded_integral(edge, hi, a, shape) - ruga_folded_integral(edge, lo, a, shape)) / w;
    slope = (m > 0.0 && m < 1.0) ?
            (ruga_soft_step(edge, fabs(hi), a, shape) - ruga_soft_step(edge, fabs(lo), a, shape)) / w : 0.0;
    return clamp(m, 0.0, 1.0);
}


// Weight of a pattern's mean when its features are 'size' domain units across and the footprint spans
// 'footprint' units: 0 while a feature covers several pixels (the analytic steps above are exact there),
// rising smoothly to 1 once the footprint covers features of every phase (no local detail is resolvable).
// lo, hi: footprint/size ratios where the fade starts and ends.
float ruga_fade_to_mean(float footprint, float size, float lo, float hi)
{
    if (!(size > 0.0))
        return 1.0;
    return smoothstep(lo, hi, footprint / size);
}

#endif  // RUGA_FILTER_AASTEP_H
