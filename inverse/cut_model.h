#pragma once

// The cut's own parameters as the parameterisation of a fit (seed ch. 4.4: the "strong
// prior model"): instead of every facet free (4 numbers per facet), the few numbers a
// cutter sets (crown and pavilion angles, table, star and lower-girdle lengths, girdle
// diameter, ...) and the facets follow through the same templated plane construction that
// make_cut uses (forward/cuts/*.h), so Jets run through it unchanged. A stone cut true to
// a symmetric design is fitted with 4-8 numbers; what the cut cannot express (one facet off
// on its own) stays in the residuals, and the free-facet model is the one for that.
//
// Fitted: every continuous parameter of the cut's catalogue entry whose facets exist
// (girdle thickness only with girdle facets, culet size only with a culet); counts such as
// girdle_facets and the switches they imply stay as the CAD has them, so the facet set
// never changes. Values are in the catalogue's units (deg, %, mm). Prior sigmas come from
// the CAD tolerances: an angle has the facet normal's, a length (mm) the facet distance's,
// a percentage of the girdle diameter D the facet distance's as a share of D.

#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "forward/cuts/chaton.h"
#include "forward/cuts/plane.h"
#include "forward/cuts/round_brilliant.h"
#include "forward/stone.h"
#include "inverse/reconstruct.h"

namespace facetlab::inverse {

struct CutModel {
  std::string type;                              // "chaton" or "round_brilliant"
  std::vector<std::string> names;                // the fitted parameters, catalogue names
  std::vector<double> cad_values;                // in the units their names say
  std::vector<double> prior_sigmas;              // same units
  std::map<std::string, double> cad_parameters;  // the stone's complete map (fixed ones too)

  // Every facet's plane in the stone frame, in the CAD's facet order, with value k of
  // `names` read from values[k][0] (one Ceres block per value).
  template <typename T>
  std::vector<forward::Plane<T>> planes(const T* const* values) const;
  std::vector<forward::Plane<double>> planes(const std::vector<double>& values) const;

  // The stone's cut parameters with the fitted values in place of the CAD's.
  std::map<std::string, double> parameters_with(const std::vector<double>& values) const;

 private:
  template <typename T>
  T value(const T* const* values, const std::string& name) const;
};

// The model of the CAD's cut. Throws InputError with one line when the stone has no cut
// parameters (a GemCad design, a stone file without "cut"), when its cut is not one the
// model can fit (chaton, round_brilliant), or when its facets are not the planes its cut
// parameters give (edited after it was made).
CutModel cut_model_of(const forward::Stone& cad, const ReconstructOptions& options);

template <typename T>
T CutModel::value(const T* const* values, const std::string& name) const {
  for (std::size_t k = 0; k < names.size(); ++k)
    if (names[k] == name) return values[k][0];
  return T(cad_parameters.at(name));
}

template <typename T>
std::vector<forward::Plane<T>> CutModel::planes(const T* const* values) const {
  constexpr double kRadPerDeg = M_PI / 180.0;
  auto deg = [&](const char* name) { return value(values, name) * kRadPerDeg; };
  auto pct = [&](const char* name) { return value(values, name) * 0.01; };
  if (type == "chaton") {
    forward::ChatonParameters<T> p;
    p.girdle_diameter_mm = value(values, "girdle_diameter_mm");
    p.crown_angle_rad = deg("crown_angle_deg");
    p.pavilion_angle_rad = deg("pavilion_angle_deg");
    p.table_fraction = pct("table_pct");
    p.girdle_thickness_fraction = pct("girdle_thickness_pct");
    p.culet_fraction = pct("culet_pct");
    p.with_girdle = cad_parameters.at("girdle_thickness_pct") > 0.0;
    p.with_culet = cad_parameters.at("culet_pct") > 0.0;
    return forward::chaton_planes(p);
  }
  forward::RoundBrilliantParameters<T> p;
  p.girdle_diameter_mm = value(values, "girdle_diameter_mm");
  p.crown_angle_rad = deg("crown_angle_deg");
  p.pavilion_angle_rad = deg("pavilion_angle_deg");
  p.table_fraction = pct("table_pct");
  p.star_length_fraction = pct("star_length_pct");
  p.lower_girdle_fraction = pct("lower_girdle_pct");
  p.girdle_thickness_fraction = pct("girdle_thickness_pct");
  p.culet_fraction = pct("culet_pct");
  p.girdle_facets = cad_parameters.at("girdle_thickness_pct") > 0.0
                        ? static_cast<int>(std::lround(cad_parameters.at("girdle_facets")))
                        : 0;
  p.with_culet = cad_parameters.at("culet_pct") > 0.0;
  return forward::round_brilliant_planes(p);
}

}  // namespace facetlab::inverse
