#include "forward/gear_tiers.h"

#include <algorithm>
#include <cmath>

#include "util/error.h"
#include "util/math.h"

namespace facetlab::forward {
namespace {

// The angle as printed with the given resolution, so that tiers and the written file agree.
double quantised(double value, double resolution) {
  return std::round(value / resolution) * resolution;
}

// GemCad's signed angle of an outward normal (see GearFacet::angle_deg).
double gemcad_angle_deg(const Eigen::Vector3d& normal) {
  const double tilt_deg = std::acos(std::min(1.0, std::abs(normal.z()))) * kDegPerRad;
  if (normal.z() == 0.0) return -90.0;
  return normal.z() > 0.0 ? tilt_deg : -tilt_deg;
}

// Index of the normal's azimuth on the gear, wrapped into (0, gear].
double gear_index(const Eigen::Vector3d& normal, int gear, double resolution) {
  if (normal.x() == 0.0 && normal.y() == 0.0) return gear;
  const double azimuth_deg = std::atan2(normal.y(), normal.x()) * kDegPerRad;
  double index = std::fmod((azimuth_deg + 90.0) / 360.0 * gear, static_cast<double>(gear));
  if (index < 0.0) index += gear;
  index = quantised(index, resolution);
  return index <= 0.0 ? static_cast<double>(gear) : index;
}

std::string group_of(double angle_deg, bool faces_down) {
  if (angle_deg == 0.0) return faces_down ? "culet" : "table";
  if (std::abs(angle_deg) == 90.0) return "girdle";
  return angle_deg > 0.0 ? "crown" : "pavilion";
}

int group_rank(const std::string& group) {
  static const std::vector<std::string> kOrder = {"culet", "pavilion", "girdle", "crown", "table"};
  return static_cast<int>(std::find(kOrder.begin(), kOrder.end(), group) - kOrder.begin());
}

}  // namespace

bool on_gear(double index) {
  return std::abs(index - std::round(index)) < 1e-6;
}

std::vector<GearTier> gear_tiers(const Stone& stone, const GearTierOptions& options,
                                 const std::string& source) {
  // GemCad's reader takes gears up to 100000 teeth; a real index gear has 32 to 120.
  if (options.gear <= 0 || options.gear > 100000) {
    throw InputError(located(
        source, "index gear",
        "must be a whole number of teeth from 1 to 100000, got " + std::to_string(options.gear)));
  }
  std::vector<GearTier> tiers;
  for (const Facet& facet : stone.facets) {
    GearFacet row;
    row.name = facet.name;
    row.angle_deg =
        quantised(gemcad_angle_deg(facet.normal_in_stone), options.angle_resolution_deg);
    if (row.angle_deg == 0.0) row.angle_deg = 0.0;  // no "-0" for a culet
    row.index = gear_index(facet.normal_in_stone, options.gear, options.index_resolution);
    row.distance_mm = quantised(facet.distance_mm, options.distance_resolution_mm);
    const std::string group = group_of(row.angle_deg, facet.normal_in_stone.z() < 0.0);
    auto tier = std::find_if(tiers.begin(), tiers.end(), [&](const GearTier& t) {
      return t.group == group && t.angle_deg == row.angle_deg && t.distance_mm == row.distance_mm;
    });
    if (tier == tiers.end()) {
      tiers.push_back({group, row.angle_deg, row.distance_mm, {}});
      tier = tiers.end() - 1;
    }
    tier->facets.push_back(row);
  }
  std::stable_sort(tiers.begin(), tiers.end(), [](const GearTier& a, const GearTier& b) {
    return group_rank(a.group) < group_rank(b.group);
  });
  return tiers;
}

}  // namespace facetlab::forward
