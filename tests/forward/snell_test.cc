// Tests of forward/optics/snell.h (thesis eq. 5.4-5.7).
// Sources of the expected values: thesis ch. 5, closed forms derived in the comments, and
// conservation laws.

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "forward/optics/snell.h"
#include "tests/forward/optics_test_util.h"

namespace facetlab::forward {
namespace {

using test::random_unit;
using test::V3;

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

}  // namespace
}  // namespace facetlab::forward
