#pragma once

// The cut's own parameters as the parameterisation of a fit (thesis ch. 4.4: the "strong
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
//
// The same machinery fits facets tied by symmetry (type "tiers", `--model tiers`;
// inverse/facet_tiers.h), for any stone, a GemCad design too: per tier of facets with the
// same group and CAD slope, one slope change (deg: every facet of the tier turns toward or
// away from the stone's axis by it, n = cos(a) n_cad + sin(a) e_slope) and one distance
// change (mm, the same for all of the tier's facets); a flat tier (table, culet) has only
// the distance. Values are deviations from the CAD, named "<group>_<slope>deg.slope_dev_deg"
// and "<group>_<slope>deg.distance_dev_mm" (e.g. "crown_40.00deg.slope_dev_deg").

#include <Eigen/Core>
#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "forward/cuts/cut_values.h"
#include "forward/cuts/plane.h"
#include "forward/cuts/round_brilliant.h"
#include "forward/cuts/step_cut.h"
#include "forward/stone.h"
#include "inverse/reconstruct.h"
#include "util/math.h"

namespace facetlab::inverse {

struct CutModel {
  // The cut's parameters (cut_model_of) or facets tied in tiers (tier_model_of).
  enum class Kind { kCut, kTiers };
  // The cuts the model fits by their parameters (fitted_cut_of).
  enum class Cut { kChaton, kRoundBrilliant };
  Kind kind = Kind::kCut;
  Cut cut = Cut::kChaton;                        // for Kind::kCut
  std::string type;                              // "chaton", "round_brilliant" or "tiers"
  std::vector<std::string> names;                // the fitted parameters, catalogue names
  std::vector<double> cad_values;                // in the units their names say
  std::vector<double> prior_sigmas;              // same units
  std::map<std::string, double> cad_parameters;  // the stone's complete map (fixed ones too)
  // For Kind::kCut, in the cut's catalogue order (forward/cuts/cut_values.h): the CAD's
  // values, and each one's index in `names` (-1: held at the CAD's), resolved once here so
  // that an evaluation reads no names.
  std::vector<double> cad_catalogue_values;
  std::vector<int> fitted_index;

  // Every facet's plane in the stone frame, in the CAD's facet order, with value k of
  // `names` read from values[k][0] (one Ceres block per value).
  template <typename T>
  std::vector<forward::Plane<T>> planes(const T* const* values) const;
  std::vector<forward::Plane<double>> planes(const std::vector<double>& values) const;

  // The stone's cut parameters with the fitted values in place of the CAD's.
  std::map<std::string, double> parameters_with(const std::vector<double>& values) const;
  // Whether the fitted values are the stone's cut parameters (a tier's are deviations).
  bool values_are_cut_parameters() const { return kind == Kind::kCut; }
  // How the fit's report names the values: "cut.crown_angle_deg", "tier.crown_40.00deg...".
  const char* report_prefix() const { return kind == Kind::kCut ? "cut." : "tier."; }

  // For Kind::kTiers: per facet its tier's slope and distance value (index into names;
  // -1: none, a flat tier's slope), CAD normal, slope direction and CAD distance.
  struct TierFacet {
    int slope_value = -1, distance_value = -1;
    Eigen::Vector3d cad_normal, slope_direction;
    double cad_distance_mm = 0.0;
  };
  std::vector<TierFacet> tier_facets;

 private:
  template <typename T>
  std::vector<forward::Plane<T>> tier_planes(const T* const* values) const;
  template <typename T>
  std::vector<forward::Plane<T>> cut_planes(const T* const* values) const;
};

// The cut the model fits for a stone's cut type. Throws InputError with one line naming the
// type and the cuts the model fits when it is not one of them.
CutModel::Cut fitted_cut_of(const std::string& type);

// The model of the CAD's cut. Throws InputError with one line when the stone has no cut
// parameters (a GemCad design, a stone file without "cut"), when its cut is not one the
// model can fit (chaton, round_brilliant), or when its facets are not the planes its cut
// parameters give (edited after it was made).
CutModel cut_model_of(const forward::Stone& cad, const ReconstructOptions& options);

// The tier model of any stone (see above).
CutModel tier_model_of(const forward::Stone& cad, const ReconstructOptions& options);

template <typename T>
std::vector<forward::Plane<T>> CutModel::planes(const T* const* values) const {
  return kind == Kind::kTiers ? tier_planes(values) : cut_planes(values);
}

template <typename T>
std::vector<forward::Plane<T>> CutModel::tier_planes(const T* const* values) const {
  using std::cos;
  using std::sin;
  std::vector<forward::Plane<T>> planes(tier_facets.size());
  for (std::size_t i = 0; i < tier_facets.size(); ++i) {
    const TierFacet& f = tier_facets[i];
    const T angle_rad = f.slope_value < 0 ? T(0.0) : values[f.slope_value][0] * kRadPerDeg;
    planes[i].normal =
        cos(angle_rad) * f.cad_normal.cast<T>() + sin(angle_rad) * f.slope_direction.cast<T>();
    planes[i].distance_mm =
        f.cad_distance_mm + (f.distance_value < 0 ? T(0.0) : values[f.distance_value][0]);
  }
  return planes;
}

// The cut's own formulas (forward/cuts) on the fitted values and the CAD's held ones; the
// facet set follows the CAD's values.
template <typename T>
std::vector<forward::Plane<T>> CutModel::cut_planes(const T* const* values) const {
  std::vector<T> catalogue(cad_catalogue_values.size());
  for (std::size_t i = 0; i < catalogue.size(); ++i)
    catalogue[i] = fitted_index[i] < 0 ? T(cad_catalogue_values[i]) : values[fitted_index[i]][0];
  const forward::CutValues<T> cut_values{catalogue.data(), cad_catalogue_values.data()};
  switch (cut) {
    case Cut::kChaton:
      return forward::step_cut_planes(
          forward::step_cut_parameters(forward::kChatonOutline, cut_values));
    case Cut::kRoundBrilliant:
      return forward::round_brilliant_planes(forward::round_brilliant_parameters(cut_values));
  }
  return {};  // not reached: `cut` is one of the above
}

}  // namespace facetlab::inverse
