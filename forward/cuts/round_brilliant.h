#pragma once

#include <array>
#include <cmath>
#include <vector>

#include "forward/cuts/cut_info.h"
#include "forward/cuts/cut_values.h"
#include "forward/cuts/plane.h"
#include "forward/stone.h"

namespace facetlab::forward {

// The round brilliant: table, 8 bezels (crown mains), 8 stars, 16 upper girdle facets,
// 8 pavilion mains and 16 lower girdle facets = 57; optional culet (58) and 16 or 32
// vertical girdle facets.
//
// The planes are derived from the points that define a brilliant, so the solid really has
// the brilliant's topology (stars meet at the table corners, upper girdles meet at the
// girdle). Stone frame: girdle plane z = 0, table up +z; R = D/2; g = girdle thickness;
// phi_k = k * 45 deg (mains), psi_k = phi_k + 22.5 deg (stars, halves), k = 0..7.
// - Girdle: a regular 16-gon inscribed in the circle of diameter D, corners G_k at phi_k
//   (where bezel and pavilion main reach the girdle) and H_k at psi_k (where two upper and
//   two lower girdle facets meet). Girdle diameter D = corner-to-corner width, so the stone
//   passes a round hole of diameter D. The crown starts at z = +g/2, the pavilion at -g/2.
// - Table: octagon with its corners T_k on the bezel axes phi_k at radius table * R (table_pct
//   is its corner-to-corner width in per cent of D), at height z_T = g/2 + R (1 - table)
//   tan(crown): the usual "crown height = tan(crown) (1 - table) / 2".
// - Bezel k: tilted by the crown angle toward phi_k, through G_k; its top vertex is T_k.
// - Star k: through the table edge T_k T_{k+1} and the star tip S_k, which lies on the
//   bezel ridge at psi_k. Star length (GIA) = horizontal distance from the table edge to S_k
//   over the distance from the table edge to the girdle, along psi_k:
//   r_S = r_T cos(22.5) + star * (R - r_T cos(22.5)). The tip lies below the table corners
//   only if r_S cos(22.5) > r_T, which bounds the star length from below (make_cut checks).
// - Upper girdle 2k+1 through G_k, H_k, S_k; 2k+2 through H_k, G_{k+1}, S_k.
// - Pavilion main k: tilted by the pavilion angle toward phi_k, through G_k (at -g/2); the
//   mains meet at the culet point z = -(g/2 + R tan(pavilion)).
// - Lower girdle tips L_k on the ridge of mains k, k+1 at psi_k; lower half length (GIA) =
//   horizontal distance from the girdle to L_k over the girdle-to-centre distance:
//   r_L = R (1 - lower). Lower girdle 2k+1 through G_k, L_k, H_k; 2k+2 through H_k, L_k,
//   G_{k+1}.
// - Culet (with_culet): horizontal octagon, corners on the pavilion ridges at psi_k, with
//   corner-to-corner width culet * D; it must stay above the lower girdle tips (culet < 1 -
//   lower).
// - Girdle facets (g > 0): 16 vertical facets through consecutive 16-gon corners, facing
//   11.25 + j * 22.5 deg; or 32 through the corners of the regular 32-gon that adds the
//   points at 11.25 + j * 22.5 deg on the same circle, facing 5.625 + j * 11.25 deg. g is the
//   girdle height at the 16 points G_k, H_k; with 32 facets the girdle is thinner between
//   them (the upper and lower girdle facets dip toward the added corners), and g must exceed
//   that dip (make_cut checks).
//
// Defaults (the catalogue's): crown 34.5 deg and pavilion 40.75 deg (Tolkowsky), table 57 %,
// star 50 %, lower half 77 % (GIA-typical), D = 5 mm, no girdle, no culet.
template <typename T>
struct RoundBrilliantParameters {
  T girdle_diameter_mm = T(0.0);
  T crown_angle_rad = T(0.0);
  T pavilion_angle_rad = T(0.0);
  T table_fraction = T(0.0);
  T star_length_fraction = T(0.0);
  T lower_girdle_fraction = T(0.0);
  T girdle_thickness_fraction = T(0.0);  // of D; used only when girdle_facets > 0
  T culet_fraction = T(0.0);             // of D; used only with with_culet
  int girdle_facets = 0;                 // 0 (sharp girdle), 16 or 32
  bool with_culet = false;
};

// The brilliant's parameters in catalogue order (round_brilliant_cut_info).
struct RoundBrilliantValue {
  enum : int {
    kGirdleDiameterMm,
    kCrownAngleDeg,
    kPavilionAngleDeg,
    kTablePct,
    kStarLengthPct,
    kLowerGirdlePct,
    kGirdleThicknessPct,
    kGirdleFacets,
    kCuletPct,
    kCount
  };
};

// The girdle facet count and the culet switch come from the layout values, so a fit keeps
// the facet set.
template <typename T>
RoundBrilliantParameters<T> round_brilliant_parameters(const CutValues<T>& v) {
  using V = RoundBrilliantValue;
  RoundBrilliantParameters<T> p;
  p.girdle_diameter_mm = v.values[V::kGirdleDiameterMm];
  p.crown_angle_rad = radians_from_degrees(v.values[V::kCrownAngleDeg]);
  p.pavilion_angle_rad = radians_from_degrees(v.values[V::kPavilionAngleDeg]);
  p.table_fraction = fraction_from_percent(v.values[V::kTablePct]);
  p.star_length_fraction = fraction_from_percent(v.values[V::kStarLengthPct]);
  p.lower_girdle_fraction = fraction_from_percent(v.values[V::kLowerGirdlePct]);
  p.girdle_thickness_fraction = fraction_from_percent(v.values[V::kGirdleThicknessPct]);
  p.culet_fraction = fraction_from_percent(v.values[V::kCuletPct]);
  p.girdle_facets = fraction_from_percent(v.layout[V::kGirdleThicknessPct]) > 0.0
                        ? static_cast<int>(v.layout[V::kGirdleFacets])
                        : 0;
  p.with_culet = fraction_from_percent(v.layout[V::kCuletPct]) > 0.0;
  return p;
}

// The defining points of a brilliant (see above), index k = 0..7.
template <typename T>
struct RoundBrilliantPoints {
  std::array<Vec3<T>, 8> table_corner;       // T_k
  std::array<Vec3<T>, 8> star_tip;           // S_k
  std::array<Vec3<T>, 8> upper_main_girdle;  // G_k at +g/2
  std::array<Vec3<T>, 8> upper_half_girdle;  // H_k at +g/2
  std::array<Vec3<T>, 8> lower_main_girdle;  // G_k at -g/2
  std::array<Vec3<T>, 8> lower_half_girdle;  // H_k at -g/2
  std::array<Vec3<T>, 8> lower_girdle_tip;   // L_k
  T table_z_mm;
  T girdle_top_z_mm;   // g/2: where the crown starts (the pavilion starts at -g/2)
  T culet_point_z_mm;  // where the pavilion mains meet
};

template <typename T>
RoundBrilliantPoints<T> round_brilliant_points(const RoundBrilliantParameters<T>& p) {
  using cut_detail::point_at;
  using std::tan;
  const double cos_sector = std::cos(kPi / 8.0);  // cos 22.5 deg
  const T radius_mm = p.girdle_diameter_mm * 0.5;
  const T half_girdle_mm =
      p.girdle_facets > 0 ? p.girdle_thickness_fraction * p.girdle_diameter_mm * 0.5 : T(0.0);
  const T tan_crown = tan(p.crown_angle_rad);
  const T tan_pavilion = tan(p.pavilion_angle_rad);
  const T table_radius_mm = p.table_fraction * radius_mm;
  const T star_radius_mm = table_radius_mm * cos_sector +
                           p.star_length_fraction * (radius_mm - table_radius_mm * cos_sector);
  const T lower_tip_radius_mm = radius_mm * (T(1.0) - p.lower_girdle_fraction);

  RoundBrilliantPoints<T> points;
  points.girdle_top_z_mm = half_girdle_mm;
  points.table_z_mm = half_girdle_mm + (radius_mm - table_radius_mm) * tan_crown;
  points.culet_point_z_mm = -(half_girdle_mm + radius_mm * tan_pavilion);
  const T star_z_mm = half_girdle_mm + (radius_mm - star_radius_mm * cos_sector) * tan_crown;
  const T lower_tip_z_mm =
      -(half_girdle_mm + (radius_mm - lower_tip_radius_mm * cos_sector) * tan_pavilion);
  for (int k = 0; k < 8; ++k) {
    const double main_rad = k * kPi / 4.0;
    const double half_rad = main_rad + kPi / 8.0;
    points.table_corner[k] = point_at(main_rad, table_radius_mm, points.table_z_mm);
    points.star_tip[k] = point_at(half_rad, star_radius_mm, star_z_mm);
    points.upper_main_girdle[k] = point_at(main_rad, radius_mm, half_girdle_mm);
    points.upper_half_girdle[k] = point_at(half_rad, radius_mm, half_girdle_mm);
    points.lower_main_girdle[k] = point_at(main_rad, radius_mm, T(-half_girdle_mm));
    points.lower_half_girdle[k] = point_at(half_rad, radius_mm, T(-half_girdle_mm));
    points.lower_girdle_tip[k] = point_at(half_rad, lower_tip_radius_mm, lower_tip_z_mm);
  }
  return points;
}

// Planes in this order: table, bezel_1..8, star_1..8, upper_girdle_1..16,
// girdle_1..16|32 (girdle_facets > 0), pavilion_1..8, lower_girdle_1..16, culet (with_culet).
template <typename T>
std::vector<Plane<T>> round_brilliant_planes(const RoundBrilliantParameters<T>& p) {
  using cut_detail::plane_through;
  using std::tan;
  const RoundBrilliantPoints<T> pt = round_brilliant_points(p);
  const T radius_mm = p.girdle_diameter_mm * 0.5;
  const auto next = [](int k) { return (k + 1) % 8; };

  std::vector<Plane<T>> planes;
  planes.push_back(cut_detail::horizontal_plane(pt.table_z_mm, true));
  for (int k = 0; k < 8; ++k) {
    planes.push_back(cut_detail::tilted_plane(k * kPi / 4.0, p.crown_angle_rad, true, radius_mm,
                                              pt.girdle_top_z_mm));
  }
  for (int k = 0; k < 8; ++k) {
    planes.push_back(plane_through(pt.table_corner[k], pt.star_tip[k], pt.table_corner[next(k)]));
  }
  for (int k = 0; k < 8; ++k) {
    planes.push_back(
        plane_through(pt.upper_main_girdle[k], pt.upper_half_girdle[k], pt.star_tip[k]));
    planes.push_back(
        plane_through(pt.upper_half_girdle[k], pt.upper_main_girdle[next(k)], pt.star_tip[k]));
  }
  if (p.girdle_facets > 0) {
    const int count = p.girdle_facets;
    const double step_rad = 2.0 * kPi / count;
    for (int j = 0; j < count; ++j) {
      planes.push_back(cut_detail::vertical_plane((j + 0.5) * step_rad,
                                                  T(radius_mm * std::cos(0.5 * step_rad))));
    }
  }
  for (int k = 0; k < 8; ++k) {
    planes.push_back(cut_detail::tilted_plane(k * kPi / 4.0, p.pavilion_angle_rad, false, radius_mm,
                                              T(-pt.girdle_top_z_mm)));
  }
  for (int k = 0; k < 8; ++k) {
    planes.push_back(
        plane_through(pt.lower_main_girdle[k], pt.lower_girdle_tip[k], pt.lower_half_girdle[k]));
    planes.push_back(plane_through(pt.lower_half_girdle[k], pt.lower_girdle_tip[k],
                                   pt.lower_main_girdle[next(k)]));
  }
  if (p.with_culet) {
    const double cos_sector = std::cos(kPi / 8.0);
    const T culet_z_mm =
        pt.culet_point_z_mm + radius_mm * p.culet_fraction * cos_sector * tan(p.pavilion_angle_rad);
    planes.push_back(cut_detail::horizontal_plane(culet_z_mm, false));
  }
  return planes;
}

CutInfo round_brilliant_cut_info();

// Checks the relations between parameters that single ranges cannot express (star length
// against table, culet against lower half length, girdle facet count, girdle against the dip
// of 32 girdle facets); throws InputError naming the parameter. `values` are complete, in
// catalogue order.
void check_round_brilliant_parameters(const CutValues<double>& values);

// "table", "bezel_1".."bezel_8", "star_1".."star_8", "upper_girdle_1".."upper_girdle_16",
// "girdle_1".., "pavilion_1".."pavilion_8", "lower_girdle_1".."lower_girdle_16", "culet".
// Groups: table, crown (bezels, stars, upper girdles), girdle, pavilion (mains, lower
// girdles), culet.
std::vector<Facet> round_brilliant_facets(const RoundBrilliantParameters<double>& parameters);

}  // namespace facetlab::forward
