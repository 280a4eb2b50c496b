#include "inverse/cut_model.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "forward/cuts.h"
#include "inverse/facet_tiers.h"
#include "util/error.h"
#include "util/math.h"

namespace facetlab::inverse {
namespace {

// The cuts the model fits by their parameters, with the type names of their stones.
const std::vector<std::pair<std::string, CutModel::Cut>>& fitted_cuts() {
  static const std::vector<std::pair<std::string, CutModel::Cut>> cuts = {
      {"chaton", CutModel::Cut::kChaton}, {"round_brilliant", CutModel::Cut::kRoundBrilliant}};
  return cuts;
}

// A parameter whose facets do not exist in the CAD (zero girdle or culet) would change the
// facet set if it moved; a count is not continuous.
bool fittable(const forward::CutParameterInfo& info, const std::map<std::string, double>& cad) {
  if (info.unit == "count") return false;
  if (info.name == "girdle_thickness_pct" || info.name == "culet_pct")
    return cad.at(info.name) > 0.0;
  return true;
}

double prior_sigma(const forward::CutParameterInfo& info, const PriorSigmas& prior,
                   double girdle_diameter_mm) {
  if (info.unit == "deg") return prior.facet_normal_deg;
  if (info.unit == "%") return 100.0 * prior.facet_distance_mm / girdle_diameter_mm;
  return prior.facet_distance_mm;  // mm
}

// The CAD's facets against the planes of its cut: the model is only the CAD's if they agree.
void check_planes_match(const forward::Stone& cad, const CutModel& model) {
  const std::vector<forward::Plane<double>> planes = model.planes(model.cad_values);
  if (planes.size() != cad.facets.size())
    throw InputError("reconstruct --model cut: stone '" + cad.name + "' has " +
                     std::to_string(cad.facets.size()) + " facets, its cut parameters give " +
                     std::to_string(planes.size()));
  for (std::size_t i = 0; i < planes.size(); ++i) {
    const forward::Facet& facet = cad.facets[i];
    const double normal_error = (planes[i].normal - facet.normal_in_stone.normalized()).norm();
    const double distance_error_mm = std::abs(planes[i].distance_mm - facet.distance_mm);
    if (normal_error > 1e-7 || distance_error_mm > 1e-7)
      throw InputError("reconstruct --model cut: facet '" + facet.name + "' of stone '" + cad.name +
                       "' is not where its cut parameters put it (edited after it was "
                       "made?): use --model facets");
  }
}

}  // namespace

std::vector<forward::Plane<double>> CutModel::planes(const std::vector<double>& values) const {
  std::vector<const double*> blocks;
  for (const double& v : values) blocks.push_back(&v);
  return planes<double>(blocks.data());
}

std::map<std::string, double> CutModel::parameters_with(const std::vector<double>& values) const {
  std::map<std::string, double> out = cad_parameters;
  for (std::size_t k = 0; k < names.size(); ++k) out[names[k]] = values[k];
  return out;
}

CutModel::Cut fitted_cut_of(const std::string& type) {
  std::string known;
  for (const auto& [name, cut] : fitted_cuts()) {
    if (name == type) return cut;
    known += (known.empty() ? "" : " and ") + name;
  }
  throw InputError("reconstruct --model cut: cut '" + type +
                   "' cannot be fitted by its parameters (" + known + " can): use --model facets");
}

CutModel cut_model_of(const forward::Stone& cad, const ReconstructOptions& options) {
  if (!cad.cut)
    throw InputError("reconstruct --model cut: stone '" + cad.name +
                     "' has no cut parameters (it was not made by 'facetlab stone make'): use "
                     "--model facets");
  CutModel model;
  model.cut = fitted_cut_of(cad.cut->type);
  const forward::CutInfo* info = forward::find_cut(cad.cut->type);
  model.type = cad.cut->type;
  model.cad_parameters = cad.cut->parameters;
  for (const forward::CutParameterInfo& p : info->parameters)
    if (!model.cad_parameters.count(p.name))
      throw InputError("reconstruct --model cut: stone '" + cad.name + "': cut parameter '" +
                       p.name + "' missing");
  const double girdle_diameter_mm = model.cad_parameters.at("girdle_diameter_mm");
  for (const forward::CutParameterInfo& p : info->parameters) {
    model.cad_catalogue_values.push_back(model.cad_parameters.at(p.name));
    model.fitted_index.push_back(-1);
    if (!fittable(p, model.cad_parameters)) continue;
    if (p.unit == "mm" && !options.fit_distances) continue;  // --no-distances: lengths held
    model.fitted_index.back() = static_cast<int>(model.names.size());
    model.names.push_back(p.name);
    model.cad_values.push_back(model.cad_parameters.at(p.name));
    model.prior_sigmas.push_back(prior_sigma(p, options.prior, girdle_diameter_mm));
  }
  check_planes_match(cad, model);
  return model;
}

CutModel tier_model_of(const forward::Stone& cad, const ReconstructOptions& options) {
  const FacetTiers tiers = facet_tiers(cad);
  CutModel model;
  model.kind = CutModel::Kind::kTiers;
  model.type = "tiers";
  std::vector<int> slope_value(tiers.tiers, -1), distance_value(tiers.tiers, -1);
  std::vector<bool> named(tiers.tiers, false);
  std::vector<std::string> stems;
  for (std::size_t i = 0; i < cad.facets.size(); ++i) {
    const int tier = tiers.tier_of_facet[i];
    if (named[tier]) continue;
    named[tier] = true;
    const Eigen::Vector3d& n = tiers.cad_normal[i];
    const double slope_deg = std::acos(std::min(1.0, std::abs(n.z()))) * 180.0 / kPi;
    char text[96];
    std::snprintf(text, sizeof text, "%s_%.2fdeg", cad.facets[i].group.c_str(), slope_deg);
    // Two tiers of one group and slope (one facing up, one down) get distinct names.
    std::string stem = text;
    for (int copy = 2; std::find(stems.begin(), stems.end(), stem) != stems.end(); ++copy)
      stem = std::string(text) + "_" + std::to_string(copy);
    stems.push_back(stem);
    // A flat tier has no slope to change: tilting it is the seat's tilt.
    if (std::abs(n.z()) < 1.0 - 1e-12) {
      slope_value[tier] = static_cast<int>(model.names.size());
      model.names.push_back(stem + ".slope_dev_deg");
      model.prior_sigmas.push_back(options.prior.facet_normal_deg);
    }
    if (options.fit_distances) {
      distance_value[tier] = static_cast<int>(model.names.size());
      model.names.push_back(stem + ".distance_dev_mm");
      model.prior_sigmas.push_back(options.prior.facet_distance_mm);
    }
  }
  model.cad_values.assign(model.names.size(), 0.0);
  for (std::size_t i = 0; i < cad.facets.size(); ++i) {
    const int tier = tiers.tier_of_facet[i];
    model.tier_facets.push_back({slope_value[tier], distance_value[tier], tiers.cad_normal[i],
                                 tiers.slope_direction[i], tiers.cad_distance_mm[i]});
  }
  return model;
}

}  // namespace facetlab::inverse
