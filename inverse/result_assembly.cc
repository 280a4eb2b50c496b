#include "inverse/result_assembly.h"

#include <cmath>
#include <map>
#include <string>
#include <tuple>

#include "inverse/cut_fit.h"
#include "inverse/cut_model.h"
#include "inverse/facet_search.h"
#include "inverse/fit_results.h"
#include "inverse/gauge.h"
#include "util/math.h"

namespace facetlab::inverse {
namespace {

// The CAD stone's error on the traces finally matched: their paths as the CAD predicted
// them (paths the CAD does not produce are left out).
double cad_rms_px(const std::vector<MatchedTrace>& matched,
                  const std::vector<std::vector<PredictedBeam>>& cad_prediction,
                  const std::vector<PhotoObservation>& photos) {
  std::map<std::tuple<int, std::vector<int>, std::string>, Eigen::Vector2d> cad_pixel;
  for (std::size_t p = 0; p < cad_prediction.size(); ++p)
    for (const PredictedBeam& b : cad_prediction[p])
      cad_pixel[{static_cast<int>(p), b.path, b.events}] = b.pixel;
  double sum = 0.0;
  int count = 0;
  for (const MatchedTrace& m : matched) {
    const auto it = cad_pixel.find({m.photo, m.beam.path, m.beam.events});
    if (it == cad_pixel.end()) continue;
    sum += (it->second - photos[m.photo].detected[m.detected].pixel).squaredNorm();
    ++count;
  }
  return count > 0 ? std::sqrt(sum / count) : 0.0;
}

std::vector<Eigen::Vector2d> pixels_of(const std::vector<PredictedBeam>& beams) {
  std::vector<Eigen::Vector2d> pixels;
  for (const PredictedBeam& b : beams) pixels.push_back(b.pixel);
  return pixels;
}

}  // namespace

void assemble_result(const PassContext& context, const FitState& state,
                     const std::vector<std::vector<PredictedBeam>>& cad_prediction,
                     const RoundMatches& final_round, const HeldParameters& held,
                     ReconstructResult* result) {
  const forward::Stone& cad = *context.cad;
  const std::vector<PhotoObservation>& photos = *context.photos;
  const ReconstructOptions& options = *context.options;
  const ProblemSetup& setup = *context.setup;
  const FitParameters& parameters = state.parameters;
  const CutModel* cut = setup.cut;
  forward::Stone fitted_stone = stone_from_parameters(cad, parameters);
  for (const MatchedTrace& m : final_round.matched) {
    TraceResidual r;
    r.photo = m.photo;
    r.detected_px = photos[m.photo].detected[m.detected].pixel;
    r.predicted_px = m.beam.pixel;
    r.path = path_names(cad, m.beam.path);
    r.events = m.beam.events;
    for (double angle_rad : photos[m.photo].detected[m.detected].protrusion_angles_rad)
      r.protrusions_detected_deg.push_back(angle_rad * kDegPerRad);
    result->residuals.push_back(r);
  }
  result->matched = static_cast<int>(final_round.matched.size());
  result->unmatched_predicted = final_round.unmatched_predicted;
  result->unmatched_detected = final_round.unmatched_detected;
  result->rms_px = rms_px(final_round.matched, photos);
  result->rms_cad_px = cad_rms_px(final_round.matched, cad_prediction, photos);

  for (std::size_t p = 0; p < photos.size(); ++p) {
    PhotoTraces traces;
    traces.predicted_cad_px = pixels_of(cad_prediction[p]);
    traces.predicted_fitted_px = pixels_of(final_round.predicted[p]);
    for (const DetectedTrace& d : photos[p].detected) traces.detected_px.push_back(d.pixel);
    traces.image_width_px = photos[p].rig.camera.width_px;
    traces.image_height_px = photos[p].rig.camera.height_px;
    result->photos.push_back(std::move(traces));
    result->fitted_pose.push_back(
        photo_pose(photos[p].rig, photos[p].turn_deg, parameters.seats[p]));
  }

  if (cut) {
    // A cut (or the CAD's tiers) is in its own frame (girdle plane z = 0, axis z): no gauge
    // to choose.
    if (cut->values_are_cut_parameters())
      fitted_stone.cut->parameters = cut->parameters_with(state.cut_values);
    result->fitted = fitted_stone;
    result->parameters =
        cut_value_parameters(*cut, state.cut_values, held.cut_covariance, held.held_cut_values);
  } else {
    // Report in the gauge where the fitted stone sits best on the CAD (inverse/gauge.h).
    result->fitted = fitted_stone;
    express_in_cad_gauge(cad, &result->fitted, &result->fitted_pose);
  }
  FitReportInput report;
  report.cad = &cad;
  report.fitted = &result->fitted;
  report.fitted_pose = &result->fitted_pose;
  report.photos = &photos;
  report.raw = &parameters;
  report.covariance = &held.covariance;
  report.held = &setup.held;
  report.options = &options;
  const std::vector<FittedParameter> facet_and_seat = fitted_parameters(report);
  result->parameters.insert(result->parameters.end(), facet_and_seat.begin(), facet_and_seat.end());
  result->deviations = facet_deviations(report);  // in the CAD's facet order
  const std::vector<int> traces = traces_per_facet(final_round.matched, cad.facets.size());
  for (std::size_t f = 0; f < traces.size(); ++f) result->deviations[f].matched_traces = traces[f];
}

}  // namespace facetlab::inverse
