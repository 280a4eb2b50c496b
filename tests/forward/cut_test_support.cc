#include "tests/forward/cut_test_support.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "util/error.h"
#include "util/math.h"

namespace facetlab::forward::test {
namespace {

// The topology of the solid with vertices closer than tolerance_mm merged: counts, and
// whether every edge borders exactly two facets (a closed surface).
struct Topology {
  int vertices = 0;
  int edges = 0;
  int faces = 0;
  bool closed = true;
};

Topology merged_topology(const StoneGeometry& g, double tolerance_mm) {
  std::vector<Eigen::Vector3d> representatives;
  std::vector<int> cluster_of;
  for (const auto& v : g.vertices_in_stone) {
    int found = -1;
    for (size_t c = 0; c < representatives.size() && found < 0; ++c) {
      if ((representatives[c] - v).norm() < tolerance_mm) found = static_cast<int>(c);
    }
    if (found < 0) {
      found = static_cast<int>(representatives.size());
      representatives.push_back(v);
    }
    cluster_of.push_back(found);
  }
  Topology t;
  std::map<std::pair<int, int>, int> edge_uses;
  for (const auto& polygon : g.facet_polygons) {
    std::vector<int> corners;
    for (int v : polygon) {
      if (corners.empty() || corners.back() != cluster_of[v]) corners.push_back(cluster_of[v]);
    }
    while (corners.size() > 1 && corners.front() == corners.back()) corners.pop_back();
    if (corners.size() < 3) continue;
    ++t.faces;
    for (size_t k = 0; k < corners.size(); ++k) {
      ++edge_uses[std::minmax(corners[k], corners[(k + 1) % corners.size()])];
    }
  }
  t.vertices = static_cast<int>(representatives.size());
  t.edges = static_cast<int>(edge_uses.size());
  for (const auto& [edge, uses] : edge_uses) t.closed = t.closed && uses == 2;
  return t;
}

}  // namespace

Material glass() {
  return *named_material("crown_glass");
}

Stone cut(const std::string& type, const Params& parameters) {
  return make_cut(type, parameters, glass());
}

StoneGeometry geometry(const Stone& stone) {
  return compute_geometry(stone.facets, stone.name);
}

const Facet& facet_named(const Stone& stone, const std::string& name) {
  const int index = stone.facet_index(name);
  if (index < 0) throw std::runtime_error("no facet " + name);
  return stone.facets[index];
}

double tilt_from_up_deg(const Eigen::Vector3d& n) {
  return std::atan2(std::hypot(n.x(), n.y()), n.z()) / kRadPerDeg;
}

double regular_polygon_area_by_apothem(int sides, double apothem_mm) {
  return sides * apothem_mm * apothem_mm * std::tan(kPi / sides);
}

std::vector<Eigen::Vector3d> clustered(const std::vector<Eigen::Vector3d>& points,
                                       double tolerance_mm) {
  std::vector<Eigen::Vector3d> out;
  for (const auto& p : points) {
    const bool seen = std::any_of(out.begin(), out.end(),
                                  [&](const auto& q) { return (p - q).norm() < tolerance_mm; });
    if (!seen) out.push_back(p);
  }
  return out;
}

void expect_closed_solid(const Stone& stone, size_t facet_count, const std::string& label) {
  SCOPED_TRACE(label);
  ASSERT_EQ(stone.facets.size(), facet_count);
  const StoneGeometry g = geometry(stone);
  EXPECT_TRUE(g.redundant_facets.empty()) << g.redundant_facets.front();
  double size_mm = 0.0;
  for (const auto& v : g.vertices_in_stone) size_mm = std::max(size_mm, v.norm());
  const Topology t = merged_topology(g, 1e-9 * size_mm);
  EXPECT_EQ(t.vertices - t.edges + t.faces, 2);
  EXPECT_EQ(t.faces, static_cast<int>(facet_count));
  EXPECT_TRUE(t.closed);
  EXPECT_GT(g.volume_mm3, 0.0);
}

std::string error_of(const std::string& type, const Params& parameters, const Material& material) {
  try {
    make_cut(type, parameters, material);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace facetlab::forward::test
