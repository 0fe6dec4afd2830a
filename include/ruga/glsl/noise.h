// SPDX-License-Identifier: BSD-3-Clause
// Copyright Contributors to the Ruga Project.
//
// OSL's signed vector Perlin noise in GLSL, in 4D (noise("perlin", point p, float t)), 3D (noise("snoise", point p))
// and 2D (noise("snoise", float x, float y)): the same lattice hash (Bob Jenkins' lookup3 inthash of the cell
// coordinates, as oslnoise.h's inthash: bjfinal alone for two and three keys, bjmix then bjfinal for four), the same
// gradients (the hash's three low bytes, one per component, each choosing an edge of the hypercube, of the cube, or
// one of 8 directions in 2D), the quintic fade and the scales of OSL's Perlin noise (0.8344 4D, 0.9820 3D, 0.6616
// 2D). "perlin" is OSL's signed noise (about [-1, 1]; "uperlin" is 0.5 (n + 1)). The
// interpolation follows oslnoise.h's scalar path (trilerp in x, y, z, then w); OSL's SIMD path groups the same lerps
// differently, so the two agree to rounding, not bit for bit.

#ifndef RUGA_GLSL_NOISE_H
#define RUGA_GLSL_NOISE_H

uint ruga_rotl(uint x, int k) { return (x << k) | (x >> (32 - k)); }

// lookup3's bjfinal of (a, b, c): its c.
uint ruga_osl_bjfinal(uint a, uint b, uint c)
{
    c ^= b; c -= ruga_rotl(b, 14);
    a ^= c; a -= ruga_rotl(c, 11);
    b ^= a; b -= ruga_rotl(a, 25);
    c ^= b; c -= ruga_rotl(b, 16);
    a ^= c; a -= ruga_rotl(c, 4);
    b ^= a; b -= ruga_rotl(a, 14);
    c ^= b; c -= ruga_rotl(b, 24);
    return c;
}

// lookup3's inthash of four 32-bit keys (oslnoise.h inthash(k0, k1, k2, k3)).
uint ruga_osl_inthash(uint k0, uint k1, uint k2, uint k3)
{
    uint start = 0xdeadbeefu + (4u << 2) + 13u;
    uint a = start + k0, b = start + k1, c = start + k2;
    a -= c; a ^= ruga_rotl(c, 4); c += b;  // bjmix
    b -= a; b ^= ruga_rotl(a, 6); a += c;
    c -= b; c ^= ruga_rotl(b, 8); b += a;
    a -= c; a ^= ruga_rotl(c, 16); c += b;
    b -= a; b ^= ruga_rotl(a, 19); a += c;
    c -= b; c ^= ruga_rotl(b, 4); b += a;
    a += k3;
    return ruga_osl_bjfinal(a, b, c);
}

// inthash of three keys and of two (oslnoise.h inthash(k0, k1, k2), inthash(k0, k1)).
uint ruga_osl_inthash(uint k0, uint k1, uint k2)
{
    uint start = 0xdeadbeefu + (3u << 2) + 13u;
    return ruga_osl_bjfinal(start + k0, start + k1, start + k2);
}

uint ruga_osl_inthash(uint k0, uint k1)
{
    uint start = 0xdeadbeefu + (2u << 2) + 13u;
    return ruga_osl_bjfinal(start + k0, start + k1, start);
}

// One component's 4D gradient dotted with the offset (oslnoise.h grad(hash, x, y, z, w)).
float ruga_osl_grad4(uint hash, vec4 f)
{
    uint h = hash & 31u;
    float u = h < 24u ? f.x : f.y;
    float v = h < 16u ? f.y : f.z;
    float s = h < 8u ? f.z : f.w;
    return ((h & 1u) != 0u ? -u : u) + ((h & 2u) != 0u ? -v : v) + ((h & 4u) != 0u ? -s : s);
}

// The vector gradient at lattice corner (cell + o), offset f - o: the hash sliced into three bytes.
vec3 ruga_osl_corner(ivec4 cell, ivec4 o, vec4 f)
{
    ivec4 c = cell + o;
    uint h = ruga_osl_inthash(uint(c.x), uint(c.y), uint(c.z), uint(c.w));
    vec4 d = f - vec4(o);
    return vec3(ruga_osl_grad4(h & 255u, d), ruga_osl_grad4((h >> 8) & 255u, d), ruga_osl_grad4((h >> 16) & 255u, d));
}

// The 3D gradient (an edge of the cube) and the 2D one ((+-1, +-2) or (+-2, +-1)) dotted with the offset
// (oslnoise.h grad(hash, x, y, z) and grad(hash, x, y)).
float ruga_osl_grad3(uint hash, vec3 f)
{
    uint h = hash & 15u;
    float u = h < 8u ? f.x : f.y;
    float v = h < 4u ? f.y : (h == 12u || h == 14u ? f.x : f.z);
    return ((h & 1u) != 0u ? -u : u) + ((h & 2u) != 0u ? -v : v);
}

float ruga_osl_grad2(uint hash, vec2 f)
{
    uint h = hash & 7u;
    float u = h < 4u ? f.x : f.y;
    float v = 2.0 * (h < 4u ? f.y : f.x);
    return ((h & 1u) != 0u ? -u : u) + ((h & 2u) != 0u ? -v : v);
}

vec3 ruga_osl_lerp(vec3 a, vec3 b, float t) { return (1.0 - t) * a + t * b; }

// OIIO's trilerp of the eight corners of one w slice.
vec3 ruga_osl_slice(ivec4 cell, vec4 f, vec4 fade, int w)
{
    vec3 c000 = ruga_osl_corner(cell, ivec4(0, 0, 0, w), f), c100 = ruga_osl_corner(cell, ivec4(1, 0, 0, w), f);
    vec3 c010 = ruga_osl_corner(cell, ivec4(0, 1, 0, w), f), c110 = ruga_osl_corner(cell, ivec4(1, 1, 0, w), f);
    vec3 c001 = ruga_osl_corner(cell, ivec4(0, 0, 1, w), f), c101 = ruga_osl_corner(cell, ivec4(1, 0, 1, w), f);
    vec3 c011 = ruga_osl_corner(cell, ivec4(0, 1, 1, w), f), c111 = ruga_osl_corner(cell, ivec4(1, 1, 1, w), f);
    vec3 z0 = ruga_osl_lerp(ruga_osl_lerp(c000, c100, fade.x), ruga_osl_lerp(c010, c110, fade.x), fade.y);
    vec3 z1 = ruga_osl_lerp(ruga_osl_lerp(c001, c101, fade.x), ruga_osl_lerp(c011, c111, fade.x), fade.y);
    return ruga_osl_lerp(z0, z1, fade.z);
}

// noise("perlin", p, t) as a vector, each component signed.
vec3 ruga_osl_perlin(vec3 p, float t)
{
    vec4 x = vec4(p, t);
    vec4 fl = floor(x);
    ivec4 cell = ivec4(fl);
    vec4 f = x - fl;
    vec4 fade = f * f * f * (f * (f * 6.0 - 15.0) + 10.0);
    vec3 r = ruga_osl_lerp(ruga_osl_slice(cell, f, fade, 0), ruga_osl_slice(cell, f, fade, 1), fade.w);
    return 0.8344 * r;
}

// The vector gradient at 3D lattice corner (cell + o), offset f - o.
vec3 ruga_osl_corner3(ivec3 cell, ivec3 o, vec3 f)
{
    ivec3 c = cell + o;
    uint h = ruga_osl_inthash(uint(c.x), uint(c.y), uint(c.z));
    vec3 d = f - vec3(o);
    return vec3(ruga_osl_grad3(h & 255u, d), ruga_osl_grad3((h >> 8) & 255u, d), ruga_osl_grad3((h >> 16) & 255u, d));
}

// noise("snoise", p) as a vector (3D), each component signed.
vec3 ruga_osl_perlin(vec3 p)
{
    vec3 fl = floor(p);
    ivec3 cell = ivec3(fl);
    vec3 f = p - fl;
    vec3 fade = f * f * f * (f * (f * 6.0 - 15.0) + 10.0);
    vec3 c000 = ruga_osl_corner3(cell, ivec3(0, 0, 0), f), c100 = ruga_osl_corner3(cell, ivec3(1, 0, 0), f);
    vec3 c010 = ruga_osl_corner3(cell, ivec3(0, 1, 0), f), c110 = ruga_osl_corner3(cell, ivec3(1, 1, 0), f);
    vec3 c001 = ruga_osl_corner3(cell, ivec3(0, 0, 1), f), c101 = ruga_osl_corner3(cell, ivec3(1, 0, 1), f);
    vec3 c011 = ruga_osl_corner3(cell, ivec3(0, 1, 1), f), c111 = ruga_osl_corner3(cell, ivec3(1, 1, 1), f);
    vec3 z0 = ruga_osl_lerp(ruga_osl_lerp(c000, c100, fade.x), ruga_osl_lerp(c010, c110, fade.x), fade.y);
    vec3 z1 = ruga_osl_lerp(ruga_osl_lerp(c001, c101, fade.x), ruga_osl_lerp(c011, c111, fade.x), fade.y);
    return 0.9820 * ruga_osl_lerp(z0, z1, fade.z);
}

// The vector gradient at 2D lattice corner (cell + o), offset f - o.
vec3 ruga_osl_corner2(ivec2 cell, ivec2 o, vec2 f)
{
    ivec2 c = cell + o;
    uint h = ruga_osl_inthash(uint(c.x), uint(c.y));
    vec2 d = f - vec2(o);
    return vec3(ruga_osl_grad2(h & 255u, d), ruga_osl_grad2((h >> 8) & 255u, d), ruga_osl_grad2((h >> 16) & 255u, d));
}

// noise("snoise", x, y) as a vector (2D), each component signed.
vec3 ruga_osl_perlin(float x, float y)
{
    vec2 p = vec2(x, y);
    vec2 fl = floor(p);
    ivec2 cell = ivec2(fl);
    vec2 f = p - fl;
    vec2 fade = f * f * f * (f * (f * 6.0 - 15.0) + 10.0);
    vec3 c00 = ruga_osl_corner2(cell, ivec2(0, 0), f), c10 = ruga_osl_corner2(cell, ivec2(1, 0), f);
    vec3 c01 = ruga_osl_corner2(cell, ivec2(0, 1), f), c11 = ruga_osl_corner2(cell, ivec2(1, 1), f);
    return 0.6616 * ruga_osl_lerp(ruga_osl_lerp(c00, c10, fade.x), ruga_osl_lerp(c01, c11, fade.x), fade.y);
}

#endif  // RUGA_GLSL_NOISE_H
