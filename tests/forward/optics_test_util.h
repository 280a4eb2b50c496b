#pragma once

// Shared by the optics tests (snell_test.cc, fresnel_test.cc, mueller_test.cc,
// stokes_frame_test.cc, optics_worked_example_test.cc, optics_jet_test.cc): random unit
// vectors and Stokes vectors, the indices swept, and the double-precision critical angle.

#include <cmath>
#include <random>
#include <vector>

#include "forward/optics/mueller.h"
#include "forward/optics/snell.h"

namespace facetlab::forward::test {

using V3 = Vec3<double>;
using V4 = Vec4<double>;
using M4 = Mat4<double>;

inline const std::vector<double> kIndexRatios = {1.0001, 1.2, 1.5, 2.0, 2.42, 2.7};

inline V3 random_unit(std::mt19937& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  V3 v(g(rng), g(rng), g(rng));
  return v.normalized();
}

// A physical Stokes vector (degree of polarisation <= 1) with S0 in [0.5, 1.5].
inline V4 random_stokes(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const V3 axis = random_unit(rng);
  const double s0 = 0.5 + u(rng);
  const double degree = u(rng);
  V4 s;
  s << s0, s0 * degree * axis;
  return s;
}

inline V3 unit_perpendicular(const V3& k, std::mt19937& rng) {
  const V3 r = random_unit(rng);
  return (r - r.dot(k) * k).normalized();
}

// The largest cos(theta_i) for which cos2_transmitted reports total reflection (<= 0):
// the double-precision critical angle, found by stepping ulps from the nominal value.
inline double critical_cos(double n1, double n2) {
  double c = std::sqrt(1.0 - (n2 / n1) * (n2 / n1));
  while (cos2_transmitted(c, n1, n2) > 0.0) c = std::nextafter(c, 0.0);
  while (cos2_transmitted(std::nextafter(c, 2.0), n1, n2) <= 0.0) c = std::nextafter(c, 2.0);
  return c;
}

}  // namespace facetlab::forward::test
