#include "inverse/fit_status.h"

#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <string>

#include "inverse/chi_square.h"
#include "inverse/fit_consistency.h"

namespace facetlab::inverse {
namespace {

bool starts_with(const std::string& text, const char* prefix) {
  return text.rfind(prefix, 0) == 0;
}

bool is_nuisance(const FittedParameter& p) {
  return starts_with(p.name, "photo_");
}
bool is_model_value(const FittedParameter& p) {
  return starts_with(p.name, "cut.") || starts_with(p.name, "tier.");
}

// Whether the fit's covariance gave the parameter its sigma (a held one keeps its prior's).
bool moved(const FittedParameter& p) {
  return p.determined || is_nuisance(p);
}

std::string sentence(const char* format, ...) __attribute__((format(printf, 1, 2)));
std::string sentence(const char* format, ...) {
  char text[512];
  va_list args;
  va_start(args, format);
  std::vsnprintf(text, sizeof text, format, args);
  va_end(args);
  return text;
}

void add_consistency_reasons(const std::vector<GroupConsistency>& groups, const char* kind,
                             ReconstructResult* result) {
  for (const GroupConsistency& g : groups) {
    if (g.consistent) continue;
    result->status_reasons.push_back(sentence(
        "The rest of the fit does not predict the %d traces of %s %s (chi-square %.1f on %d "
        "degrees of freedom, p = %.1e): a wrong match, or a %s the model does not describe.",
        g.traces, kind, g.name.c_str(), g.chi2, g.dof, g.p_value,
        std::string(kind) == "photo" ? "photo whose rig or turn" : "facet whose traces"));
  }
}

// Flags the groups beyond the Bonferroni-corrected alarm rate.
void flag_inconsistent(std::vector<GroupConsistency>* groups) {
  int tested = 0;
  for (const GroupConsistency& g : *groups) tested += g.dof > 0;
  for (GroupConsistency& g : *groups)
    g.consistent = g.dof == 0 || g.p_value >= kConsistencyAlarmRate / std::max(1, tested);
}

void add_far_facet_reasons(const ReconstructResult& result, const PriorSigmas& prior,
                           std::vector<std::string>* reasons) {
  for (const FacetDeviation& d : result.deviations) {
    if (d.matched_traces >= kFewTraces) continue;
    const bool normal_far = std::abs(d.normal_deg) > kFarOutsideTolerance * prior.facet_normal_deg;
    const bool distance_far =
        std::abs(d.distance_mm) > kFarOutsideTolerance * prior.facet_distance_mm;
    if (!normal_far && !distance_far) continue;
    reasons->push_back(sentence(
        "Facet %s moved %.3f deg and %.4f mm from its CAD, more than %.0f times its tolerance "
        "(%.2f deg, %.3f mm), on only %d matched traces.",
        d.name.c_str(), d.normal_deg, d.distance_mm, kFarOutsideTolerance, prior.facet_normal_deg,
        prior.facet_distance_mm, d.matched_traces));
  }
}

}  // namespace

int free_parameter_count(const std::vector<FittedParameter>& parameters) {
  bool cut = false;
  for (const FittedParameter& p : parameters) cut = cut || is_model_value(p);
  int count = 0;
  for (const FittedParameter& p : parameters) {
    const bool counted = is_nuisance(p) || (cut ? is_model_value(p) : true);
    count += counted && moved(p);
  }
  return count;
}

ChiSquareCheck chi_square_check(const std::vector<MatchedTrace>& matched,
                                const std::vector<PhotoObservation>& photos,
                                const ReconstructOptions& options, int free_parameters) {
  ChiSquareCheck check;
  for (const MatchedTrace& m : matched) {
    const DetectedTrace& d = photos[m.photo].detected[m.detected];
    const double sigma_px = std::max(options.min_sigma_px, d.sigma_px);
    check.chi2 += (d.pixel - m.beam.pixel).squaredNorm() / (sigma_px * sigma_px);
  }
  check.residuals = 2 * static_cast<int>(matched.size());
  check.free_parameters = free_parameters;
  check.dof = check.residuals - free_parameters;
  if (check.dof < 1) return check;  // no test: too few traces, said by the status
  check.p_value = chi_square_upper_tail(check.chi2, check.dof);
  check.passed = check.p_value >= kChiSquareMinP;
  if (!check.passed) check.sigma_scale = std::sqrt(check.chi2 / check.dof);
  return check;
}

void inflate_sigmas(const ChiSquareCheck& check, ReconstructResult* result) {
  const double scale = check.sigma_scale;
  if (scale == 1.0) return;
  auto sigma_of = [result](const std::string& name) -> const FittedParameter* {
    for (const FittedParameter& p : result->parameters)
      if (p.name == name) return &p;
    return nullptr;
  };
  for (FacetDeviation& d : result->deviations) {
    const FittedParameter* slope = sigma_of(d.name + ".slope_dev_deg");
    const FittedParameter* distance = sigma_of(d.name + ".distance_mm");
    if (slope && moved(*slope)) d.normal_sigma_deg *= scale;
    if (distance && moved(*distance)) d.distance_sigma_mm *= scale;
  }
  for (FittedParameter& p : result->parameters)
    if (moved(p)) p.sigma *= scale;
}

void judge_fit(const PassContext& context, const FitState& state, const RoundMatches& final_round,
               ReconstructResult* result) {
  const ReconstructOptions& options = *context.options;
  std::vector<std::string>& reasons = result->status_reasons;
  reasons.clear();
  const int free_parameters = free_parameter_count(result->parameters);
  ChiSquareCheck& check = result->chi_square;
  check = chi_square_check(final_round.matched, *context.photos, options, free_parameters);
  if (!options.inflate_sigmas) check.sigma_scale = 1.0;
  inflate_sigmas(check, result);

  if (final_round.matched.empty()) {
    reasons.push_back(sentence(
        "No predicted trace matched a detected one within %.1f px: the rig may not be the "
        "photo's, or the CAD not the stone's (its design, its size: a GemCad design has no size "
        "of its own).",
        options.gate_schedule_px.back()));
  } else if (check.residuals < kMinResidualsPerParameter * free_parameters) {
    reasons.push_back(sentence(
        "Only %d traces matched (%d residuals) for %d free parameters: fewer than %.0f residuals "
        "per parameter leave a wrong match unseen; the rig or the CAD may be wrong.",
        result->matched, check.residuals, free_parameters, kMinResidualsPerParameter));
  }
  if (!check.passed) {
    const std::string what = sentence(
        "The residuals are %.2f times the detections' noise (chi-square %.1f on %d degrees of "
        "freedom, p = %.1e)",
        std::sqrt(check.chi2 / check.dof), check.chi2, check.dof, check.p_value);
    if (check.sigma_scale > kWellAboveNoise)
      reasons.push_back(
          what +
          ": well above it, so the model (the rig, the CAD, its size), the matches or the "
          "detections are wrong; "
          "the sigmas are inflated by that factor.");
    else
      result->log.push_back("chi-square check: " + what +
                            "; the sigmas are inflated by that factor");
  }
  add_far_facet_reasons(*result, options.prior, &reasons);

  // Leave-out consistency: free facets, something matched, some redundancy.
  if (!context.setup->cut && check.dof > 0) {
    const FitConsistency consistency =
        leave_out_consistency(*context.setup, final_round.matched, state.parameters,
                              std::max(1.0, options.inflate_sigmas ? check.sigma_scale : 1.0));
    if (consistency.valid) {
      result->facet_consistency = consistency.facets;
      result->photo_consistency = consistency.photos;
      flag_inconsistent(&result->facet_consistency);
      flag_inconsistent(&result->photo_consistency);
      add_consistency_reasons(result->facet_consistency, "facet", result);
      add_consistency_reasons(result->photo_consistency, "photo", result);
    }
  }
  result->status = reasons.empty() ? "ok" : "unreliable";
}

}  // namespace facetlab::inverse
