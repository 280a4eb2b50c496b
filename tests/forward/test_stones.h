#pragma once

// Small stones shared by the forward tests, each with closed-form properties.

#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "forward/stone.h"
#include "util/math.h"

namespace facetlab::forward::test {

inline Facet make_facet(const std::string& name, const std::string& group,
                        const Eigen::Vector3d& normal, double distance_mm) {
  return {name, group, normal.normalized(), distance_mm};
}

// Every normal turned by up to max_deg about a random axis, every distance moved by up to
// max_mm: a stone as cut, whose design corners have come apart.
inline std::vector<Facet> perturbed(std::vector<Facet> facets, double max_deg, double max_mm,
                                    unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (Facet& f : facets) {
    const Eigen::Vector3d axis = f.normal_in_stone.unitOrthogonal();
    const double turn_rad = max_deg * kPi / 180.0 * unit(rng);
    const double about_rad = kPi * unit(rng);
    const Eigen::Vector3d tilt_axis = Eigen::AngleAxisd(about_rad, f.normal_in_stone) * axis;
    f.normal_in_stone = (Eigen::AngleAxisd(turn_rad, tilt_axis) * f.normal_in_stone).normalized();
    f.distance_mm += max_mm * unit(rng);
  }
  return facets;
}

// The cube |x|, |y|, |z| <= half_side_mm; facet order +x, -x, +y, -y, +z, -z (indices 0..5).
inline std::vector<Facet> cube(double half_side_mm) {
  std::vector<Facet> f;
  const char* names[] = {"+x", "-x", "+y", "-y", "+z", "-z"};
  for (int axis = 0; axis < 3; ++axis) {
    for (int sign : {1, -1}) {
      Eigen::Vector3d n = Eigen::Vector3d::Zero();
      n[axis] = sign;
      f.push_back(make_facet(names[2 * axis + (sign < 0)], "side", n, half_side_mm));
    }
  }
  return f;
}

// The regular octahedron |x| + |y| + |z| <= a: the planes (+-1,+-1,+-1)/sqrt3 . x <= a/sqrt3;
// facet index 4 (sx < 0) + 2 (sy < 0) + (sz < 0).
inline std::vector<Facet> octahedron(double a_mm) {
  std::vector<Facet> f;
  for (int sx : {1, -1})
    for (int sy : {1, -1})
      for (int sz : {1, -1})
        f.push_back(make_facet("o" + std::to_string(f.size()), "side", Eigen::Vector3d(sx, sy, sz),
                               a_mm / std::sqrt(3.0)));
  return f;
}

// The cube |x|,|y|,|z| <= 1 cut by the octahedron |x|+|y|+|z| <= 2: a cuboctahedron with
// 12 vertices (permutations of (+-1, +-1, 0)), 6 squares and 8 triangles. Each cut removes a
// corner tetrahedron with three unit legs, so the volume is 2^3 - 8 * (1/6) = 20/3 mm^3.
inline Stone cuboctahedron() {
  Stone s;
  s.name = "cuboctahedron";
  const char* axis_names[] = {"x", "y", "z"};
  for (int axis = 0; axis < 3; ++axis) {
    for (int sign : {1, -1}) {
      Eigen::Vector3d n = Eigen::Vector3d::Zero();
      n[axis] = sign;
      s.facets.push_back(
          make_facet(std::string(sign > 0 ? "+" : "-") + axis_names[axis], "square", n, 1.0));
    }
  }
  for (int sx : {1, -1}) {
    for (int sy : {1, -1}) {
      for (int sz : {1, -1}) {
        // Distance |n_x| + |n_y| (= 2/sqrt(3)) from the rounded normal itself: the corner
        // (sx, sy, 0) then lies exactly on the plane, as on the two squares through it.
        const Eigen::Vector3d n = Eigen::Vector3d(sx, sy, sz).normalized();
        s.facets.push_back(make_facet("tri" + std::to_string(s.facets.size()), "triangle", n,
                                      std::abs(n.x()) + std::abs(n.y())));
      }
    }
  }
  return s;
}

}  // namespace facetlab::forward::test
