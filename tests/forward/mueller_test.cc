// Tests of forward/optics/mueller.h (thesis eq. 5.20-5.29).
// Sources of the expected values: thesis ch. 5, closed forms derived in the comments, and
// conservation laws.

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "forward/optics/fresnel.h"
#include "forward/optics/mueller.h"
#include "tests/forward/optics_test_util.h"
#include "util/math.h"

namespace facetlab::forward {
namespace {

using test::M4;
using test::random_stokes;
using test::V4;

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

}  // namespace
}  // namespace facetlab::forward
