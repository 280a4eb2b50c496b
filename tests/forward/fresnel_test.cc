// Tests of forward/optics/fresnel.h (thesis eq. 5.13-5.26).
// Sources of the expected values: thesis ch. 5, closed forms derived in the comments, and
// conservation laws.

#include <cmath>
#include <complex>

#include <gtest/gtest.h>

#include "forward/optics/fresnel.h"
#include "tests/forward/optics_test_util.h"
#include "util/math.h"

namespace facetlab::forward {
namespace {

using test::critical_cos;
using test::kIndexRatios;
using test::M4;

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

}  // namespace
}  // namespace facetlab::forward
