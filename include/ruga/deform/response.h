// SPDX-License-Identifier: BSD-3-Clause
// Copyright Contributors to the Ruga Project.
//
// How strain drives wrinkle amplitude (paper Section 2: wrinkles appear where the skin is compressed and
// flatten where it is stretched).

#ifndef RUGA_DEFORM_RESPONSE_H
#define RUGA_DEFORM_RESPONSE_H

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

// ---------------------------------------------------------------------------------------------------------
// Physical response (response_model "physical"): a stiff film of thickness h and plane-strain
// modulus Ebar_f = E_f/(1 - nu_f^2) bonded to a thick compliant foundation Ebar_s, compressed uniaxially.
//
// Small-amplitude buckling (Allen 1969, "Analysis and Design of Structural Sandwich Panels"; Chen &
// Hutchinson 2004, J. Appl. Mech. 71, 597, Eq. 2-4; Cerda & Mahadevan 2003, PRL 90, 074302, Eq. 3 with the
// foundation stiffness K = Ebar_s k / 2 of a half-space; Huang, Hong & Suo 2005, JMPS 53, 2101):
// the energy per unit area of a mode w = A cos(k x) is (Ebar_f h^3/24) A^2 k^4 + (Ebar_s/4) A^2 k - (sigma h
// /2) A^2 k^2; minimising the critical stress over k gives
//     k h = (3 Ebar_s / Ebar_f)^(1/3)                   ->  lambda = 2 pi h (Ebar_f / (3 Ebar_s))^(1/3)   (1)
//     eps_cr = sigma_cr / Ebar_f = (1/4) (3 Ebar_s / Ebar_f)^(2/3)                                     (2)
// Post-buckling (Chen & Hutchinson 2004, Eq. 6; Huang et al. 2005, Eq. 29): the film stays at eps_cr and the
// excess compression is taken up by the wave,
//     A = h sqrt(eps / eps_cr - 1)                                                                     (3)
// which is the inextensible limit written to first order: a sinusoid of amplitude A and wavelength lambda is
// longer than its span by (pi A / lambda)^2, and (pi A / lambda)^2 = eps - eps_cr is (3) by (1)-(2)
// (Pocivavsek et al. 2008, Science 320, 912: "the folds take up the compressed length"). Ruga solves that
// length condition exactly instead of to first order, so the folds keep taking up the length at 40%:
// per unit of rest length the film, of length (1 - eps_cr), spans (1 - eps) in the deformed pose,
//     mean_theta sqrt(c^2 + kappa^2 sin^2 theta) = 1,  c = (1 - eps)/(1 - eps_cr),
//     kappa = 2 pi A / (lambda (1 - eps_cr))                                                           (4)
// The left side is the perimeter of the ellipse of semi-axes c, sqrt(c^2 + kappa^2) over 2 pi, written with
// Ramanujan's second approximation (relative error < 1e-5 for these axes; Ramanujan 1914, Q. J. Math. 45,
// 350), and (4) is solved by bisection. To first order in eps - eps_cr, (4) is (3) times sqrt(1 - eps_cr)
// (the film's own shortening; 1 to within 3.5% for eps_cr <= 0.07, i.e. stiffness ratios >= 20).
//
// eps here is the shortening 1 - sigma2 (sigma2 the smaller principal stretch), the strain of the mechanics
// literature; the shader's `compression` output eps_c = 1/sigma2 - 1 is converted: eps = eps_c/(1 + eps_c).
// The wavelength (1) is a length along the film, i.e. in the rest pose (the film is inextensible to
// eps_cr): the noise lives on Pref, so the rest-space wavelength does not change with the compression
// (Brau et al. 2011: the number of wrinkles is fixed at onset). Mapped onto the artist controls:
//     omega = 1 / lambda,   rho = rms height at full_compression = A(full_compression) / sqrt(2)
// and the strain response is A(eps) / A(full_compression) (1 at full_compression, growing past it as (3)
// does, so wrinkle_amount = min(response, 1)). stretch_smoothing acts as in the artist model.

// Finite strain (the wavelength under strong compression). The classical (1) is a small-strain result.
// Jiang, Khang, Song, Huang & Rogers 2007 (PNAS 104, 15607, "Finite deformation mechanics in buckled thin films
// on compliant supports", Eq. 2-4) bond a stress-free film to a substrate pre-stretched by eps_pre and release it;
// with the substrate's geometric and constitutive nonlinearity kept to the next order, the wavelength measured on
// the released substrate is
//     lambda_def = lambda0 / ((1 + eps_pre) (1 + xi)^(1/3)),   xi = 5 eps_pre (1 + eps_pre) / 32,        (5)
// lambda0 the small-strain (1) (their amplitude carries the same (1 + xi)^(-1/3)); the wavelength shrinks
// faster than the substrate does. Ruga's rest pose is the bonding state: the film is stress-free on Pref, and
// the deformed pose has shortened the substrate by sigma2, so 1 + eps_pre = 1 / sigma2, i.e. eps_pre is exactly
// the shader's eps_c = 1/sigma2 - 1. The first factor of (5) is the substrate's own shortening, which a pattern
// laid out on Pref undergoes by construction (it is drawn on the rest pose and carried by the deformation); what
// is left, on the rest pose, is
//     lambda_rest = lambda_def / sigma2 = lambda0 (1 + xi)^(-1/3),  f_rest = f0 (1 + xi)^(1/3)            (6)
// 0.6% shorter at 10% shortening (eps_c 0.11), 3.0% at 30% (eps_c 0.43), 5.2% at 40% (eps_c 0.67), 1 at rest.
// (Cerda & Mahadevan 2003's lambda ~ strain^(-1/4) is the other case in the literature: a free sheet stretched
// along the crests, whose only foundation is the tension; on a foundation as stiff as the dermis the tension
// term is a small correction and it needs the sheet's length, which a shader does not have: not implemented.)
// (6) enters the amplitude by the length condition (4): the same slopes at a shorter wavelength are lower.
//
// How (6) varies without shearing the pattern: only the Gabor carrier frequency follows the strain; the impulse
// grid, the envelope (a) and the normalisation stay laid out for f0, which depends on the material alone, so the
// impulses never move with the strain (anchored: as the skin compresses, each kernel's crests stay centred on
// their impulse and their spacing contracts continuously, C1 in eps_c) and neighbouring points read the same
// impulses. Each kernel's phase is measured from its own impulse centre, so where f varies over the surface a
// kernel reads cos(2 pi f(x) d.(x - x_i)) within its radius r: its local frequency is off by at most |grad f| r
// (relative |grad f| r / f, r = 4.4 wavelengths at 0.3 octave: 0.2% when the compression changes by 10% over
// 20 wavelengths), bounded, not accumulated over the surface as a global phase f(x) d.x would be (which shears
// by |grad f| |x|, growing without bound: the seams of a naive frequency field). The analytic gradient leaves
// that |grad f| term out, as it leaves out the direction field's (exact wherever the compression is uniform).

// (6): the rest-pose frequency factor (1 + xi)^(1/3) at the shader's compression eps_c (1 for eps_c <= 0).
float ruga_fold_finite_strain_factor(float eps_c)
{
    float e = max(eps_c, 0.0);
    return cbrt(1.0 + 5.0 * e * (1.0 + e) / 32.0);
}

// response_model's options in the order ruga_enum takes them: a value it does not know falls back to the first,
// the default
#define RUGA_RESPONSE_PHYSICAL 0
#define RUGA_RESPONSE_ARTIST 1

// (1): wavelength for film thickness h (scene units) and stiffness ratio r = Ebar_f / Ebar_s.
float ruga_fold_wavelength(float h, float r)
{
    return 2.0 * M_PI * max(h, 1e-9) * cbrt(max(r, 1.0) / 3.0);
}

// (2): critical shortening.
float ruga_fold_critical_strain(float r)
{
    float x = cbrt(3.0 / max(r, 1.0));
    return 0.25 * x * x;
}

// (4), the sinusoid's amplitude in the inextensible limit, is the reference the Gaussian field below is checked
// against: ruga_test_fold_amplitude in tests/shaders/include/ruga_test/helpers.h (tests/shaders/unit_folds).

// The folds are a random field, not one sinusoid: its slopes are Gaussian (a Gaussian field's derivative is
// Gaussian), and a Gaussian slope of the same rms takes up less length than a sinusoid's (Jensen: the arc is
// concave in the squared slope). So the shader solves (4) for the field it draws: the rms slope across the folds
// s (rest units) makes E_Z sqrt(c^2 + kappa^2 Z^2) = 1, kappa = s / (1 - eps_cr), Z ~ N(0, 1), and the rms
// height is s lambda / (2 pi) (the fold spectrum is narrow: its second moment is f^2 (1 + K^2/(4 pi)), within
// 0.4% of f^2 for the fold presets' 0.3 octave). To first order in eps - eps_cr this is (3)/sqrt(2) again.
// E_Z by 12-point Gauss-Hermite quadrature (Abramowitz & Stegun 25.4.46; nodes/weights from NumPy's hermegauss,
// the six positive nodes with doubled weights; the rms within 0.4% of SciPy's quad: tests/shaders/unit_folds), kappa by Newton.
// One node of the quadrature: weight w at the squared abscissa z2; adds to e and to de/dk.
void ruga_gauss_arc_node(float c2, float k, float z2, float w, output float e, output float dk)
{
    float q = sqrt(c2 + k * k * z2);
    e += w * q;
    dk += w * k * z2 / max(q, 1e-30);
}

// Written without a loop (the six nodes one by one), so that OSL's runtime optimiser folds it to a constant where
// c and k are (the response at full_compression, when the material parameters are not connected).
float ruga_gauss_arc(float c, float k, output float dk)
{
    float c2 = c * c;
    float e = 0.0;
    dk = 0.0;
    ruga_gauss_arc_node(c2, k, 0.44440300194413895 * 0.44440300194413895, 0.6433287230256599, e, dk);
    ruga_gauss_arc_node(c2, k, 1.3403751971516167 * 1.3403751971516167, 0.2939340960906599, e, dk);
    ruga_gauss_arc_node(c2, k, 2.259464451000799 * 2.259464451000799, 0.058233375824728345, e, dk);
    ruga_gauss_arc_node(c2, k, 3.2237098287700974 * 3.2237098287700974, 0.0044067613750664, e, dk);
    ruga_gauss_arc_node(c2, k, 4.2718258479322815 * 4.2718258479322815, 9.674369845181288e-05, e, dk);
    ruga_gauss_arc_node(c2, k, 5.500901704467748 * 5.500901704467748, 2.9998543352743247e-07, e, dk);
    return e;
}

// rms height of the Gaussian fold field at shortening eps (0 below eps_cr).
// Newton converges quadratically (relative error e -> ~0.05 e^2), so the cost is in the number of steps. The start
// is a fit of the root itself: k(c) = sqrt(1 - c^2) P(c), P the least-squares quintic through the 12-point root
// at 500 points of c in [0.001, 0.999] (P(0) ~ sqrt(pi/2), where E|Z| k = 1; P(1) = 1 to first order);
// it is within 7.0e-4 of the root, and one Newton step brings that to 2.4e-7 (float rounding) at every c
// (tools/rugakit/reference/folds.py: fold_rms_start_fit, fold_rms_newton_error). For the cost budget this replaced six steps
// from the first-order start c + k^2 / (2 c) = 1: a sixth of the cost, the same floats to ~2 ulp.
#define RUGA_FOLD_K_P5 -0.2314246624213015
#define RUGA_FOLD_K_P4 0.4573876296108601
#define RUGA_FOLD_K_P3 -0.26466221648173566
#define RUGA_FOLD_K_P2 -0.1621935953709871
#define RUGA_FOLD_K_P1 -0.00914685929361131
#define RUGA_FOLD_K_P0 1.2107846856011673

float ruga_fold_rms(float eps, float eps_cr, float lambda)
{
    if (!(eps > eps_cr) || !(eps < 1.0))
        return 0.0;
    float c = (1.0 - eps) / (1.0 - eps_cr);
    float P = ((((RUGA_FOLD_K_P5 * c + RUGA_FOLD_K_P4) * c + RUGA_FOLD_K_P3) * c + RUGA_FOLD_K_P2) * c
               + RUGA_FOLD_K_P1) * c + RUGA_FOLD_K_P0;
    float k = sqrt(max(1.0 - c * c, 0.0)) * P;
    float dk;
    float e = ruga_gauss_arc(c, k, dk);
    k = max(k - (e - 1.0) / max(dk, 1e-12), 1e-9);
    return k * (1.0 - eps_cr) * lambda / (2.0 * M_PI);
}

// The phasor field (include/ruga/noise/phasor.h) is no Gaussian field: its slopes are those of its periodic
// profile, h = A p_r(phi), phi advancing 2 pi f across the folds, so the length condition (4) is solved for that
// profile: with p_r'(phi) = sum_{n=1..4} n r^(n-1) sin(n phi),
//     mean_phi sqrt(c^2 + kappa^2 p_r'(phi)^2) = 1,   kappa = 2 pi f A / (1 - eps_cr)                     (7)
// (r = 0, the sinusoid, is (4) itself) and the rms height is A rms(p_r). The mean by the midpoint rule on 8 nodes
// over [0, pi] (p_r'^2 is even and 2 pi periodic; the rule is exact for its mean, E[p_r'^2] = sum n^2 r^(2n-2) / 2),
// solved by Newton in u = kappa^2: sqrt(c^2 + u p^2) is concave in u, so from the first-order root
// u0 = 2 c (1 - c) / E[p_r'^2] the steps climb to the root from below; two steps are within 1.1% of SciPy's quad
// for r <= 0.5 and shortenings up to 40% (the quadrature's error; tools/rugakit/reference/folds.py, tests/shaders/
// unit_folds). Written without a loop, as ruga_gauss_arc, so OSL folds it where its inputs are constant.
void ruga_profile_arc_node(float c2, float u, float r, float s1, float s2, float s3, float s4, output float e,
                           output float du)
{
    float p = s1 + r * (2.0 * s2 + r * (3.0 * s3 + r * 4.0 * s4));
    float p2 = p * p;
    float q = sqrt(c2 + u * p2);
    e += q;
    du += 0.5 * p2 / max(q, 1e-30);
}

// (7)'s mean arc factor at u = kappa^2 and its derivative in u.
float ruga_profile_arc(float c2, float u, float r, output float du)
{
    float e = 0.0;
    du = 0.0;
    ruga_profile_arc_node(c2, u, r, 0.19509032, 0.38268343, 0.55557023, 0.70710678, e, du);
    ruga_profile_arc_node(c2, u, r, 0.55557023, 0.92387953, 0.98078528, 0.70710678, e, du);
    ruga_profile_arc_node(c2, u, r, 0.83146961, 0.92387953, 0.19509032, -0.70710678, e, du);
    ruga_profile_arc_node(c2, u, r, 0.98078528, 0.38268343, -0.83146961, -0.70710678, e, du);
    ruga_profile_arc_node(c2, u, r, 0.98078528, -0.38268343, -0.83146961, 0.70710678, e, du);
    ruga_profile_arc_node(c2, u, r, 0.83146961, -0.92387953, 0.19509032, 0.70710678, e, du);
    ruga_profile_arc_node(c2, u, r, 0.55557023, -0.92387953, 0.98078528, -0.70710678, e, du);
    ruga_profile_arc_node(c2, u, r, 0.19509032, -0.38268343, 0.55557023, -0.70710678, e, du);
    du *= 0.125;
    return e * 0.125;
}

// rms height of the phasor field with crease ratio r at shortening eps (0 below eps_cr), by (7).
float ruga_fold_profile_rms(float eps, float eps_cr, float lambda, float r)
{
    if (!(eps > eps_cr) || !(eps < 1.0))
        return 0.0;
    float c = (1.0 - eps) / (1.0 - eps_cr);
    float c2 = c * c;
    float r2 = r * r;
    float mp2 = 0.5 * (1.0 + r2 * (4.0 + r2 * (9.0 + 16.0 * r2)));  // E[p_r'^2]
    float u = 2.0 * c * (1.0 - c) / mp2;
    float du;
    for (int i = 0; i < 2; i++) {
        float e = ruga_profile_arc(c2, u, r, du);
        u -= (e - 1.0) / max(du, 1e-12);
    }
    float kappa = sqrt(max(u, 0.0));
    float rms_p = sqrt(0.5 * (1.0 + r2 * (1.0 + r2 * (1.0 + r2))));  // rms(p_r), as ruga_phasor_profile_rms
    return kappa * (1.0 - eps_cr) * lambda / (2.0 * M_PI) * rms_p;
}

// The crease ratio r of the phasor profile as the folds develop under the mechanics (phasor.h): the second
// harmonic's share grows with the steepness k A, which grows as sqrt(eps - eps_cr) past onset (3), so
//     r(eps) = crease sqrt(clamp((eps - eps_cr) / (eps_k - eps_cr), 0, 1))
// reaching `crease` at the crease onset eps_k (a neo-Hookean half-space creases at 0.354 shortening: Hong, Zhao &
// Suo 2009, Appl. Phys. Lett. 95, 111901; Hohlfeld & Mahadevan 2011; film/substrate bilayers 0.27-0.46: Diab, Zhang,
// Zhao, Gao & Kim 2013, Proc. R. Soc. A 469, 20120753) and held there past it. 0 at onset: the sinusoid.
float ruga_fold_crease_ratio(float eps, float eps_cr, float eps_k, float crease)
{
    float t = clamp((eps - eps_cr) / max(eps_k - eps_cr, 1e-6), 0.0, 1.0);
    return clamp(crease, 0.0, 0.5) * sqrt(t);
}

// The physical response: frequency f (1/lambda), rms amplitude amp at compression eps_c (the shader's
// 1/sigma2 - 1) and stretch eps_s, and the response fraction (amp over its value at full_compression,
// given as a shortening too), and the critical shortening eps_cr.
// With finite_strain, f is the carrier of (6) and f0 the small-strain (1) the impulse grid is laid out for (see
// above); without, f = f0.
// The field the amplitude is solved for: the Gabor sum's Gaussian slopes, or the phasor profile's by (7), whose
// crease ratio crease_r follows ruga_fold_crease_ratio (crease, crease_onset eps_k as a shortening).
#define RUGA_FOLD_FIELD_GAUSSIAN 0
#define RUGA_FOLD_FIELD_PROFILE 1

void ruga_physical_response_fold(float h, float r, float eps_c, float eps_s, float full, float smoothing,
                                 int finite_strain, int field, float crease, float crease_onset, output float f,
                                 output float f0, output float amp, output float response, output float eps_cr,
                                 output float crease_r)
{
    float lambda = ruga_fold_wavelength(h, r);
    f0 = clamp(1.0 / lambda, 1e-3, 1e5);  // omega's range: the noise's cell arithmetic stays in range
    float ff = finite_strain ? ruga_fold_finite_strain_factor(eps_c) : 1.0;
    float ff_full = finite_strain ? ruga_fold_finite_strain_factor(full) : 1.0;
    f = min(f0 * ff, 1e5);
    eps_cr = ruga_fold_critical_strain(r);
    float eps = max(eps_c, 0.0) / (1.0 + max(eps_c, 0.0));
    float full_eps = max(clamp(full, 0.0, 100.0) / (1.0 + clamp(full, 0.0, 100.0)), eps_cr + 1e-4);
    float lambda_full = 1.0 / min(f0 * ff_full, 1e5);
    float a, a_full;
    if (field == RUGA_FOLD_FIELD_PROFILE) {
        crease_r = ruga_fold_crease_ratio(eps, eps_cr, crease_onset, crease);
        a = ruga_fold_profile_rms(eps, eps_cr, 1.0 / f, crease_r);
        a_full = ruga_fold_profile_rms(full_eps, eps_cr, lambda_full,
                                       ruga_fold_crease_ratio(full_eps, eps_cr, crease_onset, crease));
    } else {
        crease_r = 0.0;
        a = ruga_fold_rms(eps, eps_cr, 1.0 / f);
        a_full = ruga_fold_rms(full_eps, eps_cr, lambda_full);
    }
    float soft = 1.0 / (1.0 + max(smoothing, 0.0) * max(eps_s, 0.0));
    amp = isfinite(a) ? a * soft : 0.0;
    response = a_full > 0.0 ? amp / a_full : 0.0;
}

void ruga_physical_response_finite(float h, float r, float eps_c, float eps_s, float full, float smoothing,
                                   int finite_strain, output float f, output float f0, output float amp,
                                   output float response, output float eps_cr)
{
    float crease_r;
    ruga_physical_response_fold(h, r, eps_c, eps_s, full, smoothing, finite_strain, RUGA_FOLD_FIELD_GAUSSIAN, 0.0, 0.35,
                                f, f0, amp, response, eps_cr, crease_r);
}

// ---------------------------------------------------------------------------------------------------------
// Painted skin regions: three physical materials, 0 (Film Thickness / Stiffness Ratio), 1 (Region
// Film Thickness / Region Stiffness Ratio) and 2 (Region 2 ...), blended by two masks (a primvar or a texture
// channel each) as a partition of unity:
//     w1 = clamp(region, 0, 1),  w2 = clamp(region2, 0, 1),  both scaled by 1/(w1 + w2) where w1 + w2 > 1,
//     w0 = 1 - w1 - w2
// so an RGB mask painted with R = region, G = region2, B = 1 - R - G (the base) means one material per channel.
// Non-finite masks read as 0; outside the physical model everything is material 0 (the artist curve has one).
// The weights keep their derivatives (the bump adds sum_k h_k grad w_k = (h1 - h0) grad w1 + (h2 - h0) grad w2).
void ruga_region_weights(int physical, float region, float region2, output float w0, output float w1,
                         output float w2)
{
    w1 = (physical && isfinite(region)) ? clamp(region, 0.0, 1.0) : 0.0;
    w2 = (physical && isfinite(region2)) ? clamp(region2, 0.0, 1.0) : 0.0;
    float s = w1 + w2;
    if (s > 1.0) {
        w1 /= s;
        w2 /= s;
    }
    w0 = max(1.0 - w1 - w2, 0.0);
}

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

#endif  // RUGA_DEFORM_RESPONSE_H
