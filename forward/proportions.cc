#include "forward/proportions.h"

#include <algorithm>
#include <cmath>

#include "forward/stone_summary.h"
#include "util/error.h"
#include "util/math.h"

namespace facetlab::forward {
namespace {

// A vertex at least this fraction of the girdle radius from the axis is a girdle corner: it
// keeps the corners of 12- to 32-sided girdles and leaves out the mid-edge points.
constexpr double kGirdleCornerFraction = 0.99;
// A facet "reaches" the table or the bottom when a vertex lies within this fraction of D.
constexpr double kReachFraction = 0.01;
// A facet is on the crown (pavilion) side when its normal rises (falls) more than 3 deg above
// (below) the girdle plane: a fitted girdle facet, a little off vertical, is not.
constexpr double kSideSin = 0.052335956242943835;  // sin 3 deg
// A facet within this tilt of the axis is flat (table or culet).
constexpr double kFlatCos = 0.99984769515639127;  // cos 1 deg

double radius_of(const Eigen::Vector3d& v) {
  return std::hypot(v.x(), v.y());
}

double tilt_deg(const Eigen::Vector3d& normal) {
  return std::acos(std::min(1.0, std::abs(normal.z()))) * kDegPerRad;
}

// The largest facet whose normal is within 1 deg of +z, or -1.
int table_facet(const Stone& stone, const StoneGeometry& geometry) {
  int best = -1;
  for (size_t f = 0; f < stone.facets.size(); ++f) {
    if (geometry.facet_polygons[f].empty() || stone.facets[f].normal_in_stone.z() < kFlatCos) {
      continue;
    }
    if (best < 0 || geometry.facet_area_mm2[f] > geometry.facet_area_mm2[best]) best = f;
  }
  return best;
}

// Widest extent of a polygon: its largest vertex-to-vertex distance (corner to corner).
double polygon_width_mm(const std::vector<int>& polygon, const StoneGeometry& geometry) {
  double width = 0.0;
  for (int a : polygon) {
    for (int b : polygon) {
      width =
          std::max(width, (geometry.vertices_in_stone[a] - geometry.vertices_in_stone[b]).norm());
    }
  }
  return width;
}

bool has_vertex(const std::vector<int>& polygon, const std::vector<bool>& marked) {
  return std::any_of(polygon.begin(), polygon.end(), [&](int v) { return marked[v]; });
}

// Facets of one side (up: crown) that share an edge with a facet not on that side (a girdle
// facet, or across a sharp girdle the other side's): the facets that meet the girdle.
std::vector<bool> meets_girdle(const Stone& stone, const StoneGeometry& geometry, bool up) {
  const auto on_side = [&](int f) {
    const double nz = stone.facets[f].normal_in_stone.z();
    return (up ? nz : -nz) >= kSideSin;
  };
  std::vector<bool> meets(stone.facets.size(), false);
  for (const PolyhedronEdge& edge : geometry.edges) {
    if (edge.facet_left < 0 || edge.facet_right < 0) continue;
    if (on_side(edge.facet_left) && !on_side(edge.facet_right)) meets[edge.facet_left] = true;
    if (on_side(edge.facet_right) && !on_side(edge.facet_left)) meets[edge.facet_right] = true;
  }
  return meets;
}

// The mains on one side (up: crown): sloped facets through a girdle corner that also reach
// the top (or the bottom) of the stone, like a brilliant's bezels and pavilion mains; when
// none does (a crown that ends in a point of shallower facets), the facets that meet the
// girdle along an edge. Of these, the tier of the largest: those within 1 deg of its tilt.
std::vector<int> main_facets(const Stone& stone, const StoneGeometry& geometry, bool up,
                             const std::vector<bool>& corner, const std::vector<bool>& end) {
  const std::vector<bool> at_girdle = meets_girdle(stone, geometry, up);
  std::vector<int> along_girdle, reaching;
  for (size_t f = 0; f < stone.facets.size(); ++f) {
    const double nz = stone.facets[f].normal_in_stone.z();
    const std::vector<int>& polygon = geometry.facet_polygons[f];
    if (polygon.empty() || std::abs(nz) >= kFlatCos || (up ? nz : -nz) < kSideSin) continue;
    if (at_girdle[f]) along_girdle.push_back(static_cast<int>(f));
    if (has_vertex(polygon, corner) && has_vertex(polygon, end)) {
      reaching.push_back(static_cast<int>(f));
    }
  }
  const std::vector<int>& candidates = reaching.empty() ? along_girdle : reaching;
  if (candidates.empty()) return {};
  const int largest = *std::max_element(candidates.begin(), candidates.end(), [&](int a, int b) {
    return geometry.facet_area_mm2[a] < geometry.facet_area_mm2[b];
  });
  const double tier_deg = tilt_deg(stone.facets[largest].normal_in_stone);
  std::vector<int> mains;
  for (int f : candidates) {
    if (std::abs(tilt_deg(stone.facets[f].normal_in_stone) - tier_deg) <= 1.0) mains.push_back(f);
  }
  return mains;
}

double mean_tilt_deg(const Stone& stone, const std::vector<int>& facets) {
  double sum = 0.0;
  for (int f : facets) sum += tilt_deg(stone.facets[f].normal_in_stone);
  return sum / static_cast<double>(facets.size());
}

std::vector<std::string> names_of(const Stone& stone, const std::vector<int>& facets) {
  std::vector<std::string> names;
  for (int f : facets) names.push_back(stone.facets[f].name);
  return names;
}

}  // namespace

const std::array<const char*, kProportionCount>& proportion_names() {
  static const std::array<const char*, kProportionCount> kNames = {
      "crown_angle_deg", "pavilion_angle_deg", "table_pct",       "crown_height_pct",
      "girdle_pct",      "pavilion_depth_pct", "total_depth_pct", "girdle_diameter_mm"};
  return kNames;
}

std::array<double, kProportionCount> proportion_values(const Proportions& p) {
  return {p.crown_angle_deg, p.pavilion_angle_deg, p.table_pct,       p.crown_height_pct,
          p.girdle_pct,      p.pavilion_depth_pct, p.total_depth_pct, p.girdle_diameter_mm};
}

Proportions measure_proportions(const Stone& stone, const StoneGeometry& geometry,
                                const std::string& source) {
  Proportions p;
  const std::vector<Eigen::Vector3d>& vertices = geometry.vertices_in_stone;
  p.girdle_diameter_mm = girdle_diameter_mm(geometry);
  const double d = p.girdle_diameter_mm;
  double z_top = -INFINITY, z_bottom = INFINITY;
  for (const Eigen::Vector3d& v : vertices) {
    z_top = std::max(z_top, v.z());
    z_bottom = std::min(z_bottom, v.z());
  }
  std::vector<bool> corner(vertices.size()), top(vertices.size()), bottom(vertices.size());
  double girdle_upper = -INFINITY, girdle_lower = INFINITY;
  for (size_t v = 0; v < vertices.size(); ++v) {
    corner[v] = radius_of(vertices[v]) >= kGirdleCornerFraction * 0.5 * d;
    top[v] = vertices[v].z() >= z_top - kReachFraction * d;
    bottom[v] = vertices[v].z() <= z_bottom + kReachFraction * d;
    if (!corner[v]) continue;
    girdle_upper = std::max(girdle_upper, vertices[v].z());
    girdle_lower = std::min(girdle_lower, vertices[v].z());
  }
  const std::vector<int> crown = main_facets(stone, geometry, true, corner, top);
  const std::vector<int> pavilion = main_facets(stone, geometry, false, corner, bottom);
  if (crown.empty() || pavilion.empty() || !(d > 0.0)) {
    throw InputError(located(source, "proportions",
                             std::string("no ") + (crown.empty() ? "crown" : "pavilion") +
                                 " facet reaches the girdle: not a crown-and-pavilion stone"));
  }
  p.crown_angle_deg = mean_tilt_deg(stone, crown);
  p.pavilion_angle_deg = mean_tilt_deg(stone, pavilion);
  p.crown_mains = names_of(stone, crown);
  p.pavilion_mains = names_of(stone, pavilion);
  const int table = table_facet(stone, geometry);
  if (table >= 0)
    p.table_pct = 100.0 * polygon_width_mm(geometry.facet_polygons[table], geometry) / d;
  p.crown_height_pct = 100.0 * (z_top - girdle_upper) / d;
  p.girdle_pct = 100.0 * (girdle_upper - girdle_lower) / d;
  p.pavilion_depth_pct = 100.0 * (girdle_lower - z_bottom) / d;
  p.total_depth_pct = 100.0 * (z_top - z_bottom) / d;
  return p;
}

}  // namespace facetlab::forward
