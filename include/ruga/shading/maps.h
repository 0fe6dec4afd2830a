// SPDX-License-Identifier: BSD-3-Clause
// Copyright Contributors to the Ruga Project.
//
// Authored maps at a shading point (ruga_wrinklemaps): filtered texture lookups of a height map (its height,
// resolved slope and, from a bump-slopes texture, the unresolved slope covariance), a tangent-space normal map
// (its slope) or a mask. UDIM: a file name holding <UDIM> is resolved here to the tile 1001 + floor(u) +
// 10 floor(v) of st, looked up at st's fraction in that tile (clamped: no bleeding across tiles), the Mari
// convention, so every renderer reads the same tile whatever its texture system does with the token.

#ifndef RUGA_SHADING_MAPS_H
#define RUGA_SHADING_MAPS_H

#include "ruga/core/sym2.h"
#include "ruga/shading/bump.h"

#define RUGA_MAP_HEIGHT 0
#define RUGA_MAP_NORMAL 1

// The file of st's UDIM tile and the lookup coordinates in it (t = 1 - v: OIIO's t runs down the image);
// a name without <UDIM> is one tile over [0, 1]^2, wrapped periodically.
string ruga_map_tile(string file, point st, output float s, output float t, output string wrap)
{
    string parts[2];
    if (split(file, parts, "<UDIM>", 2) < 2) {
        s = st[0];
        t = 1.0 - st[1];
        wrap = "periodic";
        return file;
    }
    float fu = floor(st[0]), fv = floor(st[1]);
    int tile = 1001 + int(clamp(fu, 0.0, 9.0)) + 10 * int(max(fv, 0.0));
    s = st[0] - fu;
    t = 1.0 - (st[1] - fv);
    wrap = "clamp";
    return concat(parts[0], format("%d", tile), parts[1]);
}

// One map at st, in its tile f (ruga_map_tile: the file, the lookup coordinates s, t and the wrap mode): height (scene units per unit of the map), its slope per UV unit (dh/ds, dh/dt) and the
// unresolved slope covariance per UV unit squared. Height maps: a bump-slopes texture (tools/ruga b2r: six
// channels, the moments of the filtered footprint, docs/b2r.md) gives all three; a plain one-channel map its
// filtered height and the slope of that (texture derivatives over st), with no covariance. Normal maps (RGB,
// tangent space: x along +s, y along +t, OpenGL convention) give the slope -(n_x, n_y)/n_z per unit of rest
// length, times the rest Jacobian's lengths per UV unit. Returns 0 (all outputs 0) when the file is missing,
// unreadable or of the wrong channel count.
int ruga_map_sample(string f, float s, float t, string wrap, int kind, point st, vector dPref_ds, vector dPref_dt,
                    output float h, output vector slope, output ruga_sym2 cov)
{
    h = 0.0;
    slope = vector(0);
    cov = ruga_sym2_make(0, 0, 0);
    if (f == "")
        return 0;
    int exists = 0, nch = 0;
    gettextureinfo(f, "exists", exists);
    if (!exists || !gettextureinfo(f, "channels", nch))
        return 0;
    if (kind == RUGA_MAP_NORMAL) {
        if (nch < 3)
            return 0;
        color c = texture(f, s, t, "wrap", wrap);
        vector n = 2.0 * vector(c) - 1.0;
        if (!(n[2] > 1e-3))
            return 1;
        slope = vector(-n[0] / n[2] * length(dPref_ds), -n[1] / n[2] * length(dPref_dt), 0);
        return 1;
    }
    if (nch >= 6) {  // bump slopes: (h, h_u, h_v) then (h_u^2, h_v^2, h_u h_v), v down the image
        color m1 = texture(f, s, t, "firstchannel", 0, "wrap", wrap);
        color m2 = texture(f, s, t, "firstchannel", 3, "wrap", wrap);
        h = m1[0];
        float hu = m1[1], hv = m1[2];
        slope = vector(hu, -hv, 0);
        cov = ruga_sym2_make(max(m2[0] - hu * hu, 0.0), -(m2[2] - hu * hv), max(m2[1] - hv * hv, 0.0));
        return 1;
    }
    if (nch != 1)
        return 0;
    h = texture(f, s, t, "wrap", wrap);
    float hs, ht;  // the texture's screen derivatives through the inverse of st's
    ruga_st_derivatives(Dx(h), Dy(h), Dx(st), Dy(st), hs, ht);
    slope = vector(hs, ht, 0);
    return 1;
}

// A mask texture's channel `channel` (0-3) at st (1 where there is none; 0 when it cannot be read).
float ruga_mask_sample(string file, int channel, point st)
{
    if (file == "")
        return 1.0;
    float s, t;
    string wrap;
    string f = ruga_map_tile(file, st, s, t, wrap);
    int exists = 0;
    gettextureinfo(f, "exists", exists);
    if (!exists)
        return 0.0;
    float m = texture(f, s, t, "firstchannel", clamp(channel, 0, 3), "wrap", wrap);
    return clamp(m, 0.0, 1.0);
}

#endif  // RUGA_SHADING_MAPS_H
