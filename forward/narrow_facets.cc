#include "forward/narrow_facets.h"

#include <Eigen/Geometry>
#include <map>
#include <tuple>

#include "forward/edge_rays.h"
#include "forward/protrusions.h"
#include "forward/tracer.h"

namespace facetlab::forward {
namespace {

constexpr int kIntegrationStepsPerFacet = 64;

// Points of the rounded edge's cross-section at the narrow facets' turns: the curve
// P(alpha) = P0 + int_0^alpha R(a) dn/da da starts on facet a, tangent to it, at the
// distance lambda before the edge point E that makes it end on facet b (n_b . P(turn) = d_b).
std::vector<Eigen::Vector3d> tangent_points(const EdgeTurn& turn, const EdgeProfile& profile,
                                            const Eigen::Vector3d& edge_point, double d_b,
                                            const Eigen::Vector3d& n_b, int k) {
  const int steps = k * kIntegrationStepsPerFacet;
  const double h = turn.turn_rad / steps;
  std::vector<Eigen::Vector3d> chord_at_facet;
  Eigen::Vector3d chord = Eigen::Vector3d::Zero();
  for (int s = 0; s < steps; ++s) {
    if (s % kIntegrationStepsPerFacet == kIntegrationStepsPerFacet / 2) {
      chord_at_facet.push_back(chord);  // at alpha_i = (i - 1/2) turn / k
    }
    const double mid = (s + 0.5) * h;  // midpoint rule
    const double radius =
        edge_radius_mm(profile.radius_mm, profile.curvature_per_mm, mid / turn.turn_rad);
    chord += h * radius * turn.normal_derivative(mid);
  }
  const Eigen::Vector3d t0 = turn.normal_derivative(0.0);
  const double lambda = (n_b.dot(edge_point + chord) - d_b) / n_b.dot(t0);
  const Eigen::Vector3d p0 = edge_point - lambda * t0;
  std::vector<Eigen::Vector3d> points;
  for (const auto& c : chord_at_facet) points.push_back(p0 + c);
  return points;
}

using BeamKey = std::tuple<int, std::string, std::vector<int>>;

BeamKey key_of(const ExitBeam& beam) {
  return {beam.input_beam, beam.events, beam.path};
}

}  // namespace

std::string narrow_facet_name(const std::string& facet_a, const std::string& facet_b, int i) {
  return facet_a + "~" + facet_b + "/" + std::to_string(i);
}

NarrowFacetStone narrow_facet_stone(const Stone& stone, int k) {
  NarrowFacetStone out;
  out.stone = stone;
  out.stone.edges.reset();  // the narrow facets are the rounding now
  out.original_facets = static_cast<int>(stone.facets.size());
  out.k = k;
  if (!stone.edges || k < 1) return out;
  const PreparedStone prepared = prepare_stone(stone);
  for (const auto& face : prepared.faces.faces) {
    for (size_t side = 0; side < face.polygon.size(); ++side) {
      const int a = face.facet;
      const int b = face.neighbour[side];
      if (b < 0 || b < a) continue;  // each edge once, from its lower facet
      const EdgeProfile profile = edge_profile(stone, a, b);
      if (!(profile.radius_mm > 0.0) && profile.curvature_per_mm.empty()) continue;
      const Facet& fa = stone.facets[static_cast<size_t>(a)];
      const Facet& fb = stone.facets[static_cast<size_t>(b)];
      EdgeTurn turn;
      if (!make_edge_turn(fa.normal_in_stone, fb.normal_in_stone, &turn)) continue;
      const Eigen::Vector3d& edge_point =
          prepared.faces.vertices_in_stone[static_cast<size_t>(face.polygon[side])];
      const std::vector<Eigen::Vector3d> points =
          tangent_points(turn, profile, edge_point, fb.distance_mm, fb.normal_in_stone, k);
      for (int i = 1; i <= k; ++i) {
        const double alpha = (i - 0.5) * turn.turn_rad / k;
        Facet narrow;
        narrow.name = narrow_facet_name(fa.name, fb.name, i);
        narrow.group = "edge";
        narrow.normal_in_stone = turn.normal(alpha);
        narrow.distance_mm = narrow.normal_in_stone.dot(points[static_cast<size_t>(i - 1)]);
        out.stone.facets.push_back(narrow);
        out.origin.push_back({a, b, i});
      }
    }
  }
  return out;
}

TraceResult trace_with_narrow_facets(const Stone& stone, const Scene& scene, int k,
                                     const TraceOptions& options) {
  const NarrowFacetStone narrow = narrow_facet_stone(stone, k);
  Scene plain = scene;
  plain.model.edges = EdgeModel::kOff;
  TraceResult result = trace_scene(narrow.stone, plain, options);
  std::map<BeamKey, size_t> by_key;
  for (size_t i = 0; i < result.exit_beams.size(); ++i) by_key[key_of(result.exit_beams[i])] = i;
  std::map<std::tuple<int, int, int>, int> index_of;  // (a, b, i) -> facet index
  for (size_t j = 0; j < narrow.origin.size(); ++j) {
    const NarrowFacetOrigin& o = narrow.origin[j];
    index_of[{o.facet_a, o.facet_b, o.i}] = narrow.original_facets + static_cast<int>(j);
  }
  const auto is_original = [&](int f) { return f < narrow.original_facets; };
  for (ExitBeam& beam : result.exit_beams) {
    bool original_path = true;
    for (int f : beam.path) original_path = original_path && is_original(f);
    if (!original_path) continue;
    for (const ExitBeamEdge& edge : beam.edges) {
      const int own = is_original(edge.facet_a) ? edge.facet_a : edge.facet_b;
      const int narrow_index = own == edge.facet_a ? edge.facet_b : edge.facet_a;
      if (!is_original(own) || is_original(narrow_index)) continue;
      const NarrowFacetOrigin& o =
          narrow.origin[static_cast<size_t>(narrow_index - narrow.original_facets)];
      if (own != o.facet_a && own != o.facet_b) continue;
      int step = -1;
      for (int j = static_cast<int>(beam.path.size()) - 1; j >= 0 && step < 0; --j)
        if (beam.path[j] == own) step = j;
      if (step < 0) continue;
      Protrusion p;
      p.facet_a = own;
      p.facet_b = own == o.facet_a ? o.facet_b : o.facet_a;
      p.step = step;
      EdgeTurn turn;
      make_edge_turn(stone.facets[own].normal_in_stone, stone.facets[p.facet_b].normal_in_stone,
                     &turn);
      p.turn_rad = turn.turn_rad;
      ProtrusionPoint start;
      start.direction_in_rig = beam.direction_in_rig;
      if (beam.screen) start.screen_in_rig = beam.screen->centroid_in_rig;
      start.flux_rel = 1.0;
      p.curve.push_back(start);
      p.end = ProtrusionEnd::kTrace;
      double first_flux = 0.0;
      for (int m = 1; m <= k; ++m) {
        const int i = own == o.facet_a ? m : k + 1 - m;
        std::vector<int> path = beam.path;
        path[step] = index_of.at({o.facet_a, o.facet_b, i});
        const auto found = by_key.find({beam.input_beam, beam.events, path});
        if (found == by_key.end()) {
          p.end = ProtrusionEnd::kDiverged;
          break;
        }
        const ExitBeam& neighbour = result.exit_beams[found->second];
        ProtrusionPoint point;
        point.turn_rad = (m - 0.5) * turn.turn_rad / k;
        point.direction_in_rig = neighbour.direction_in_rig;
        if (neighbour.screen) point.screen_in_rig = neighbour.screen->centroid_in_rig;
        if (m == 1) first_flux = neighbour.flux_w;
        point.flux_rel = first_flux > 0 ? neighbour.flux_w / first_flux : 0.0;
        p.end_turn_rad = point.turn_rad;
        p.curve.push_back(point);
      }
      if (p.curve.size() < 2) continue;
      // The tangent: the chord to the first narrow facet's beam, off the beam's direction.
      const Eigen::Vector3d& d0 = p.curve[0].direction_in_rig;
      const Eigen::Vector3d& d1 = p.curve[1].direction_in_rig;
      p.tangent_in_rig = (d1 - d1.dot(d0) * d0).normalized();
      if (p.curve[0].screen_in_rig && p.curve[1].screen_in_rig)
        p.screen_tangent_in_rig =
            (*p.curve[1].screen_in_rig - *p.curve[0].screen_in_rig).normalized();
      beam.protrusions.push_back(std::move(p));
    }
  }
  return result;
}

}  // namespace facetlab::forward
