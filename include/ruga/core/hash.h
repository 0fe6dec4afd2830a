// SPDX-License-Identifier: BSD-3-Clause
// Copyright Contributors to the Ruga Project.
//
// Integer hashing and uniform random numbers, bit-exact across renderers and reproducible in NumPy
// (tools/rugakit/reference/noise.py): OSL's own cellnoise/hashnoise are implementation details of each build, so
// the noises use this instead. The mixer is Chris Wellons' "lowbias32" (xor-shift-multiply, bias ~0.17 of
// the best possible), written with OSL's signed 32-bit ints: multiplication wraps modulo 2^32 and right
// shifts are made logical by masking, so the bits equal the unsigned C version.

#ifndef RUGA_CORE_HASH_H
#define RUGA_CORE_HASH_H

// logical (unsigned) right shift of a 32-bit int
int ruga_lsr(int x, int k)
{
    return (x >> k) & ((1 << (32 - k)) - 1);
}

int ruga_hash(int x)
{
    int h = x;
    h = h ^ ruga_lsr(h, 16);
    h = h * 2146121005;   // 0x7feb352d
    h = h ^ ruga_lsr(h, 15);
    h = h * -2073254261;  // 0x846ca68b as a signed int
    h = h ^ ruga_lsr(h, 16);
    return h;
}

int ruga_hash(int a, int b) { return ruga_hash(a ^ ruga_hash(b)); }
int ruga_hash(int a, int b, int c) { return ruga_hash(a ^ ruga_hash(b ^ ruga_hash(c))); }
int ruga_hash(int a, int b, int c, int d) { return ruga_hash(a ^ ruga_hash(b ^ ruga_hash(c ^ ruga_hash(d)))); }

// Uniform float in [0, 1) from the top 24 bits (exact in float).
float ruga_hash_to_unit(int h)
{
    return float(ruga_lsr(h, 8)) * (1.0 / 16777216.0);
}

// Three uniforms in (0, 1) from one hash, 10 bits each (bits 31-22, 21-12 and 11-2), centred in their 1/1024
// bins (exact in float): random positions at 1/1024 of a cell, where a hash per coordinate would dominate
// the cost of the noises that draw many points (Worley feature points, Gabor impulses).
vector ruga_hash_to_unit3(int h)
{
    return vector(float(ruga_lsr(h, 22)), float((h >> 12) & 1023), float((h >> 2) & 1023)) * (1.0 / 1024.0)
         + vector(0.5 / 1024.0);
}

// Offset between successive members of a hash stream: Numerical Recipes' LCG increment.
#define RUGA_HASH_STREAM 1013904223

int ruga_cell_seed(int ix, int iy, int iz, int seed)
{
    return ruga_hash(ix, iy, iz, seed);
}

#endif  // RUGA_CORE_HASH_H
