#include "forward/stone_summary.h"

#include <algorithm>
#include <cmath>

#include "util/math.h"

namespace facetlab::forward {
namespace {

void add_tier(std::vector<TierAngle>& tiers, const std::string& group, double angle_deg) {
  for (auto& tier : tiers) {
    if (tier.group == group && std::abs(tier.angle_deg - angle_deg) < 0.01) {
      ++tier.count;
      return;
    }
  }
  tiers.push_back({group, angle_deg, 1});
}

}  // namespace

double girdle_diameter_mm(const StoneGeometry& geometry) {
  double radius = 0.0;
  for (const auto& v : geometry.vertices_in_stone)
    radius = std::max(radius, std::hypot(v.x(), v.y()));
  return 2.0 * radius;
}

StoneSummary summarize_stone(const Stone& stone, const StoneGeometry& geometry) {
  StoneSummary s;
  s.facet_count = static_cast<int>(stone.facets.size());
  s.volume_mm3 = geometry.volume_mm3;
  s.surface_area_mm2 = geometry.surface_area_mm2;
  s.girdle_diameter_mm = girdle_diameter_mm(geometry);
  double z_min = INFINITY;
  double z_max = -INFINITY;
  for (const auto& v : geometry.vertices_in_stone) {
    z_min = std::min(z_min, v.z());
    z_max = std::max(z_max, v.z());
  }
  s.height_mm = z_max - z_min;
  for (const Facet& f : stone.facets) {
    ++s.group_counts[f.group.empty() ? "(none)" : f.group];
    const double nz = f.normal_in_stone.z();
    // Girdle facets stand vertical and the table and culet are flat: no tier angle to list.
    if (std::abs(nz) < 1e-9 || std::abs(std::abs(nz) - 1.0) < 1e-12) continue;
    const double from_axis_deg = std::acos(std::min(1.0, std::abs(nz))) * kDegPerRad;
    add_tier(nz > 0 ? s.crown_angles : s.pavilion_angles, f.group, from_axis_deg);
  }
  s.redundant_facets = geometry.redundant_facets;
  s.tiny_facets = geometry.tiny_facets;
  return s;
}

}  // namespace facetlab::forward
