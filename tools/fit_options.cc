#include "tools/fit_options.h"

#include <CLI/CLI.hpp>
#include <map>
#include <string>

#include "tools/command_options.h"
#include "tools/detection_options.h"
#include "util/error.h"

namespace facetlab::cli {

void add_fit_options(CLI::App* command, inverse::ReconstructOptions* o, DetectionSettings* d) {
  // An option whose help shows its default value, checked by `check` when given.
  const auto defaulted = [command](const std::string& name, auto& variable, const std::string& help,
                                   const CLI::Validator& check) {
    command->add_option(name, variable, help)->capture_default_str()->check(check);
  };
  // The names are stone_model_name's, the ones the fit's JSON writes.
  std::map<std::string, inverse::StoneModel> models;
  for (inverse::StoneModel model :
       {inverse::StoneModel::kFacets, inverse::StoneModel::kCut,
        inverse::StoneModel::kCutThenFacets, inverse::StoneModel::kTiers})
    models[inverse::stone_model_name(model)] = model;
  command
      ->add_option("--model", o->model,
                   "Parameterisation: facets (every facet's normal and distance free), cut "
                   "(the cut's own parameters: crown and pavilion angles, table, ...; the CAD "
                   "must come from 'facetlab stone make'), cut+facets (the cut first, then "
                   "every facet from there) or tiers (facets tied by symmetry: one slope and one "
                   "distance change per tier, any stone); docs/reconstruction.md")
      ->transform(CLI::Validator(
          [models](std::string& value) -> std::string {
            const auto found = models.find(value);
            if (found == models.end())
              return "must be facets, cut, cut+facets or tiers, not '" + value + "'";
            value = std::to_string(static_cast<int>(found->second));
            return "";
          },
          ""))
      ->type_name("facets|cut|cut+facets|tiers")
      ->default_str("facets");
  defaulted("--prior-normal-deg", o->prior.facet_normal_deg,
            "CAD tolerance of a facet's normal (one sigma, deg)", number_above_up_to(0, 90));
  defaulted("--prior-distance-mm", o->prior.facet_distance_mm,
            "CAD tolerance of a facet's distance (one sigma, mm)", positive_number());
  defaulted("--prior-tilt-deg", o->prior.seat_tilt_deg,
            "Tolerance of the stone's rotation on its seat (one sigma, deg)",
            number_above_up_to(0, 90));
  defaulted("--prior-offset-mm", o->prior.seat_offset_mm,
            "Tolerance of the stone's position on its seat (one sigma, mm)", positive_number());
  defaulted("--prior-laser-deg", o->prior.laser_tilt_deg,
            "Also fit the laser's direction, per photo, with this tolerance of its tilt "
            "(one sigma, deg, each of two axes across the beam; 0: the rig's laser as "
            "it is)",
            number_between(0, 90));
  // A callback rather than a negated flag ("!--no-distances"), whose help would read
  // "--no-distances{false}".
  command->add_flag_callback(
      "--no-distances", [o] { o->fit_distances = false; },
      "Hold facet distances at the CAD (fit normals and the seat only)");
  defaulted("--flux-sigma-decades", o->flux_sigma_decades,
            "Also fit distances to the traces' fluxes, log10 ratio with this sigma "
            "(0: centroids only; docs/reconstruction.md)",
            non_negative_number());
  defaulted("--flux-distance-sigma-mm", o->flux_distance_sigma_mm,
            "How well distances are known when a beam's flux is matched (mm): a sliver "
            "whose flux the distances move steeply is judged leniently (0: every beam "
            "as strictly as the bulk; docs/reconstruction.md)",
            non_negative_number());
  defaulted("--max-rounds", o->max_rounds, "Simulate/match/fit rounds at most",
            whole_number_between(1, 1000));
  defaulted("--max-depth", o->trace_limits.max_depth, "Tracer: interactions followed per beam",
            whole_number_between(1, 100));
  defaulted("--min-flux-rel", o->trace_limits.min_flux_rel,
            "Tracer: beams below this fraction of the laser's flux are dropped",
            number_above_up_to(0, 1));
  defaulted("--min-predicted-flux-rel", o->min_predicted_flux_rel,
            "Predicted traces dimmer than this fraction of the brightest are not matched",
            number_above_up_to(0, 1));
  defaulted("--final-gate-px", o->gate_schedule_px.back(), "Matching gate of the last rounds (px)",
            positive_number());
  defaulted("--max-solver-iterations", o->max_solver_iterations, "Ceres iterations per fit at most",
            whole_number_between(1, 100000));
  add_detection_options(command, d);
}

}  // namespace facetlab::cli
