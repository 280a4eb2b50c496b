// Tests of forward/optics/stokes_frame.h (thesis eq. 5.28-5.30): frames, rotations and
// the interface event, polarised and unpolarised.

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "forward/optics/stokes_frame.h"
#include "tests/forward/optics_test_util.h"
#include "util/math.h"

namespace facetlab::forward {
namespace {

using test::M4;
using test::random_stokes;
using test::random_unit;
using test::unit_perpendicular;
using test::V3;
using test::V4;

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

}  // namespace
}  // namespace facetlab::forward
