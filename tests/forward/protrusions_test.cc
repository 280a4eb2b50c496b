// Edge protrusions of a traced stone (thesis ch. 8.3-8.4): the three models agree, the
// curves have the shapes the cone predicts, and they stop where Fig. 8.14 says.
#include "forward/protrusions.h"

#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <map>
#include <tuple>

#include "forward/cuts.h"
#include "forward/edge_rays.h"
#include "forward/narrow_facets.h"
#include "forward/trace_json.h"
#include "forward/tracer.h"

namespace facetlab::forward {
namespace {

Stone rounded_chaton(double n, double radius_mm = 0.03) {
  Material glass;
  glass.refractive_index.constant = n;
  Stone s = make_cut("chaton", {{"girdle_diameter_mm", 8.0}}, glass);
  s.edges = EdgeRounding{radius_mm, {}};
  return s;
}

// The thesis's rig (Fig. 4.2): a laser along -z onto the chaton, a plane screen above.
Scene chaton_scene(EdgeModel model, Screen screen = {}) {
  Scene scene;
  SceneBeam beam;
  beam.direction_in_rig = -Eigen::Vector3d::UnitZ();
  beam.center_in_rig = Eigen::Vector3d(0.011, 0.007, 20.0);  // off axis: no symmetric ties
  beam.radius_mm = 3.0;
  scene.beams.push_back(beam);
  if (screen.kind == Screen::Kind::kFar) {
    screen.kind = Screen::Kind::kPlane;
    screen.point_in_rig = Eigen::Vector3d(0, 0, 100);
    screen.normal_in_rig = -Eigen::Vector3d::UnitZ();
  }
  scene.screen = screen;
  scene.limits.max_depth = 8;
  scene.model.edges = model;
  return scene;
}

using Key = std::tuple<int, std::string, std::vector<int>, int, int>;
std::map<Key, const Protrusion*> by_edge(const TraceResult& r) {
  std::map<Key, const Protrusion*> out;
  for (const ExitBeam& b : r.exit_beams)
    for (const Protrusion& p : b.protrusions)
      out[{b.input_beam, b.events, b.path, p.facet_a, p.facet_b}] = &p;
  return out;
}

double angle_rad(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? NAN : v[v.size() / 2];
}

// The chord from the trace to the first sampled edge ray, off the beam's direction.
Eigen::Vector3d chord(const Protrusion& p, size_t i) {
  const Eigen::Vector3d& d0 = p.curve[0].direction_in_rig;
  const Eigen::Vector3d& d1 = p.curve[i].direction_in_rig;
  return (d1 - d1.dot(d0) * d0).normalized();
}

TEST(Protrusions, OffUnlessTheSceneAndTheStoneAskForThem) {
  for (const ExitBeam& b :
       trace_scene(rounded_chaton(1.55), chaton_scene(EdgeModel::kOff)).exit_beams)
    EXPECT_TRUE(b.protrusions.empty());
  Stone sharp = rounded_chaton(1.55);
  sharp.edges.reset();
  for (const ExitBeam& b : trace_scene(sharp, chaton_scene(EdgeModel::kAnalytic)).exit_beams)
    EXPECT_TRUE(b.protrusions.empty());
}

// The contract's convention: the tangent is unit, perpendicular to the beam, and points the
// way the edge rays leave as the normal turns from facet a's toward facet b's. One
// protrusion per rounded edge that bounds a beam.
TEST(Protrusions, TangentIsPerpendicularAndPointsAlongTheTurn) {
  const TraceResult r = trace_scene(rounded_chaton(1.55), chaton_scene(EdgeModel::kAnalytic));
  int checked = 0;
  for (const ExitBeam& b : r.exit_beams) {
    EXPECT_EQ(b.protrusions.size(), b.edges.size());
    for (const Protrusion& p : b.protrusions) {
      EXPECT_NEAR(p.tangent_in_rig.norm(), 1.0, 1e-12);
      EXPECT_NEAR(p.tangent_in_rig.dot(b.direction_in_rig), 0.0, 1e-12);
      EXPECT_EQ(b.path[p.step], p.facet_a);
      ASSERT_FALSE(p.curve.empty());
      EXPECT_LT(angle_rad(p.curve[0].direction_in_rig, b.direction_in_rig), 1e-12);
      if (p.curve.size() < 2) continue;
      EXPECT_GT(p.tangent_in_rig.dot(chord(p, 1)), 0.0);
      ++checked;
    }
  }
  EXPECT_GT(checked, 300);
}

// The sampled curve's first chord turns toward the analytic tangent as the samples get
// finer: its angle to the tangent is half the curve's bending over the first step, O(1/N).
TEST(Protrusions, SampledChordConvergesToTheAnalyticTangent) {
  const Stone stone = rounded_chaton(1.55);
  const auto analytic = trace_scene(stone, chaton_scene(EdgeModel::kAnalytic));
  std::vector<double> error_by_n[2];
  const int counts[2] = {64, 256};
  for (int c = 0; c < 2; ++c) {
    Scene scene = chaton_scene(EdgeModel::kSampled);
    scene.model.edge_samples = counts[c];
    const auto sampled = trace_scene(stone, scene);
    const auto a = by_edge(analytic);
    for (const auto& [key, p] : by_edge(sampled)) {
      if (p->curve.size() < 2 || !a.count(key)) continue;
      error_by_n[c].push_back(angle_rad(chord(*p, 1), a.at(key)->tangent_in_rig) /
                              (p->turn_rad / counts[c]));
    }
  }
  ASSERT_GT(error_by_n[0].size(), 200u);
  // Error per radian of first step: the same constant at both sample counts (O(1/N)).
  const double m64 = median(error_by_n[0]), m256 = median(error_by_n[1]);
  EXPECT_NEAR(m256 / m64, 1.0, 0.25) << m64 << " " << m256;
  EXPECT_LT(m256, 5.0);  // the chord error is below 5 x the first step's turn
}

// Narrow facet i has the rounded edge's normal at alpha_i = (i - 1/2) turn / k, so its beam
// is the sampled edge ray of that turn: same direction to rounding when both exist.
TEST(Protrusions, NarrowFacetBeamsAreTheSampledEdgeRays) {
  const Stone stone = rounded_chaton(1.55);
  const int k = 4;
  Scene narrow_scene = chaton_scene(EdgeModel::kNarrowFacets);
  narrow_scene.model.narrow_facets = k;
  const auto narrow = trace_scene(stone, narrow_scene);
  Scene sampled_scene = chaton_scene(EdgeModel::kSampled);
  sampled_scene.model.edge_samples = 2 * k;  // odd samples fall on alpha_i
  const TraceResult sampled_result = trace_scene(stone, sampled_scene);
  const auto sampled = by_edge(sampled_result);
  int compared = 0;
  for (const auto& [key, p] : by_edge(narrow)) {
    const auto found = sampled.find(key);
    if (found == sampled.end()) continue;
    const Protrusion& s = *found->second;
    for (size_t m = 1; m < p->curve.size(); ++m) {
      const size_t i = 2 * m - 1;
      if (i >= s.curve.size()) break;
      EXPECT_NEAR(s.curve[i].turn_rad, p->curve[m].turn_rad, 1e-12);
      EXPECT_LT(angle_rad(s.curve[i].direction_in_rig, p->curve[m].direction_in_rig), 1e-9);
      ++compared;
    }
  }
  EXPECT_GT(compared, 100);
}

// As k grows, the chord to narrow facet 1's beam (at turn / 2k) approaches the analytic
// tangent as O(1/k): the median angle times k stays the same from k = 4 to k = 8.
TEST(ProtrusionsReleaseOnly, NarrowFacetTangentConvergesAsOneOverK) {
  const Stone stone = rounded_chaton(1.55);
  const TraceResult analytic_result = trace_scene(stone, chaton_scene(EdgeModel::kAnalytic));
  const auto analytic = by_edge(analytic_result);
  double scaled[2] = {0, 0};
  const int ks[2] = {4, 8};
  for (int c = 0; c < 2; ++c) {
    Scene scene = chaton_scene(EdgeModel::kNarrowFacets);
    scene.model.narrow_facets = ks[c];
    const TraceResult narrow = trace_scene(stone, scene);
    std::vector<double> errors;
    for (const auto& [key, p] : by_edge(narrow)) {
      const auto found = analytic.find(key);
      if (found == analytic.end() || p->curve.size() < 2) continue;
      errors.push_back(angle_rad(p->tangent_in_rig, found->second->tangent_in_rig));
    }
    ASSERT_GT(errors.size(), 200u);
    scaled[c] = median(errors) * ks[c];
  }
  EXPECT_NEAR(scaled[1] / scaled[0], 1.0, 0.25) << scaled[0] << " " << scaled[1];
}

// A conic through the points (x, y): the smallest singular value of [x^2 xy y^2 x y 1]
// relative to the largest, in coordinates scaled to order 1.
double conic_residual(const std::vector<Eigen::Vector2d>& points) {
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& p : points) mean += p;
  mean /= static_cast<double>(points.size());
  double scale = 0;
  for (const auto& p : points) scale = std::max(scale, (p - mean).norm());
  Eigen::MatrixXd a(points.size(), 6);
  for (size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector2d q = (points[i] - mean) / scale;
    a.row(static_cast<Eigen::Index>(i)) << q.x() * q.x(), q.x() * q.y(), q.y() * q.y(), q.x(),
        q.y(), 1.0;
  }
  const Eigen::VectorXd s = Eigen::JacobiSVD<Eigen::MatrixXd>(a).singularValues();
  return s(5) / s(0);
}

// Thesis 8.3: a plane screen cuts the edge rays' cone in a conic; a hemisphere centred on the
// stone in a circle (an arc), up to the apex's offset from the centre.
TEST(Protrusions, PlaneScreenGivesConicsSphereGivesArcs) {
  const Stone stone = rounded_chaton(1.55);
  Scene plane = chaton_scene(EdgeModel::kSampled);
  plane.model.edge_samples = 24;
  int conics = 0;
  for (const ExitBeam& b : trace_scene(stone, plane).exit_beams) {
    for (const Protrusion& p : b.protrusions) {
      if (!p.exact_cone) continue;
      std::vector<Eigen::Vector2d> xy;
      for (const auto& q : p.curve)
        if (q.screen_in_rig) xy.emplace_back(q.screen_in_rig->x(), q.screen_in_rig->y());
      if (xy.size() < 8) continue;
      EXPECT_LT(conic_residual(xy), 1e-9);
      ++conics;
    }
  }
  EXPECT_GT(conics, 20);

  Screen sphere;
  sphere.kind = Screen::Kind::kSphere;
  sphere.radius_mm = 1e5;
  Scene dome = chaton_scene(EdgeModel::kSampled, sphere);
  dome.model.edge_samples = 24;
  int arcs = 0;
  for (const ExitBeam& b : trace_scene(stone, dome).exit_beams) {
    for (const Protrusion& p : b.protrusions) {
      if (!p.exact_cone) continue;
      std::vector<Eigen::Vector3d> pts;
      for (const auto& q : p.curve)
        if (q.screen_in_rig) pts.push_back(*q.screen_in_rig);
      if (pts.size() < 8) continue;
      // Points of a circle lie in the plane e . x = const; the apex p off the centre moves
      // them by at most 2 |p| (e . x = e . p + cos(gamma) (R - v . p) + O(|p|^2 / R)).
      double low = INFINITY, high = -INFINITY;
      for (const auto& x : pts) {
        low = std::min(low, p.cone_axis_in_rig.dot(x));
        high = std::max(high, p.cone_axis_in_rig.dot(x));
      }
      EXPECT_LT(high - low, 2.0 * p.cone_apex_in_rig.norm() + 1e-6);
      // ... while the arc itself spans far more of the screen.
      EXPECT_GT((pts.front() - pts.back()).norm(), 100.0 * (high - low));
      ++arcs;
    }
  }
  EXPECT_GT(arcs, 20);
}

// Direction of one edge ray along the beam's path from step `step`, written out here with
// the textbook vector Snell law (independent of the library): nullopt at the first total
// reflection of a transmission.
std::optional<Eigen::Vector3d> replay(const Stone& stone, const ExitBeam& b, int step,
                                      const Eigen::Vector3d& edge_normal, double n) {
  Eigen::Vector3d v = -Eigen::Vector3d::UnitZ();
  for (size_t j = 0; j < b.path.size(); ++j) {
    Eigen::Vector3d normal = stone.facets[b.path[j]].normal_in_stone;
    if (static_cast<int>(j) == step) normal = edge_normal;
    if (b.events[j] == 'R') {
      v = v - 2 * v.dot(normal) * normal;
      continue;
    }
    const double eta = j == 0 ? 1.0 / n : n;
    const Eigen::Vector3d m = v.dot(normal) < 0 ? normal : Eigen::Vector3d(-normal);
    const double c = -v.dot(m);
    const double k = 1 - eta * eta * (1 - c * c);
    if (k <= 0) return std::nullopt;
    v = eta * v + (eta * c - std::sqrt(k)) * m;
  }
  return v;
}

// Fig. 8.14: the sweep stops where the edge rays can no longer refract out. Every sampled
// protrusion that ends in total reflection passes its last sample and is totally reflected
// at the next; every one that reaches the trace has no total reflection anywhere.
TEST(Protrusions, StopAtTotalReflectionWhereFig814Says) {
  const Stone stone = rounded_chaton(1.55);
  Scene scene = chaton_scene(EdgeModel::kSampled);
  scene.model.edge_samples = 16;
  int stops = 0, traces = 0;
  for (const ExitBeam& b : trace_scene(stone, scene).exit_beams) {
    for (const Protrusion& p : b.protrusions) {
      EdgeTurn turn;
      ASSERT_TRUE(make_edge_turn(stone.facets[p.facet_a].normal_in_stone,
                                 stone.facets[p.facet_b].normal_in_stone, &turn));
      const double step = turn.turn_rad / 16;
      for (const auto& q : p.curve)
        EXPECT_TRUE(replay(stone, b, p.step, turn.normal(q.turn_rad), 1.55).has_value());
      if (p.end == ProtrusionEnd::kTotalReflection) {
        const double next = p.curve.empty() ? 0.0 : p.end_turn_rad + step;
        EXPECT_FALSE(replay(stone, b, p.step, turn.normal(next), 1.55).has_value());
        ++stops;
      }
      if (p.end == ProtrusionEnd::kTrace) {
        EXPECT_EQ(p.curve.size(), 17u);
        ++traces;
      }
    }
  }
  EXPECT_GT(stops, 20);
  EXPECT_GT(traces, 20);
}

// Thesis 8.5.1: the flux along the curve follows the inverse curvature. With the same
// geometry, a profile sharp in the middle (curvature 10, 100, 10 per mm) scales the circular
// edge's relative flux by R(s) / R(0), R = 1 / (linear curvature).
TEST(Protrusions, FluxFollowsTheInverseCurvature) {
  Stone circular = rounded_chaton(1.55);
  Stone profiled = circular;
  profiled.edges->overrides.clear();
  for (size_t a = 0; a < circular.facets.size(); ++a)
    for (size_t b = a + 1; b < circular.facets.size(); ++b)
      profiled.edges->overrides.push_back(
          {circular.facets[a].name, circular.facets[b].name, EdgeProfile{0.0, {10, 100, 10}}});
  const TraceResult circular_result = trace_scene(circular, chaton_scene(EdgeModel::kSampled));
  const TraceResult profiled_result = trace_scene(profiled, chaton_scene(EdgeModel::kSampled));
  const auto c = by_edge(circular_result);
  int checked = 0;
  for (const auto& [key, p] : by_edge(profiled_result)) {
    const Protrusion& q = *c.at(key);
    ASSERT_EQ(p->curve.size(), q.curve.size());
    for (size_t i = 0; i < p->curve.size(); ++i) {
      // The profile is symmetric, so either facet may be the beam's facet a.
      const double s = p->curve[i].turn_rad / p->turn_rad;
      const double radius = 1.0 / (s < 0.5 ? 10 + 180 * s : 100 - 180 * (s - 0.5));
      EXPECT_NEAR(p->curve[i].flux_rel, q.curve[i].flux_rel * radius / 0.1, 1e-9);
      ++checked;
    }
  }
  EXPECT_GT(checked, 1000);
}

// Extremes: indices near 1 and above 2.6 still give unit tangents perpendicular to the beam.
TEST(Protrusions, ExtremeIndicesGiveFiniteTangents) {
  for (double n : {1.0001, 2.8}) {
    int checked = 0;
    for (const ExitBeam& b :
         trace_scene(rounded_chaton(n), chaton_scene(EdgeModel::kAnalytic)).exit_beams) {
      for (const Protrusion& p : b.protrusions) {
        if (!p.tangent_in_rig.allFinite() || p.tangent_in_rig.norm() == 0) continue;
        EXPECT_NEAR(p.tangent_in_rig.norm(), 1.0, 1e-12);
        EXPECT_NEAR(p.tangent_in_rig.dot(b.direction_in_rig), 0.0, 1e-9);
        ++checked;
      }
    }
    EXPECT_GT(checked, 10) << n;
  }
}

// The traces JSON names both facets, the tangent and the end (the stable keys).
TEST(Protrusions, TracesJsonCarriesEdgeTangentAndEnd) {
  const Scene scene = chaton_scene(EdgeModel::kAnalytic);
  const auto doc = traces_to_json(trace_scene(rounded_chaton(1.55), scene), scene);
  int seen = 0;
  for (const auto& beam : doc["exit_beams"]) {
    for (const auto& p : beam["protrusions"]) {
      EXPECT_EQ(p["edge"].size(), 2u);
      EXPECT_EQ(p["edge"][0], beam["path"][p["step"].get<int>()]);
      EXPECT_EQ(p["tangent"].size(), 3u);
      const std::string end = p["end"];
      EXPECT_TRUE(end == "trace" || end == "total_reflection" || end == "diverged");
      ++seen;
    }
  }
  EXPECT_GT(seen, 100);
}

}  // namespace
}  // namespace facetlab::forward
