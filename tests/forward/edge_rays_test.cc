// The rounded-edge optics of thesis ch. 8.3: the cone of edge rays (eq. 8.4-8.6), the
// linearised Snell law the analytic tangent uses, and the edge profile's radius.
#include "forward/edge_rays.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "forward/optics/snell.h"

namespace facetlab::forward {
namespace {

Eigen::Vector3d random_unit(std::mt19937& rng) {
  std::normal_distribution<double> g;
  return Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
}

// A random edge: e, two facet normals perpendicular to it, at most 170 deg apart.
EdgeTurn random_edge(std::mt19937& rng) {
  const Eigen::Vector3d e = random_unit(rng);
  const Eigen::Vector3d n_a = e.unitOrthogonal();
  std::uniform_real_distribution<double> turn(0.05, 3.0);
  const Eigen::Vector3d n_b = Eigen::AngleAxisd(turn(rng), e) * n_a;
  EdgeTurn t;
  EXPECT_TRUE(make_edge_turn(n_a, n_b, &t));
  return t;
}

// eq. 8.5 (and 8.6 with eta_12 = 1): e . v_out = eta_12 e . v_in for every turn alpha, so the
// edge rays of one incident ray lie on a cone about the edge. Indices from near 1 to above
// 2.6, rays nearly along the edge (|e . v| -> 1) and grazing the local normal included.
TEST(EdgeRayCone, EveryTurnKeepsTheAngleToTheEdge) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  int checked = 0;
  for (double n_stone : {1.0001, 1.5, 2.42, 2.8}) {
    for (int trial = 0; trial < 300; ++trial) {
      const EdgeTurn edge = random_edge(rng);
      Eigen::Vector3d v = random_unit(rng);
      if (trial % 10 == 0) v = (edge.e + 1e-3 * random_unit(rng)).normalized();  // along e
      for (const EdgeEvent event : {EdgeEvent{'T', false}, EdgeEvent{'T', true},
                                    EdgeEvent{'R', true}, EdgeEvent{'R', false}}) {
        const double eta = event.kind == 'R' ? 1.0 : event.from_inside ? n_stone : 1.0 / n_stone;
        const double alpha = edge.turn_rad * unit(rng);
        const auto out = event_direction(v, edge.normal(alpha), event, n_stone);
        if (!out) continue;  // totally reflected
        EXPECT_NEAR(out->norm(), 1.0, 1e-12);
        EXPECT_NEAR(edge.e.dot(*out), eta * edge.e.dot(v), 1e-12) << n_stone << " " << trial;
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 3000);
}

// Eq. 8.4's frame: e = z, v_i = (-cos b, 0, sin b); the refracted z component is
// eta_12 sin b whatever alpha is, and the reflected one (eq. 8.6) sin b.
TEST(EdgeRayCone, ThesisFrameZComponents) {
  const double beta = 0.4, eta12 = 1.0 / 1.5;
  const Eigen::Vector3d v(-std::cos(beta), 0.0, std::sin(beta));
  for (double alpha : {-0.5, 0.0, 0.3, 0.7}) {
    const Eigen::Vector3d n(std::cos(alpha), std::sin(alpha), 0.0);
    const auto t = event_direction(v, n, {'T', false}, 1.5);
    ASSERT_TRUE(t.has_value());
    EXPECT_NEAR(t->z(), eta12 * std::sin(beta), 1e-15);
    EXPECT_NEAR(event_direction(v, n, {'R', false}, 1.5)->z(), std::sin(beta), 1e-15);
  }
}

// The linearised Snell law against central differences of the direction itself, for turns
// of the normal and turns of the incident direction together.
TEST(EdgeRayDerivative, MatchesCentralDifferences) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  int checked = 0;
  for (double n_stone : {1.0001, 1.55, 2.8}) {
    for (int trial = 0; trial < 300; ++trial) {
      const EdgeTurn edge = random_edge(rng);
      const Eigen::Vector3d v = random_unit(rng);
      const Eigen::Vector3d axis = random_unit(rng);
      const Eigen::Vector3d dv = axis.cross(v);  // a turn of v about `axis`
      const double alpha = edge.turn_rad * unit(rng);
      for (const EdgeEvent event :
           {EdgeEvent{'T', false}, EdgeEvent{'T', true}, EdgeEvent{'R', true}}) {
        const double h = 1e-6;
        const auto at = [&](double s) {
          const Eigen::Vector3d vs = Eigen::AngleAxisd(s, axis) * v;
          return event_direction(vs, edge.normal(alpha + s), event, n_stone);
        };
        const auto plus = at(h), minus = at(-h), here = at(0.0);
        if (!plus || !minus || !here) continue;
        // Skip the neighbourhood of the critical angle, where the derivative is unbounded.
        const IncidentSide<double> side = incident_side<double>(v, edge.normal(alpha));
        const double n_i = event.from_inside ? n_stone : 1.0;
        const double n_o = event.from_inside ? 1.0 : n_stone;
        if (event.kind == 'T' && cos2_transmitted(side.cos_incident, n_i, n_o) < 1e-2) continue;
        const Eigen::Vector3d numeric = (*plus - *minus) / (2 * h);
        const Eigen::Vector3d analytic = event_direction_derivative(
            v, dv, edge.normal(alpha), edge.normal_derivative(alpha), event, n_stone);
        EXPECT_LT((numeric - analytic).norm(), 1e-6 * (1.0 + analytic.norm()));
        EXPECT_NEAR(analytic.dot(*here), 0.0, 1e-12);  // a unit vector's change
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 1500);
}

TEST(EdgeTurn, SweepsFromTheFirstNormalToTheSecond) {
  const Eigen::Vector3d n_a(1, 0, 0), n_b = Eigen::Vector3d(1, 1, 0).normalized();
  EdgeTurn t;
  ASSERT_TRUE(make_edge_turn(n_a, n_b, &t));
  EXPECT_NEAR(t.turn_rad, std::atan(1.0), 1e-15);
  EXPECT_LT((t.normal(t.turn_rad) - n_b).norm(), 1e-15);
  EXPECT_LT((t.normal_derivative(0.0) - t.e.cross(n_a)).norm(), 1e-15);
  EXPECT_FALSE(make_edge_turn(n_a, n_a, &t));
  EXPECT_FALSE(make_edge_turn(n_a, -n_a, &t));
}

// Radius of curvature = 1 / curvature, linear in curvature between evenly spaced samples.
TEST(EdgeRadius, ConstantOrInverseOfInterpolatedCurvature) {
  EXPECT_EQ(edge_radius_mm(0.03, {}, 0.7), 0.03);
  const std::vector<double> k{10.0, 100.0, 10.0};
  EXPECT_NEAR(edge_radius_mm(0, k, 0.0), 0.1, 1e-15);
  EXPECT_NEAR(edge_radius_mm(0, k, 0.5), 0.01, 1e-15);
  EXPECT_NEAR(edge_radius_mm(0, k, 0.25), 1.0 / 55.0, 1e-15);
  EXPECT_NEAR(edge_radius_mm(0, k, 1.0), 0.1, 1e-15);
}

}  // namespace
}  // namespace facetlab::forward
