// Tests of the optics kernel: forward/optics/{snell,fresnel,mueller,stokes_frame}.h.
// Sources of the expected values: seed thesis ch. 5 and the worked example of ch. 7.4
// (eq. 7.36-7.43), closed forms derived in the comments, and conservation laws.

#include <cmath>
#include <complex>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "forward/optics/fresnel.h"
#include "forward/optics/mueller.h"
#include "forward/optics/snell.h"
#include "forward/optics/stokes_frame.h"

#if __has_include(<ceres/jet.h>)
#include <ceres/jet.h>
#define FACETLAB_HAVE_CERES_JET 1
#endif

namespace facetlab::forward {
namespace {

constexpr double kPi = 3.14159265358979323846;
using V3 = Vec3<double>;
using V4 = Vec4<double>;
using M4 = Mat4<double>;

const std::vector<double> kIndexRatios = {1.0001, 1.2, 1.5, 2.0, 2.42, 2.7};

V3 random_unit(std::mt19937& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  V3 v(g(rng), g(rng), g(rng));
  return v.normalized();
}

// A physical Stokes vector (degree of polarisation <= 1) with S0 in [0.5, 1.5].
V4 random_stokes(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const V3 axis = random_unit(rng);
  const double s0 = 0.5 + u(rng);
  const double degree = u(rng);
  V4 s;
  s << s0, s0 * degree * axis;
  return s;
}

V3 unit_perpendicular(const V3& k, std::mt19937& rng) {
  const V3 r = random_unit(rng);
  return (r - r.dot(k) * k).normalized();
}

// ---------------------------------------------------------------- Snell (eq. 5.4-5.7)

TEST(OpticsSnell, ReflectMirrorsTheNormalComponent) {
  // 5.4 with eta_i = eta_o and 5.5 with sigma = -1: the normal component flips.
  const V3 v(0.6, 0.0, -0.8);
  const V3 r = Reflect(v, V3(0.0, 0.0, 1.0));
  EXPECT_NEAR((r - V3(0.6, 0.0, 0.8)).norm(), 0.0, 1e-16);
  const V3 r_flipped = Reflect(v, V3(0.0, 0.0, -1.0));  // either normal orientation
  EXPECT_NEAR((r_flipped - r).norm(), 0.0, 1e-16);
}

TEST(OpticsSnell, RefractSatisfiesVectorSnellFromBothSides) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int refracted = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const V3 v = random_unit(rng);
    const V3 n = random_unit(rng);  // any orientation relative to v
    const double eta_i = 1.0 + 1.7 * u(rng), eta_o = 1.0 + 1.7 * u(rng);
    V3 v_t;
    if (!Refract(v, n, eta_i, eta_o, &v_t)) {
      // Total internal reflection only where eq. 5.8 has no real solution.
      const double sin_i = v.cross(n).norm();
      EXPECT_GE(eta_i * sin_i, eta_o * (1.0 - 1e-12));
      continue;
    }
    ++refracted;
    EXPECT_NEAR(v_t.norm(), 1.0, 1e-14);                                          // 5.3
    EXPECT_NEAR((eta_i * n.cross(v) - eta_o * n.cross(v_t)).norm(), 0.0, 1e-14);  // 5.4
    EXPECT_GE(n.dot(v) * n.dot(v_t), 0.0);                                        // 5.5
  }
  EXPECT_GT(refracted, 1000);
}

TEST(OpticsSnell, TotalInternalReflectionStartsAtTheCriticalAngle) {
  // eq. 5.21: theta_c = asin(1/1.5) for glass to air.
  const double theta_c = std::asin(1.0 / 1.5);
  const V3 n(0.0, 0.0, 1.0);
  for (double offset : {-1e-9, 1e-9}) {
    const double theta = theta_c + offset;
    const V3 v(std::sin(theta), 0.0, std::cos(theta));  // inside, heading out through +z
    V3 v_t;
    EXPECT_EQ(Refract(v, n, 1.5, 1.0, &v_t), offset < 0) << offset;
  }
}

// ---------------------------------------------------------------- Fresnel (eq. 5.13-5.16)

TEST(OpticsFresnel, NormalIncidenceMatchesClosedForm) {
  // At normal incidence R = ((n2 - n1) / (n2 + n1))^2 for both polarisations, from either
  // side; r_s = (n1 - n2)/(n1 + n2) = -r_p (5.13, 5.14 with cos = 1).
  for (double n : kIndexRatios) {
    const double r0 = (n - 1.0) / (n + 1.0);
    for (bool from_inside : {false, true}) {
      const double n1 = from_inside ? n : 1.0, n2 = from_inside ? 1.0 : n;
      const FresnelResult<double> f = fresnel(1.0, n1, n2);
      EXPECT_FALSE(f.total_reflection);
      EXPECT_NEAR(f.reflectance_s, r0 * r0, 1e-16);
      EXPECT_NEAR(f.reflectance_p, r0 * r0, 1e-16);
      EXPECT_NEAR(f.r_s_re, (n1 - n2) / (n1 + n2), 1e-16);
      EXPECT_NEAR(f.r_p_re, (n2 - n1) / (n1 + n2), 1e-16);
      EXPECT_NEAR(f.transmittance_s, 1.0 - r0 * r0, 1e-15);
    }
  }
  // n = 1.5: T = 1 - 0.04 = 0.96, the entries of eq. 7.36.
  EXPECT_NEAR(fresnel(1.0, 1.0, 1.5).transmittance_sp, 0.96, 1e-15);
}

TEST(OpticsFresnel, ReflectanceAndTransmittanceSumToOneEverywhere) {
  // Energy conservation at a clear interface: R + T = 1 for s and p, every angle (the
  // endpoints 0 and 90 degrees included), every ratio in [1.0001, 2.7], both sides.
  for (double n : kIndexRatios) {
    for (bool from_inside : {false, true}) {
      const double n1 = from_inside ? n : 1.0, n2 = from_inside ? 1.0 : n;
      for (int i = 0; i <= 900; ++i) {
        const double theta = 0.5 * kPi * i / 900.0;
        const FresnelResult<double> f = fresnel(std::cos(theta), n1, n2);
        ASSERT_TRUE(std::isfinite(f.reflectance_s) && std::isfinite(f.reflectance_p));
        EXPECT_NEAR(f.reflectance_s + f.transmittance_s, 1.0, 4.5e-16) << n << " " << theta;
        EXPECT_NEAR(f.reflectance_p + f.transmittance_p, 1.0, 4.5e-16) << n << " " << theta;
        EXPECT_GE(f.reflectance_s, 0.0);
        EXPECT_LE(f.reflectance_s, 1.0);
        EXPECT_GE(f.transmittance_p, 0.0);
        EXPECT_LE(f.transmittance_sp, 1.0);
      }
    }
  }
}

TEST(OpticsFresnel, MatchesTheAngleFormsAwayFromTheirSingularities) {
  // Independent closed forms (Hecht; the transmittances are the prefactors of eq. 5.27):
  // R_s = sin^2(ti - tt) / sin^2(ti + tt), R_p = tan^2(ti - tt) / tan^2(ti + tt),
  // T_s = sin 2ti sin 2tt / sin^2(ti + tt), T_p = T_s / cos^2(ti - tt).
  for (double theta_deg : {10.0, 30.0, 50.0, 70.0, 85.0}) {
    const double ti = theta_deg * kPi / 180.0;
    const double tt = std::asin(std::sin(ti) / 1.5);
    const FresnelResult<double> f = fresnel(std::cos(ti), 1.0, 1.5);
    const double sp = std::sin(ti + tt), sm = std::sin(ti - tt);
    EXPECT_NEAR(f.reflectance_s, sm * sm / (sp * sp), 1e-14);
    const double tp = std::tan(ti + tt), tm = std::tan(ti - tt);
    EXPECT_NEAR(f.reflectance_p, tm * tm / (tp * tp), 1e-14);
    const double ts = std::sin(2 * ti) * std::sin(2 * tt) / (sp * sp);
    EXPECT_NEAR(f.transmittance_s, ts, 1e-14);
    EXPECT_NEAR(f.transmittance_p, ts / std::pow(std::cos(ti - tt), 2), 1e-14);
    // Amplitude forms: r_s = -sin(ti - tt)/sin(ti + tt), r_p = tan(ti - tt)/tan(ti + tt).
    EXPECT_NEAR(f.r_s_re, -sm / sp, 1e-14);
    EXPECT_NEAR(f.r_p_re, tm / tp, 1e-14);
  }
}

TEST(OpticsFresnel, BrewsterAngleZeroesRp) {
  // r_p = 0 at tan(theta_B) = n2 / n1, from either side; r_p changes sign across it.
  for (double n : kIndexRatios) {
    for (bool from_inside : {false, true}) {
      const double n1 = from_inside ? n : 1.0, n2 = from_inside ? 1.0 : n;
      const double theta_b = std::atan(n2 / n1);
      const FresnelResult<double> f = fresnel(std::cos(theta_b), n1, n2);
      EXPECT_NEAR(f.r_p_re, 0.0, 1e-15) << n << " " << from_inside;
      EXPECT_GT(f.reflectance_s, 0.0);
      const double below = fresnel(std::cos(theta_b - 1e-3), n1, n2).r_p_re;
      const double above = fresnel(std::cos(theta_b + 1e-3), n1, n2).r_p_re;
      EXPECT_LT(below * above, 0.0);
    }
  }
}

TEST(OpticsFresnel, GrazingIncidenceReflectsEverything) {
  // cos(theta_i) -> 0 from outside: r_s, r_p -> -1 (5.13, 5.14), R -> 1, T -> 0.
  for (double n : kIndexRatios) {
    const FresnelResult<double> f = fresnel(0.0, 1.0, n);
    EXPECT_FALSE(f.total_reflection);
    EXPECT_EQ(f.reflectance_s, 1.0);
    EXPECT_EQ(f.reflectance_p, 1.0);
    EXPECT_EQ(f.transmittance_s, 0.0);
    EXPECT_EQ(f.transmittance_p, 0.0);
    EXPECT_NEAR(f.r_p_re, -1.0, 1e-14);
    EXPECT_NEAR(f.r_s_re, -1.0, 1e-14);
    // Slightly off grazing: T_s = 4x / (1 + x)^2 with x = cos_i / (n cos_t), so
    // 1 - R_s = 4x (1 - 2x + O(x^2)): R -> 1 linearly in cos_i.
    const double c = 1e-8;
    const FresnelResult<double> g = fresnel(c, 1.0, n);
    const double cos_t = std::sqrt(1.0 - (1.0 - c * c) / (n * n));
    const double x = c / (n * cos_t);
    EXPECT_NEAR((1.0 - g.reflectance_s) / (4.0 * x), 1.0, 3.0 * x);
    EXPECT_NEAR(g.reflectance_s + g.transmittance_s, 1.0, 4.5e-16);
  }
  // From inside, grazing is deep in total reflection: r = -1 (a = 0 in (a - ib)/(a + ib)).
  const FresnelResult<double> inside = fresnel(0.0, 1.5, 1.0);
  EXPECT_TRUE(inside.total_reflection);
  EXPECT_EQ(inside.r_s_re, -1.0);
  EXPECT_EQ(inside.r_p_re, -1.0);
}

// The largest cos(theta_i) for which cos2_transmitted reports total reflection (<= 0):
// the double-precision critical angle, found by stepping ulps from the nominal value.
double critical_cos(double n1, double n2) {
  double c = std::sqrt(1.0 - (n2 / n1) * (n2 / n1));
  while (cos2_transmitted(c, n1, n2) > 0.0) c = std::nextafter(c, 0.0);
  while (cos2_transmitted(std::nextafter(c, 2.0), n1, n2) <= 0.0) c = std::nextafter(c, 2.0);
  return c;
}

TEST(OpticsFresnel, ExactlyTheCriticalAngleIsTotalAndFinite) {
  for (double n : kIndexRatios) {
    const double c = critical_cos(n, 1.0);
    const FresnelResult<double> at = fresnel(c, n, 1.0);
    EXPECT_TRUE(at.total_reflection);
    EXPECT_EQ(at.reflectance_s, 1.0);
    EXPECT_EQ(at.reflectance_p, 1.0);
    EXPECT_EQ(at.transmittance_s, 0.0);
    // At the critical angle b = 0: r_s = r_p = 1, no phase yet (eq. 5.24-5.26 give 0).
    EXPECT_NEAR(at.r_s_re, 1.0, 1e-7);
    EXPECT_NEAR(at.r_p_re, 1.0, 1e-7);
    // One ulp below: partial reflection with cos_t ~ sqrt(ulp) ~ 1e-8 and
    // 1 - R ~ 4 cos_t / cos_i ~ 3e-6 (cos_i = 0.014 for n = 1.0001): continuous,
    // with the infinite slope of the physics; the Mueller matrix is continuous across the
    // regime switch as well (one formula for both, mueller.h).
    const double c_below = std::nextafter(c, 2.0);
    const FresnelResult<double> below = fresnel(c_below, n, 1.0);
    EXPECT_FALSE(below.total_reflection);
    EXPECT_TRUE(std::isfinite(below.reflectance_s) && std::isfinite(below.transmittance_p));
    const double cos_t_below = std::sqrt(cos2_transmitted(c_below, n, 1.0));
    // 1 - R_s ~ 4 (n2/n1) cos_t / cos_i and 1 - R_p ~ 4 (n1/n2) cos_t / cos_i: twice the
    // larger leading term bounds both.
    const double bound = 2.0 * 4.0 * n * cos_t_below / c;
    EXPECT_NEAR(below.reflectance_s, 1.0, bound);
    EXPECT_NEAR(below.reflectance_p, 1.0, bound);
    const M4 jump = mueller_reflection(at) - mueller_reflection(below);
    EXPECT_LT(jump.cwiseAbs().maxCoeff(), bound) << n;
  }
}

TEST(OpticsFresnel, NormalIncidenceLimitIsContinuous) {
  // theta = 1e-7 differs from theta = 0 by O(theta^2) = 1e-14 relative.
  for (double n : kIndexRatios) {
    for (bool from_inside : {false, true}) {
      const double n1 = from_inside ? n : 1.0, n2 = from_inside ? 1.0 : n;
      const FresnelResult<double> f0 = fresnel(1.0, n1, n2);
      const FresnelResult<double> f1 = fresnel(std::cos(1e-7), n1, n2);
      auto rel = [](double a, double b) { return std::abs(a - b) / std::abs(a); };
      EXPECT_LT(rel(f0.reflectance_s, f1.reflectance_s), 1e-12);
      EXPECT_LT(rel(f0.reflectance_p, f1.reflectance_p), 1e-12);
      EXPECT_LT(rel(f0.transmittance_s, f1.transmittance_s), 1e-12);
      EXPECT_LT(rel(f0.transmittance_sp, f1.transmittance_sp), 1e-12);
      EXPECT_LT(rel(f0.r_p_re, f1.r_p_re), 1e-12);
    }
  }
}

TEST(OpticsFresnel, NearlyEqualIndicesKeepRelativePrecision) {
  // n = 1.0001: R = (0.0001 / 2.0001)^2 = 2.4997500374...e-9 at normal incidence.
  const double r0 = 0.0001 / 2.0001;
  EXPECT_NEAR(fresnel(1.0, 1.0, 1.0001).reflectance_s / (r0 * r0), 1.0, 1e-9);
  // Identical indices: no interface, even at grazing where the formulas are 0/0.
  for (double c : {0.0, 0.3, 1.0}) {
    const FresnelResult<double> f = fresnel(c, 1.5, 1.5);
    EXPECT_EQ(f.reflectance_s, 0.0);
    EXPECT_EQ(f.transmittance_p, 1.0);
  }
}

TEST(OpticsFresnel, TotalReflectionMatchesComplexFresnel) {
  // Independent evaluation of eq. 5.13-5.14 in complex arithmetic, with
  // cos(theta_t) = +i sqrt(sin^2 theta_t - 1): the sign for which the transmitted wave
  // exp(i (k.r - w t)) decays away from the interface (docs/optics.md).
  for (double n : {1.3, 1.5, 2.42}) {
    for (double theta_deg : {45.0, 60.0, 80.0, 89.0}) {
      const double ti = theta_deg * kPi / 180.0;
      if (n * std::sin(ti) <= 1.0) continue;
      const std::complex<double> cos_t(0.0, std::sqrt(n * n * std::sin(ti) * std::sin(ti) - 1.0));
      const double ci = std::cos(ti);
      const std::complex<double> rs = (n * ci - cos_t) / (n * ci + cos_t);
      const std::complex<double> rp = (ci - n * cos_t) / (ci + n * cos_t);
      const FresnelResult<double> f = fresnel(ci, n, 1.0);
      ASSERT_TRUE(f.total_reflection);
      EXPECT_NEAR(f.r_s_re, rs.real(), 1e-14);
      EXPECT_NEAR(f.r_s_im, rs.imag(), 1e-14);
      EXPECT_NEAR(f.r_p_re, rp.real(), 1e-14);
      EXPECT_NEAR(f.r_p_im, rp.imag(), 1e-14);
      // delta of eq. 5.24-5.26 (5.25 corrected) is arg(r_s) - arg(r_p) in this convention.
      const double delta = total_reflection_retardance(ci, n, 1.0);
      EXPECT_NEAR(std::remainder(delta - (std::arg(rs) - std::arg(rp)), 2 * kPi), 0.0, 1e-13);
    }
  }
}

TEST(OpticsFresnel, PrintedEq525IsWrongAndTheCorrectionGivesEq737) {
  // Worked example: theta_i = 45 deg inside n = 1.5 glass (eq. 7.37: cos delta = 0.800,
  // |sin delta| = 0.600). With eta12 = 2/3 and b = sqrt(1/2 - 4/9) = sqrt(1/18):
  // delta_perp = atan2(2 cos b, cos^2 - sin^2 + eta12^2) = atan2(1/3, 4/9) = atan(3/4),
  // delta_par = atan2(2 eta12^2 cos b, eta12^4 cos^2 - b^2) = atan2(4/27, 7/162),
  // delta = atan(24/7) - atan(3/4) = atan(3/4) = 36.87 deg: cos 0.8, sin 0.6 exactly.
  const double ci = std::cos(kPi / 4.0);
  const double delta = total_reflection_retardance(ci, 1.5, 1.0);
  EXPECT_NEAR(std::cos(delta), 0.8, 1e-15);
  EXPECT_NEAR(std::sin(delta), 0.6, 1e-15);
  // Eq. 5.25 as printed ("... cos^2 - sin^2 + 1") gives delta_perp = atan(1/3) and
  // delta = 55.30 deg (cos 0.569, sin 0.822), which does not reproduce eq. 7.37.
  const double eta = 1.0 / 1.5, si = std::sin(kPi / 4.0);
  const double b = std::sqrt(si * si - eta * eta);
  const double delta_par =
      std::atan2(2 * eta * eta * ci * b, std::pow(eta, 4) * ci * ci - si * si + eta * eta);
  const double delta_perp_printed = std::atan2(2 * ci * b, ci * ci - si * si + 1.0);
  const double delta_printed = delta_par - delta_perp_printed;
  EXPECT_NEAR(delta_printed * 180.0 / kPi, 55.30, 0.005);
  EXPECT_GT(std::abs(std::cos(delta_printed) - 0.8), 0.2);
}

// ---------------------------------------------------------------- Mueller (eq. 5.20-5.29)

// Eq. 5.20 as printed, evaluated where it is not 0/0.
M4 printed_eq_5_20(double ti, double tt) {
  const double tp = ti + tt, tm = ti - tt;
  const double k = std::pow(std::tan(tm), 2) / (2.0 * std::pow(std::sin(tp), 2));
  const double cm2 = std::pow(std::cos(tm), 2), cp2 = std::pow(std::cos(tp), 2);
  M4 m = M4::Zero();
  m(0, 0) = m(1, 1) = cm2 + cp2;
  m(0, 1) = m(1, 0) = cm2 - cp2;
  m(2, 2) = m(3, 3) = -2.0 * std::cos(tp) * std::cos(tm);
  return k * m;
}

// Eq. 5.27 as printed (theta_r read as theta_t), evaluated where it is not 0/0.
M4 printed_eq_5_27(double ti, double tt) {
  const double tp = ti + tt, tm = ti - tt;
  const double cm2 = std::pow(std::cos(tm), 2);
  const double k = std::sin(2 * ti) * std::sin(2 * tt) / (2.0 * std::pow(std::sin(tp), 2) * cm2);
  M4 m = M4::Zero();
  m(0, 0) = m(1, 1) = cm2 + 1.0;
  m(0, 1) = m(1, 0) = cm2 - 1.0;
  m(2, 2) = m(3, 3) = 2.0 * std::cos(tm);
  return k * m;
}

TEST(OpticsMueller, ReflectionAndTransmissionMatchPrintedFormsAwayFromNormal) {
  for (bool from_inside : {false, true}) {
    const double n1 = from_inside ? 1.5 : 1.0, n2 = from_inside ? 1.0 : 1.5;
    for (double theta_deg : {5.0, 20.0, 35.0, 40.0, 60.0, 80.0}) {
      const double ti = theta_deg * kPi / 180.0;
      if (n1 * std::sin(ti) >= n2) continue;
      const double tt = std::asin(n1 * std::sin(ti) / n2);
      const FresnelResult<double> f = fresnel(std::cos(ti), n1, n2);
      EXPECT_LT((mueller_reflection(f) - printed_eq_5_20(ti, tt)).cwiseAbs().maxCoeff(), 1e-13)
          << theta_deg;
      EXPECT_LT((mueller_transmission(f) - printed_eq_5_27(ti, tt)).cwiseAbs().maxCoeff(), 1e-13)
          << theta_deg;
    }
  }
}

TEST(OpticsMueller, TotalReflectionIsTheRetarderOfEq522) {
  for (double n : {1.3, 1.5, 2.0, 2.7}) {
    for (double theta_deg : {50.0, 65.0, 80.0, 89.9}) {
      const double ci = std::cos(theta_deg * kPi / 180.0);
      const FresnelResult<double> f = fresnel(ci, n, 1.0);
      if (!f.total_reflection) continue;
      const M4 expected = mueller_total_reflection(total_reflection_retardance(ci, n, 1.0));
      EXPECT_LT((mueller_reflection(f) - expected).cwiseAbs().maxCoeff(), 1e-14);
    }
  }
}

TEST(OpticsMueller, TotalReflectionPreservesFluxAndPolarisationDegree) {
  std::mt19937 rng(11);
  const M4 m = mueller_reflection(fresnel(std::cos(60.0 * kPi / 180.0), 2.42, 1.0));
  for (int i = 0; i < 200; ++i) {
    const V4 s = random_stokes(rng);
    const V4 out = m * s;
    EXPECT_NEAR(out(0), s(0), 1e-15);
    EXPECT_NEAR(degree_of_polarisation(out), degree_of_polarisation(s), 1e-14);
  }
}

TEST(OpticsMueller, RotationConventionAndGroupProperties) {
  // Linear polarisation at angle alpha from s (E = (cos a, sin a)): S = (1, cos 2a,
  // sin 2a, 0). In the frame turned by omega it is at alpha - omega (docs/optics.md).
  const double alpha = 0.4, omega = 0.25;
  const V4 s(1.0, std::cos(2 * alpha), std::sin(2 * alpha), 0.0);
  const V4 expected(1.0, std::cos(2 * (alpha - omega)), std::sin(2 * (alpha - omega)), 0.0);
  EXPECT_LT((mueller_rotation(omega) * s - expected).norm(), 1e-15);
  // R(a) R(b) = R(a + b); R(pi) = I (a frame turned by 180 degrees is the same frame).
  EXPECT_LT(
      (mueller_rotation(0.3) * mueller_rotation(0.5) - mueller_rotation(0.8)).cwiseAbs().maxCoeff(),
      1e-15);
  EXPECT_LT((mueller_rotation(kPi) - M4::Identity()).cwiseAbs().maxCoeff(), 1e-15);
  // Eq. 5.28 leaves a rotation-invariant element (normal-incidence transmission) alone.
  const M4 m_t = mueller_transmission(fresnel(1.0, 1.0, 1.5));
  EXPECT_LT((rotated_mueller(m_t, 0.7) - m_t).cwiseAbs().maxCoeff(), 1e-15);
}

// ---------------------------------------------------------------- Stokes frames, interact

TEST(OpticsStokesFrame, FluxIsConservedAndPolarisationStaysPhysical) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int transmitted = 0, total = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    const V3 normal = random_unit(rng);
    V3 k = random_unit(rng);
    const bool from_inside = k.dot(normal) > 0.0;
    const V3 s_axis = unit_perpendicular(k, rng);
    const V4 stokes = random_stokes(rng);
    const double n = 1.0001 + 1.6999 * u(rng);
    const InterfaceResult<double> r = interact(k, s_axis, stokes, normal, n, 1.0, from_inside);
    const double out = r.reflected.stokes(0) + r.transmitted.stokes(0);
    EXPECT_NEAR(out, stokes(0), 2e-15 * stokes(0));  // energy bookkeeping
    EXPECT_LE(degree_of_polarisation(r.reflected.stokes), 1.0 + 1e-12);
    EXPECT_LE(r.reflected.stokes(0), stokes(0) * (1.0 + 1e-15));
    EXPECT_NEAR(r.reflected.s_axis.norm(), 1.0, 1e-14);
    EXPECT_NEAR(r.reflected.s_axis.dot(r.reflected.direction), 0.0, 1e-14);
    EXPECT_NEAR((r.reflected.direction - Reflect(k, normal)).norm(), 0.0, 1e-15);
    if (r.total_reflection) {
      ++total;
      EXPECT_TRUE(from_inside);
      EXPECT_NEAR(r.reflected.stokes(0), stokes(0), 1e-15);
      continue;
    }
    ++transmitted;
    EXPECT_LE(degree_of_polarisation(r.transmitted.stokes), 1.0 + 1e-12);
    EXPECT_NEAR(r.transmitted.s_axis.dot(r.transmitted.direction), 0.0, 1e-14);
    const double n_i = from_inside ? n : 1.0, n_o = from_inside ? 1.0 : n;
    EXPECT_NEAR((n_i * normal.cross(k) - n_o * normal.cross(r.transmitted.direction)).norm(), 0.0,
                1e-14);
    // The Mueller matrix including R(omega) reproduces the Stokes vector.
    EXPECT_LT((r.transmitted.mueller * stokes - r.transmitted.stokes).norm(), 1e-14);
  }
  EXPECT_GT(transmitted, 1000);
  EXPECT_GT(total, 100);
}

TEST(OpticsStokesFrame, OmegaIsPositiveFromSTowardP) {
  // Incoming k = -z with s = x, so p = k x s = -y. A plane of incidence whose s-axis is s
  // turned by +30 degrees toward p: s_poi = (cos 30, -sin 30, 0) = normalise(k x n) for
  // n = (sin 30 sin t, cos 30 sin t, cos t) (k x n = (n_y, -n_x, 0)).
  const double w = 30.0 * kPi / 180.0, t = 0.5;
  const V3 k(0, 0, -1), s(1, 0, 0);
  const V3 n(std::sin(w) * std::sin(t), std::cos(w) * std::sin(t), std::cos(t));
  const InterfaceResult<double> r = interact(k, s, V4(1, 1, 0, 0), n, 1.5, 1.0, false);
  EXPECT_NEAR(r.rotation.omega(), w, 1e-15);
  EXPECT_NEAR((r.reflected.s_axis - V3(std::cos(w), -std::sin(w), 0)).norm(), 0.0, 1e-15);
  // s-polarised light (alpha = 0) is at alpha = -omega in the new frame: S1 = cos 2w,
  // S2 = -sin 2w before the Fresnel matrices act.
  const V4 in_plane = r.rotation.mueller() * V4(1, 1, 0, 0);
  EXPECT_NEAR(in_plane(1), std::cos(2 * w), 1e-15);
  EXPECT_NEAR(in_plane(2), -std::sin(2 * w), 1e-15);
}

TEST(OpticsStokesFrame, NormalIncidenceKeepsTheIncomingSAxis) {
  const V3 k(0, 0, -1), s(0.6, 0.8, 0);
  const InterfaceResult<double> r =
      interact(k, s, V4(1, 0.3, 0.2, 0.1), V3(0, 0, 1), 1.5, 1.0, false);
  EXPECT_EQ(r.rotation.omega(), 0.0);
  EXPECT_EQ(r.reflected.s_axis, s);
  EXPECT_EQ(r.transmitted.s_axis, s);
  // eq. 7.36: M_T1 = 0.960 I for air -> glass n = 1.5 at normal incidence.
  EXPECT_LT((r.transmitted.mueller - 0.96 * M4::Identity()).cwiseAbs().maxCoeff(), 1e-15);
  // Reflection at normal incidence: diag(R, R, -R, -R), R = 0.04 (r_s r_p = -R, 5.20).
  const M4 expected = 0.04 * V4(1, 1, -1, -1).asDiagonal();
  EXPECT_LT((r.reflected.mueller - expected).cwiseAbs().maxCoeff(), 1e-15);
}

TEST(OpticsStokesFrame, NormalIncidenceLimitIsContinuous) {
  // At 1e-7 rad the plane of incidence exists and the frame turns; written back in the
  // incoming s-axis the outgoing Stokes vectors differ from the exactly-normal ones by
  // O(theta^2) only.
  const V3 k(0, 0, -1), s(1, 0, 0);
  const V4 stokes(1.0, 0.3, -0.5, 0.4);
  for (double azimuth : {0.0, 0.7, 2.0}) {
    for (bool from_inside : {false, true}) {
      const V3 k_dir = from_inside ? V3(-k) : k;
      const V3 n0(0, 0, 1);
      const double t = 1e-7;
      const V3 n1(std::sin(t) * std::cos(azimuth), std::sin(t) * std::sin(azimuth), std::cos(t));
      const InterfaceResult<double> a = interact(k_dir, s, stokes, n0, 1.5, 1.0, from_inside);
      const InterfaceResult<double> b = interact(k_dir, s, stokes, n1, 1.5, 1.0, from_inside);
      const V4 br = express_in_s_axis(
          b.reflected.stokes, StokesFrame<double>{b.reflected.direction, b.reflected.s_axis}, s);
      const V4 bt =
          express_in_s_axis(b.transmitted.stokes,
                            StokesFrame<double>{b.transmitted.direction, b.transmitted.s_axis}, s);
      EXPECT_LT((br - a.reflected.stokes).norm() / a.reflected.stokes.norm(), 1e-12);
      EXPECT_LT((bt - a.transmitted.stokes).norm() / a.transmitted.stokes.norm(), 1e-12);
    }
  }
}

TEST(OpticsStokesFrame, UnpolarisedFastPathMatchesThePolarisedModel) {
  std::mt19937 rng(5);
  for (int trial = 0; trial < 500; ++trial) {
    const V3 normal = random_unit(rng), k = random_unit(rng);
    const bool from_inside = k.dot(normal) > 0.0;
    const InterfaceResult<double> p =
        interact(k, default_s_axis(k), V4(1, 0, 0, 0), normal, 2.42, 1.0, from_inside);
    const UnpolarisedEvent<double> u = unpolarised_event(p, 1.0);
    EXPECT_NEAR(u.reflectance, p.reflected.stokes(0), 1e-15);
    EXPECT_NEAR(u.transmittance, p.transmitted.stokes(0), 1e-15);
    EXPECT_NEAR(u.reflectance + u.transmittance, 1.0, 4.5e-16);
    if (p.total_reflection) {
      EXPECT_EQ(u.transmittance, 0.0);
    }
    EXPECT_EQ(u.reflected_stokes, V4(u.reflectance, 0, 0, 0));
    EXPECT_EQ(u.transmitted_stokes, V4(u.transmittance, 0, 0, 0));
    EXPECT_EQ(u.reflected_mueller(0, 0), u.reflectance);
    EXPECT_EQ(u.transmitted_mueller(0, 0), u.transmittance);
    EXPECT_EQ(u.reflected_mueller.cwiseAbs().sum(), u.reflectance);
    EXPECT_EQ(u.transmitted_mueller.cwiseAbs().sum(), u.transmittance);
  }
}

// Near 90 degrees T = (n2 cos_t / n1 cos_i) (t_s^2 + t_p^2) / 2 (eq. 5.15, 5.16) is of the
// order of cos_i: the unpolarised event keeps it to a few ulps, where 1 - R would lose
// all but log10(1 / cos_i) of its digits.
TEST(OpticsStokesFrame, UnpolarisedTransmittanceKeepsItsPrecisionAtGrazingIncidence) {
  const V3 normal(0, 0, 1);
  for (double n2 : {1.2, 1.5, 2.42}) {
    for (double cos_i : {1e-6, 1e-9, 1e-12}) {
      const V3 k(std::sqrt((1.0 - cos_i) * (1.0 + cos_i)), 0.0, -cos_i);
      const InterfaceResult<double> event =
          interact(k, default_s_axis(k), V4(1, 0, 0, 0), normal, n2, 1.0, false);
      const UnpolarisedEvent<double> u = unpolarised_event(event, 1.0);
      const long double ci = cos_i, n = n2;
      const long double ct = std::sqrt(1.0L - (1.0L - ci * ci) / (n * n));
      const long double t_s = 2.0L * ci / (ci + n * ct), t_p = 2.0L * ci / (n * ci + ct);
      const long double expected = n * ct / ci * (t_s * t_s + t_p * t_p) / 2.0L;
      EXPECT_LT(std::abs(static_cast<double>((u.transmittance - expected) / expected)), 1e-14)
          << "n2 " << n2 << " cos_i " << cos_i;
      EXPECT_EQ(u.transmitted_stokes(0), u.transmittance);
    }
  }
}

TEST(OpticsStokesFrame, DefaultSAxisIsAUnitPerpendicular) {
  std::mt19937 rng(9);
  for (int i = 0; i < 100; ++i) {
    const V3 k = random_unit(rng);
    const V3 s = default_s_axis(k);
    EXPECT_NEAR(s.norm(), 1.0, 1e-15);
    EXPECT_NEAR(s.dot(k), 0.0, 1e-15);
  }
}

// ---------------------------------------------------------------- worked example, ch. 7.4

// The beam of thesis Fig. 7.3 in a glass prism (n = 1.5), all in the xz-plane so every plane
// of incidence is the same and omega is 0 or 180 degrees: entry at normal incidence
// through a facet facing +z, two total reflections at 45 degrees (a roof: -z -> -x -> +z),
// exit at theta_i = atan(1/4) through a facet tilted by that angle.
struct WorkedExampleChain {
  std::vector<M4> muellers;  // M_T1, M_R2, M_R3, M_T4
  M4 product;
};

WorkedExampleChain worked_example_chain() {
  const double h = std::sqrt(0.5), tilt = std::atan(0.25);
  V3 k(0, 0, -1), s(0, 1, 0);
  V4 stokes(1, 0, 0, 0);
  WorkedExampleChain chain;
  chain.product = M4::Identity();
  auto step = [&](const V3& normal, bool from_inside, bool take_transmitted) {
    const InterfaceResult<double> r = interact(k, s, stokes, normal, 1.5, 1.0, from_inside);
    const OutgoingBeam<double>& beam = take_transmitted ? r.transmitted : r.reflected;
    EXPECT_EQ(r.total_reflection, !take_transmitted && from_inside);
    chain.muellers.push_back(beam.mueller);
    chain.product = beam.mueller * chain.product;
    k = beam.direction;
    s = beam.s_axis;
    stokes = beam.stokes;
  };
  step(V3(0, 0, 1), false, true);                           // T1: enter
  step(V3(h, 0, -h), true, false);                          // R2: -z -> -x
  step(V3(-h, 0, -h), true, false);                         // R3: -x -> +z
  step(V3(std::sin(tilt), 0, std::cos(tilt)), true, true);  // T4: exit
  // Snell at the exit (eq. 5.8): sin(theta_t) = 1.5 sin(atan(1/4)).
  const V3 n4(std::sin(tilt), 0, std::cos(tilt));
  EXPECT_NEAR(k.cross(n4).norm(), 1.5 * std::sin(tilt), 1e-15);
  return chain;
}

void expect_matrix_near(const M4& actual, const double (&printed)[4][4], double tolerance) {
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) {
      EXPECT_NEAR(actual(i, j), printed[i][j], tolerance) << "(" << i << "," << j << ")";
    }
  }
}

// The thesis prints three decimals: tolerance 0.0005 (rounding to the printed digit).
constexpr double kPrinted = 0.0005;

TEST(OpticsWorkedExample, MuellerMatricesOfEq736To739) {
  const WorkedExampleChain chain = worked_example_chain();
  ASSERT_EQ(chain.muellers.size(), 4u);
  const double m_t1[4][4] = {
      {0.960, 0, 0, 0}, {0, 0.960, 0, 0}, {0, 0, 0.960, 0}, {0, 0, 0, 0.960}};  // eq. 7.36
  const double m_r[4][4] = {
      {1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 0.800, 0.600}, {0, 0, -0.600, 0.800}};  // eq. 7.37
  const double m_t4[4][4] = {{0.960, -0.008, 0, 0},
                             {-0.008, 0.960, 0, 0},
                             {0, 0, 0.960, 0},
                             {0, 0, 0, 0.960}};  // eq. 7.38
  const double m[4][4] = {{0.921, -0.007, 0, 0},
                          {-0.007, 0.921, 0, 0},
                          {0, 0, 0.258, 0.884},
                          {0, 0, -0.884, 0.258}};  // eq. 7.39
  expect_matrix_near(chain.muellers[0], m_t1, kPrinted);
  expect_matrix_near(chain.muellers[1], m_r, kPrinted);
  expect_matrix_near(chain.muellers[2], m_r, kPrinted);
  expect_matrix_near(chain.muellers[3], m_t4, kPrinted);
  expect_matrix_near(chain.product, m, kPrinted);
  // Unrounded: 7.36 is exactly 1 - 0.2^2; 7.37 is exactly cos = 0.8, sin = 0.6 (see
  // PrintedEq525IsWrongAndTheCorrectionGivesEq737). The thesis's -0.007 in 7.39 is
  // -0.00749 rounded, its -0.008 in 7.38 is -0.00780.
  EXPECT_NEAR(chain.muellers[0](0, 0), 0.96, 1e-15);
  EXPECT_NEAR(chain.muellers[1](2, 3), 0.6, 1e-14);
  EXPECT_NEAR(chain.muellers[1](2, 2), 0.8, 1e-14);
  EXPECT_NEAR(chain.product(0, 1), -0.00749, 5e-6);
  // The matrix printed in eq. 5.22 (with -sin delta above the diagonal) would put -0.884
  // at (2, 3) of the product: the sign convention matters and the example fixes it.
  EXPECT_GT(chain.product(2, 3), 0.8);
}

TEST(OpticsWorkedExample, StokesVectorsAndFluxesOfEq740To743) {
  const M4 m = worked_example_chain().product;
  const V4 s_uc = m * V4(1, 0, 0, 0);  // eq. 7.40, W/m^2
  const V4 s_cc = m * V4(1, 0, 0, 1);  // eq. 7.41, W/m^2
  const double printed_uc[4] = {0.921, -0.007, 0.000, 0.000};
  const double printed_cc[4] = {0.921, -0.007, 0.884, 0.258};
  // Eq. 7.42-7.43: Phi = P_S M s0 with P_S = 1 mm^2 = 1e-6 m^2, printed as 1e-6 x (...) W.
  const double area_m2 = 1e-6;
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(s_uc(i), printed_uc[i], kPrinted) << i;
    EXPECT_NEAR(s_cc(i), printed_cc[i], kPrinted) << i;
    EXPECT_NEAR(area_m2 * s_uc(i), 1e-6 * printed_uc[i], 1e-6 * kPrinted) << i;
    EXPECT_NEAR(area_m2 * s_cc(i), 1e-6 * printed_cc[i], 1e-6 * kPrinted) << i;
  }
  // The clear prism loses only Fresnel reflections: S0 = 0.96 * T4 (no absorption).
  EXPECT_NEAR(s_uc(0),
              0.96 * fresnel(std::cos(std::atan(0.25)), 1.5, 1.0).transmittance_unpolarised(),
              1e-15);
}

// ---------------------------------------------------------------- ceres::Jet

#ifdef FACETLAB_HAVE_CERES_JET
using Jet = ceres::Jet<double, 2>;  // partials: [0] refractive index, [1] normal tilt

Vec3<Jet> tilted_normal(const Jet& tilt) {
  using std::cos;
  using std::sin;
  return Vec3<Jet>(sin(tilt), Jet(0.0), cos(tilt));
}

bool all_finite(const InterfaceResult<Jet>& r) {
  for (const OutgoingBeam<Jet>* beam : {&r.reflected, &r.transmitted}) {
    for (int i = 0; i < 4; ++i) {
      if (!std::isfinite(beam->stokes(i).a) || !beam->stokes(i).v.allFinite()) return false;
      for (int j = 0; j < 3 && i < 3; ++j) {
        if (!beam->direction(j).v.allFinite() || !beam->s_axis(j).v.allFinite()) return false;
      }
    }
  }
  return true;
}

TEST(OpticsJet, FiniteDerivativesAtNormalIncidence) {
  const Jet n(1.5, 0), tilt(0.0, 1);
  const Vec3<Jet> k(Jet(0.0), Jet(0.0), Jet(-1.0)), s(Jet(1.0), Jet(0.0), Jet(0.0));
  const Vec4<Jet> stokes(Jet(1.0), Jet(0.0), Jet(0.0), Jet(0.0));
  const InterfaceResult<Jet> r = interact(k, s, stokes, tilted_normal(tilt), n, Jet(1.0), false);
  ASSERT_TRUE(all_finite(r));
  // T(n) = 4n / (n + 1)^2 at normal incidence, dT/dn = 4 (1 - n) / (n + 1)^3 = -0.128.
  EXPECT_NEAR(r.transmitted.stokes(0).v[0], 4.0 * (1.0 - 1.5) / std::pow(2.5, 3), 1e-14);
  // S0 is even in the tilt, so its tilt derivative is 0 at normal incidence.
  EXPECT_NEAR(r.transmitted.stokes(0).v[1], 0.0, 1e-14);
}

TEST(OpticsJet, FiniteDerivativesAtGrazingAndCriticalIncidence) {
  const Vec4<Jet> stokes(Jet(1.0), Jet(0.2), Jet(0.1), Jet(0.3));
  // Critical angle of n = 1.5 (exactly, in double) and grazing incidence, from inside.
  for (double cos_i : {critical_cos(1.5, 1.0), 0.0}) {
    const double theta = std::acos(cos_i);
    const Jet n(1.5, 0), tilt(theta, 1);
    const Vec3<Jet> k(Jet(0.0), Jet(0.0), Jet(1.0));  // inside, heading out through +z
    const Vec3<Jet> s(Jet(0.0), Jet(1.0), Jet(0.0));
    const InterfaceResult<Jet> r = interact(k, s, stokes, tilted_normal(tilt), n, Jet(1.0), true);
    EXPECT_TRUE(all_finite(r)) << cos_i;
  }
  // Exactly the double-precision critical angle, straight into fresnel (b = 0 there).
  const FresnelResult<Jet> f = fresnel(Jet(critical_cos(1.5, 1.0), 0), Jet(1.5, 1), Jet(1.0));
  EXPECT_TRUE(f.total_reflection);
  const Mat4<Jet> m = mueller_reflection(f);
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) EXPECT_TRUE(std::isfinite(m(i, j).a) && m(i, j).v.allFinite());
  }
  // Grazing from outside: cos_t > 0 and the derivatives are finite as well.
  const Jet n(1.5, 0), tilt(0.5 * kPi, 1);
  const Vec3<Jet> k(Jet(0.0), Jet(0.0), Jet(-1.0)), s(Jet(0.0), Jet(1.0), Jet(0.0));
  EXPECT_TRUE(all_finite(interact(k, s, stokes, tilted_normal(tilt), n, Jet(1.0), false)));
}
#endif

}  // namespace
}  // namespace facetlab::forward
