// SPDX-License-Identifier: BSD-3-Clause
// Copyright Contributors to the Ruga Project.
//
// Small 2x2 linear algebra: symmetric matrices (ruga_sym2), general matrices (ruga_mat2), and a closed-form
// symmetric eigensolver that is stable for repeated, near-repeated and axis-aligned matrices.

#ifndef RUGA_CORE_SYM2_H
#define RUGA_CORE_SYM2_H

// [[a b] [b c]]
struct ruga_sym2 {
    float a;
    float b;
    float c;
};

// [[m00 m01] [m10 m11]]
struct ruga_mat2 {
    float m00;
    float m01;
    float m10;
    float m11;
};

ruga_sym2 ruga_sym2_make(float a, float b, float c)
{
    ruga_sym2 m;
    m.a = a;
    m.b = b;
    m.c = c;
    return m;
}

ruga_mat2 ruga_mat2_make(float m00, float m01, float m10, float m11)
{
    ruga_mat2 m;
    m.m00 = m00;
    m.m01 = m01;
    m.m10 = m10;
    m.m11 = m11;
    return m;
}

// The arithmetic, by name (GLSL has no operator overloading), and as OSL operators over the same functions.
ruga_sym2 ruga_sym2_add(ruga_sym2 x, ruga_sym2 y) { return ruga_sym2_make(x.a + y.a, x.b + y.b, x.c + y.c); }
ruga_sym2 ruga_sym2_sub(ruga_sym2 x, ruga_sym2 y) { return ruga_sym2_make(x.a - y.a, x.b - y.b, x.c - y.c); }
ruga_sym2 ruga_sym2_scale(ruga_sym2 x, float k) { return ruga_sym2_make(x.a * k, x.b * k, x.c * k); }

ruga_mat2 ruga_mat2_mul(ruga_mat2 x, ruga_mat2 y)
{
    return ruga_mat2_make(x.m00 * y.m00 + x.m01 * y.m10, x.m00 * y.m01 + x.m01 * y.m11,
                          x.m10 * y.m00 + x.m11 * y.m10, x.m10 * y.m01 + x.m11 * y.m11);
}

#ifndef RUGA_GLSL
ruga_sym2 __operator__add__(ruga_sym2 x, ruga_sym2 y) { return ruga_sym2_add(x, y); }
ruga_sym2 __operator__sub__(ruga_sym2 x, ruga_sym2 y) { return ruga_sym2_sub(x, y); }
ruga_sym2 __operator__mul__(ruga_sym2 x, float k) { return ruga_sym2_scale(x, k); }
ruga_mat2 __operator__mul__(ruga_mat2 x, ruga_mat2 y) { return ruga_mat2_mul(x, y); }
#endif

ruga_mat2 ruga_mat2_from_sym(ruga_sym2 s) { return ruga_mat2_make(s.a, s.b, s.b, s.c); }

float ruga_det(ruga_sym2 m) { return m.a * m.c - m.b * m.b; }

// Inverse; the caller checks the determinant (ruga_det) first. A singular matrix returns zeros.
ruga_sym2 ruga_inverse(ruga_sym2 m)
{
    float d = ruga_det(m);
    if (d == 0.0 || !isfinite(d))
        return ruga_sym2_make(0, 0, 0);
    return ruga_sym2_make(m.c / d, -m.b / d, m.a / d);
}

// x * transpose(x): symmetric by construction (exactly, not up to rounding).
ruga_sym2 ruga_mul_transpose(ruga_mat2 x)
{
    return ruga_sym2_make(x.m00 * x.m00 + x.m01 * x.m01, x.m00 * x.m10 + x.m01 * x.m11,
                          x.m10 * x.m10 + x.m11 * x.m11);
}

// x * s * transpose(x) for symmetric s: the congruence used to whiten a generalized eigenproblem.
ruga_sym2 ruga_congruence(ruga_mat2 x, ruga_sym2 s)
{
    float p00 = x.m00 * s.a + x.m01 * s.b;  // row 0 of x*s
    float p01 = x.m00 * s.b + x.m01 * s.c;
    float p10 = x.m10 * s.a + x.m11 * s.b;  // row 1 of x*s
    float p11 = x.m10 * s.b + x.m11 * s.c;
    return ruga_sym2_make(p00 * x.m00 + p01 * x.m01, p00 * x.m10 + p01 * x.m11, p10 * x.m10 + p11 * x.m11);
}

// transpose(x) * v for a 2-vector stored in v[0], v[1].
vector ruga_mul_transpose_vec(ruga_mat2 x, vector v)
{
    return vector(x.m00 * v[0] + x.m10 * v[1], x.m01 * v[0] + x.m11 * v[1], 0);
}

// sqrt(x*x + y*y) without overflow or underflow of the squares.
float ruga_hypot(float x, float y)
{
    float ax = fabs(x), ay = fabs(y);
    float m = max(ax, ay);
    if (m == 0.0 || !isfinite(m))
        return m;
    float r = min(ax, ay) / m;
    return m * sqrt(1.0 + r * r);
}

// Deterministic sign for an eigenvector (directions must not flicker between frames): the first component
// positive, or, where it is zero (to float precision, |v0| <= 1e-6 |v|), the second.
vector ruga_canonical_sign(vector v)
{
    float n = ruga_hypot(v[0], v[1]);
    int flip = (fabs(v[0]) > 1e-6 * n) ? int(v[0] < 0) : int(v[1] < 0);
    return flip != 0 ? -v : v;
}

// Eigen decomposition of a symmetric 2x2 matrix: l1 >= l2, unit eigenvectors e1 (for l1) and e2 (for l2),
// orthogonal, with canonical signs, as 2-vectors in components 0 and 1.
//   l = (a+c)/2 +- hypot((a-c)/2, b)                      exact, no division anywhere
//   e1 = (cos t, sin t), t = atan2(2b, a-c)/2             no division by the off-diagonal term, so diagonal
//                                                         (b = 0) and repeated (a = c, b = 0 -> t = 0) cases are exact
// Errors are within a few ulps of the matrix norm (backward stable); l2 of a nearly singular matrix is accurate
// in that absolute sense, which is all a strain computation needs.
void ruga_eigen(ruga_sym2 m, output float l1, output float l2, output vector e1, output vector e2)
{
    if (m.b == 0.0) {  // axis-aligned: exact, and the repeated case a = c gives the s axis first
        int swap = int(m.c > m.a);
        l1 = swap != 0 ? m.c : m.a;
        l2 = swap != 0 ? m.a : m.c;
        e1 = swap != 0 ? vector(0, 1, 0) : vector(1, 0, 0);
        e2 = swap != 0 ? vector(1, 0, 0) : vector(0, 1, 0);
        return;
    }
    float mean = 0.5 * (m.a + m.c);
    float r = ruga_hypot(0.5 * (m.a - m.c), m.b);
    l1 = mean + r;
    l2 = mean - r;
    float t = 0.5 * atan2(2.0 * m.b, m.a - m.c);
    e1 = ruga_canonical_sign(vector(cos(t), sin(t), 0));
    e2 = ruga_canonical_sign(vector(-e1[1], e1[0], 0));
}

// Whitening for the generalized problem A v = lambda B v with B symmetric positive definite: returns
// L^-1 for the Cholesky factor B = L L^T (L lower triangular), so that C = L^-1 A L^-T (ruga_congruence) is
// symmetric with the same eigenvalues and v = L^-T w maps C's eigenvectors back. The caller checks that B is
// positive definite (ruga_metric_valid).
ruga_mat2 ruga_whitening(ruga_sym2 B)
{
    float l11 = sqrt(B.a);
    float l21 = B.b / l11;
    float l22 = sqrt(max(ruga_det(B), 0.0)) / l11;  // = sqrt(B.c - l21^2) without the cancellation
    return ruga_mat2_make(1.0 / l11, 0.0, -l21 / (l11 * l22), 1.0 / l22);
}

// v = L^-T w: an eigenvector of C mapped back to the generalized problem, B-orthonormal, canonical sign.
vector ruga_unwhiten(ruga_mat2 Linv, vector w)
{
    return ruga_canonical_sign(ruga_mul_transpose_vec(Linv, w));
}

#endif  // RUGA_CORE_SYM2_H
