// The optics kernel with ceres::Jet: finite derivatives where sqrt and acos are singular
// (normal, grazing and critical incidence).

#include <cmath>

#include <gtest/gtest.h>

#include "forward/optics/fresnel.h"
#include "forward/optics/stokes_frame.h"
#include "tests/forward/optics_test_util.h"
#include "util/math.h"

#if __has_include(<ceres/jet.h>)
#include <ceres/jet.h>
#define FACETLAB_HAVE_CERES_JET 1
#endif

namespace facetlab::forward {
namespace {

using test::critical_cos;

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
