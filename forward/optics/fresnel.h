#pragma once

// Fresnel coefficients of a planar dielectric interface (thesis eq. 5.8-5.16), partial and
// total reflection in one result, templated on the scalar type (double or ceres::Jet).
//
// Conventions (docs/optics.md): medium 1 holds the incident and reflected beams, medium 2
// the transmitted one. The amplitude coefficients follow the seed (= Hecht): they relate
// field components in right-handed frames (s, p = k x s, k) of each beam, with the same
// s-axis for the incident, reflected and transmitted beams. Complex amplitudes follow the
// physics time convention exp(i(k.r - omega t)); under total reflection this makes
//   r_s = (cos - i b) / (cos + i b),  r_p = (eta12^2 cos - i b) / (eta12^2 cos + i b),
//   b = sqrt(sin^2 theta_i - eta12^2), eta12 = n2 / n1,
// which is the convention that reproduces the seed's worked example (eq. 7.37, 7.39).
//
// Stable forms: every quantity is a rational function of n1 cos(theta_i), n2 cos(theta_t)
// (and of b under total reflection), never of tan or sin of theta_i +- theta_t, so normal
// incidence is not a 0/0 case (it is in eq. 5.20 and 5.27 as printed). The transmitted
// flux factors T = 4 n1 n2 cos_i cos_t / (n1 cos_i + n2 cos_t)^2 include the change of the
// beam's cross-section and equal 1 - R exactly (in exact arithmetic) while keeping their
// relative precision where T is tiny (grazing incidence).

#include "forward/optics/snell.h"

namespace facetlab::forward {

template <typename T>
struct FresnelResult {
  bool total_reflection = false;  // cos^2(theta_t) <= 0: no transmitted beam
  T cos_incident = T(1.0);
  T cos_transmitted = T(1.0);  // 0 under total reflection
  // Amplitude reflection coefficients (eq. 5.13, 5.14), complex under total reflection.
  T r_s_re = T(0.0), r_s_im = T(0.0);
  T r_p_re = T(0.0), r_p_im = T(0.0);
  // Amplitude transmission coefficients (eq. 5.15, 5.16), 0 under total reflection.
  T t_s = T(1.0), t_p = T(1.0);
  // Power (flux) reflectance |r|^2 and transmittance = 1 - reflectance.
  T reflectance_s = T(0.0), reflectance_p = T(0.0);
  T transmittance_s = T(1.0), transmittance_p = T(1.0);
  // sqrt(T_s T_p) = (n2 cos_t / n1 cos_i) t_s t_p, the S2/S3 entries of eq. 5.27.
  T transmittance_sp = T(1.0);

  T reflectance_unpolarised() const { return T(0.5) * (reflectance_s + reflectance_p); }
  T transmittance_unpolarised() const { return T(0.5) * (transmittance_s + transmittance_p); }
};

// R = r^2 and T (the flux factor, = 1 - R analytically) from whichever of the two is the
// smaller, the other as 1 minus it: both keep their relative precision (R tiny near
// normal incidence with n1 ~ n2, T tiny near grazing and critical incidence) and R + T
// rounds to 1 within an ulp. Both branches are the same analytic function, so the switch
// is invisible to derivatives.
template <typename T>
void split_power(const T& r, const T& transmittance_direct, T* reflectance, T* transmittance) {
  const T r2 = r * r;
  if (r2 < T(0.5)) {
    *reflectance = r2;
    *transmittance = T(1.0) - r2;
  } else {
    *transmittance = transmittance_direct;
    *reflectance = T(1.0) - transmittance_direct;
  }
}

// Fresnel coefficients for cos(theta_i) in [0, 1] (values outside are clamped), incident
// index n1 and transmitted-side index n2 (both > 0). Identical indices give a transparent
// interface (R = 0, T = 1) at every angle, including grazing, where the formulas are 0/0.
template <typename T>
FresnelResult<T> fresnel(T cos_incident, const T& n1, const T& n2) {
  if (cos_incident < T(0.0)) cos_incident = T(0.0);
  if (cos_incident > T(1.0)) cos_incident = T(1.0);
  FresnelResult<T> f;
  f.cos_incident = cos_incident;
  if (n1 == n2) return f;  // no interface: the defaults are the transparent case

  const T cos2_t = cos2_transmitted(cos_incident, n1, n2);
  if (!(cos2_t > T(0.0))) {
    // Total reflection (eq. 5.21-5.26). a^2 + b^2 > 0 for both polarisations whenever
    // n1 > n2, so the divisions are safe; at the critical angle b = 0 and r = 1.
    f.total_reflection = true;
    f.cos_transmitted = T(0.0);
    const T eta12 = n2 / n1;
    const T eta12_sq = eta12 * eta12;
    // b^2 = sin^2 theta_i - eta12^2 = -cos^2(theta_t) eta12^2: the same number that chose
    // this branch, so b >= 0 and b = 0 exactly where the regime switches.
    const T b = guarded_sqrt(T(-cos2_t * eta12_sq));
    // (a - i b) / (a + i b) = ((a^2 - b^2) - 2 i a b) / (a^2 + b^2)
    const T a_s = cos_incident;
    const T a_p = eta12_sq * cos_incident;
    const T norm_s = a_s * a_s + b * b;
    const T norm_p = a_p * a_p + b * b;
    f.r_s_re = (a_s * a_s - b * b) / norm_s;
    f.r_s_im = T(-2.0) * a_s * b / norm_s;
    f.r_p_re = (a_p * a_p - b * b) / norm_p;
    f.r_p_im = T(-2.0) * a_p * b / norm_p;
    f.t_s = f.t_p = T(0.0);
    f.reflectance_s = f.reflectance_p = T(1.0);  // |r| = 1 exactly
    f.transmittance_s = f.transmittance_p = f.transmittance_sp = T(0.0);
    return f;
  }

  const T cos_t = guarded_sqrt(cos2_t);
  f.cos_transmitted = cos_t;
  const T n1_ci = n1 * cos_incident, n2_ct = n2 * cos_t;  // s-polarisation terms
  const T n2_ci = n2 * cos_incident, n1_ct = n1 * cos_t;  // p-polarisation terms
  const T denominator_s = n1_ci + n2_ct;                  // > 0: n2_ct > 0 at grazing when n1 != n2
  const T denominator_p = n2_ci + n1_ct;
  // The numerators n1 cos_i - n2 cos_t and n2 cos_i - n1 cos_t cancel when n1 ~ n2;
  // multiplying by the denominators and using Snell (n1 sin_i = n2 sin_t) turns them into
  // products of exact differences: (n1 cos_i)^2 - (n2 cos_t)^2 = n1^2 - n2^2 and
  // (n2 cos_i)^2 - (n1 cos_t)^2 = (n2^2 - n1^2) (n2^2 cos_i^2 - n1^2 sin_i^2) / n2^2.
  // The last factor is the one that vanishes at Brewster's angle.
  const T sin2_i = (T(1.0) - cos_incident) * (T(1.0) + cos_incident);
  const T brewster_factor = n2_ci * n2_ci - n1 * n1 * sin2_i;
  f.r_s_re = (n1 - n2) * (n1 + n2) / (denominator_s * denominator_s);
  f.r_p_re = (n2 - n1) * (n2 + n1) * brewster_factor / (n2 * n2 * denominator_p * denominator_p);
  f.t_s = T(2.0) * n1_ci / denominator_s;
  f.t_p = T(2.0) * n1_ci / denominator_p;
  const T four_products = T(4.0) * n1_ci * n2_ct;  // = 4 n1 n2 cos_i cos_t
  split_power(f.r_s_re, four_products / (denominator_s * denominator_s), &f.reflectance_s,
              &f.transmittance_s);
  split_power(f.r_p_re, four_products / (denominator_p * denominator_p), &f.reflectance_p,
              &f.transmittance_p);
  f.transmittance_sp = four_products / (denominator_s * denominator_p);
  return f;
}

// The total-reflection retardance delta = delta_par - delta_perp of eq. 5.24-5.26, with
// eq. 5.25 corrected (its last term is eta12^2, not 1; see docs/optics.md). In the
// convention of this file delta = arg(r_s) - arg(r_p) and the Mueller matrix is
// [[cos, sin], [-sin, cos]] in the (S2, S3) block (eq. 7.37). Only meaningful under total
// reflection (sin theta_i >= eta12); returns 0 below the critical angle.
template <typename T>
T total_reflection_retardance(const T& cos_incident, const T& n1, const T& n2) {
  using std::atan2;
  const T eta12 = n2 / n1;
  const T eta12_sq = eta12 * eta12;
  const T sin2_i = (T(1.0) - cos_incident) * (T(1.0) + cos_incident);
  if (!(sin2_i > eta12_sq)) return T(0.0);
  const T b = guarded_sqrt(sin2_i - eta12_sq);
  const T delta_par = atan2(T(2.0) * eta12_sq * cos_incident * b,
                            eta12_sq * eta12_sq * cos_incident * cos_incident - sin2_i + eta12_sq);
  const T delta_perp =
      atan2(T(2.0) * cos_incident * b, cos_incident * cos_incident - sin2_i + eta12_sq);
  return delta_par - delta_perp;
}

}  // namespace facetlab::forward
