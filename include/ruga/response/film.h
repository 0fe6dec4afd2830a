// SPDX-License-Identifier: BSD-3-Clause
// Copyright Contributors to the Ruga Project.
//
// The physical response (response_model "physical"): a stiff film of thickness h and plane-strain modulus Ebar_f
// bonded to a thick compliant foundation Ebar_s (r = Ebar_f / Ebar_s), compressed across the folds. The equations,
// numbered as in docs/derivations/fold-response.md (where they are derived, with the literature and the
// measurements):
//   (1) wavelength            lambda = 2 pi h (r / 3)^(1/3)          (Chen & Hutchinson 2004, J. Appl. Mech. 71,
//   (2) critical shortening   eps_cr = (3 / r)^(2/3) / 4              597, Eq. 2-4; Cerda & Mahadevan 2003, Eq. 3)
//   (3) amplitude             A = h sqrt(eps / eps_cr - 1)            (Chen & Hutchinson 2004, Eq. 6; Huang, Hong
//                                                                     & Suo 2005, JMPS 53, 2101, Eq. 29)
//   (4) the length condition that (3) is the first order of, solved exactly: the folds take up the compressed
//       length (Pocivavsek et al. 2008, Science 320, 912), mean_theta sqrt(c^2 + kappa^2 sin^2 theta) = 1 with
//       c = (1 - eps) / (1 - eps_cr), for the slopes of the field the shader draws: Gaussian (the Gabor sum,
//       ruga_fold_rms) or the phasor profile's, (7) (ruga_fold_profile_rms);
//   (6) the finite-strain carrier on the rest pose, f = f0 (1 + xi)^(1/3), xi = 5 eps_c (1 + eps_c) / 32 (Jiang,
//       Khang, Song, Huang & Rogers 2007, PNAS 104, 15607, Eq. 2-4, (5) there), the impulse grid staying laid out
//       for f0 so the folds stay anchored.
// eps is the shortening 1 - sigma2 of the mechanics literature; the shader's compression eps_c = 1/sigma2 - 1
// converts as eps = eps_c / (1 + eps_c). The noise lives on Pref, so (1) is a rest-pose wavelength. Mapped onto the
// artist controls: omega = 1 / lambda, and the strain response is A(eps) / A(full_compression).

#ifndef RUGA_RESPONSE_FILM_H
#define RUGA_RESPONSE_FILM_H

// (6): the rest-pose frequency factor (1 + xi)^(1/3) at the shader's compression eps_c (1 for eps_c <= 0).
float ruga_fold_finite_strain_factor(float eps_c)
{
    float e = max(eps_c, 0.0);
    return cbrt(1.0 + 5.0 * e * (1.0 + e) / 32.0);
}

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

// (4) for the Gabor sum, whose slopes are Gaussian: the rms slope s across the folds (rest units) makes
// E_Z sqrt(c^2 + kappa^2 Z^2) = 1, kappa = s / (1 - eps_cr), Z ~ N(0, 1), and the rms height is s lambda / (2 pi).
// E_Z by 12-point Gauss-Hermite quadrature (Abramowitz & Stegun 25.4.46; the six positive nodes of NumPy's
// hermegauss with doubled weights), kappa by Newton. The sinusoid's (4), the reference this is checked against, is
// ruga_test_fold_amplitude (tests/shaders/include/ruga_test/helpers.h; tests/shaders/unit_folds).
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

// rms height of the Gaussian fold field at shortening eps (0 below eps_cr). One Newton step from a fit of the root
// itself, k(c) = sqrt(1 - c^2) P(c) with P the least-squares quintic below (within 7.0e-4 of the root; the step
// brings it to float rounding, 2.4e-7: rugakit.reference.folds.fold_rms_start_fit, fold_rms_newton_error).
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

// (7), (4) for the phasor field (noise/phasor.h): its slopes are those of its periodic profile h = A p_r(phi), so
// mean_phi sqrt(c^2 + kappa^2 p_r'(phi)^2) = 1, kappa = 2 pi f A / (1 - eps_cr), p_r'(phi) = sum_{n=1..4} n r^(n-1)
// sin(n phi), and the rms height is A rms(p_r). The mean by the midpoint rule on 8 nodes over [0, pi] (exact for
// the mean of p_r'^2), Newton in u = kappa^2 from the first-order root u0 = 2 c (1 - c) / E[p_r'^2], two steps
// (within 1.1% of SciPy's quad for r <= 0.5 and shortenings up to 40%: tests/shaders/unit_folds). Written without a
// loop, as ruga_gauss_arc, so OSL folds it where its inputs are constant.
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

// The crease ratio r of the phasor profile as the folds develop: the second harmonic's share grows with the
// steepness k A, which grows as sqrt(eps - eps_cr) past onset (3), so
//     r(eps) = crease sqrt(clamp((eps - eps_cr) / (eps_k - eps_cr), 0, 1))
// reaching `crease` at the crease onset eps_k (a neo-Hookean half-space creases at 0.354 shortening: Hong, Zhao &
// Suo 2009, Appl. Phys. Lett. 95, 111901; film/substrate bilayers at 0.27-0.46: Diab, Zhang, Zhao, Gao & Kim 2013,
// Proc. R. Soc. A 469, 20120753) and held there past it. 0 at onset: the sinusoid.
float ruga_fold_crease_ratio(float eps, float eps_cr, float eps_k, float crease)
{
    float t = clamp((eps - eps_cr) / max(eps_k - eps_cr, 1e-6), 0.0, 1.0);
    return clamp(crease, 0.0, 0.5) * sqrt(t);
}

// The field the amplitude is solved for: the Gabor sum's Gaussian slopes, or the phasor profile's by (7).
#define RUGA_FOLD_FIELD_GAUSSIAN 0
#define RUGA_FOLD_FIELD_PROFILE 1

// The physical response: frequency f (1/lambda; with finite_strain the carrier of (6), f0 the small-strain (1) the
// impulse grid is laid out for; without, f = f0), rms amplitude amp at compression eps_c (the shader's
// 1/sigma2 - 1) and stretch eps_s, the response fraction (amp over its value at full_compression, given as a
// compression too), the critical shortening eps_cr and, for the profile field, its crease ratio crease_r
// (ruga_fold_crease_ratio with crease and crease_onset, a shortening).
void ruga_physical_response(float h, float r, float eps_c, float eps_s, float full, float smoothing,
                            int finite_strain, int field, float crease, float crease_onset, output float f,
                            output float f0, output float amp, output float response, output float eps_cr,
                            output float crease_r)
{
    float lambda = ruga_fold_wavelength(h, r);
    f0 = clamp(1.0 / lambda, 1e-3, 1e5);  // omega's range: the noise's cell arithmetic stays in range
    float ff = finite_strain != 0 ? ruga_fold_finite_strain_factor(eps_c) : 1.0;
    float ff_full = finite_strain != 0 ? ruga_fold_finite_strain_factor(full) : 1.0;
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

#endif  // RUGA_RESPONSE_FILM_H
