// The optics kernel against the worked example of thesis ch. 7.4 (eq. 7.36-7.43).

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "forward/optics/stokes_frame.h"
#include "tests/forward/optics_test_util.h"

namespace facetlab::forward {
namespace {

using test::M4;
using test::V3;
using test::V4;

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

}  // namespace
}  // namespace facetlab::forward
