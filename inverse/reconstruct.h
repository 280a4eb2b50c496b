#pragma once

// The main job (thesis ch. 4.4, 8): from the CAD stone and the traces detected in one or more
// screen photos, find the facet geometry that best explains them.
//
// The loop alternates, because the facet path of a trace changes as facets move:
//   simulate the current stone -> predicted traces in each photo (pixels)
//   -> match them to the detected traces (inverse/correspondence.h, gate shrinking)
//   -> Ceres: trace positions along each matched beam's fixed facet path, differentiated
//      with Jets through the same templated optics the tracer uses, plus the CAD prior
//   -> repeat until the matches stop changing.
// Then the covariance says which parameters the photos determine; the rest are held at
// their prior and the fit is repeated.

#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

#include "forward/scene.h"
#include "forward/stone.h"
#include "inverse/correspondence.h"
#include "inverse/fit_checks.h"
#include "rig/rig.h"

namespace facetlab::inverse {

// One photo: what was detected in it and the rig that took it. The stone sits on its seat
// turned by turn_deg about the rig's z axis (several photos of the same stone turned, seed
// ch. 4.4), on top of the rig's nominal stone pose.
struct PhotoObservation {
  std::string name;  // the photo's file, for messages and the report
  rig::Rig rig;
  double turn_deg = 0.0;
  std::vector<DetectedTrace> detected;
};

// The CAD tolerances: the "strong prior model" of ch. 4.4. One sigma each.
struct PriorSigmas {
  double facet_normal_deg = 1.0;  // every facet's normal, each tangent direction
  double facet_distance_mm = 0.05;
  double seat_tilt_deg = 1.0;   // the stone's rotation on its seat, per photo
  double seat_offset_mm = 0.1;  // its displacement on the seat, per photo
  // The laser's tilt, per photo, each of two axes across the beam (inverse/laser_tilt.h);
  // 0: the laser is taken as the rig says and not fitted.
  double laser_tilt_deg = 0.0;
  bool laser_tilt_fitted() const { return laser_tilt_deg > 0.0; }
};

// How the stone is parameterised (inverse/cut_model.h).
enum class StoneModel {
  kFacets,  // every facet free: its normal on the sphere and its distance
  kCut,     // the cut's own parameters (crown and pavilion angles, table, ...)
  // The cut's parameters first, then every facet free from the cut's fit, with the facets'
  // prior centred there (the CAD tolerances as its spread): for a stone whose cut is off its
  // CAD as a whole (a crown angle 0.4 deg off moves every crown facet) and whose facets are
  // off their cut by a little more each.
  kCutThenFacets,
  // Facets tied by symmetry (inverse/facet_tiers.h): per tier one slope and one distance
  // change; for any stone, a GemCad design too.
  kTiers,
};

// "facets", "cut", "cut+facets", "tiers": the name on the command line and in the fit's JSON.
inline const char* stone_model_name(StoneModel model) {
  switch (model) {
    case StoneModel::kCut:
      return "cut";
    case StoneModel::kCutThenFacets:
      return "cut+facets";
    case StoneModel::kTiers:
      return "tiers";
    default:
      return "facets";
  }
}

struct ReconstructOptions {
  StoneModel model = StoneModel::kFacets;
  PriorSigmas prior;
  forward::TraceLimits trace_limits{8, 1e-5, 0.0, 200'000};
  // Predicted traces dimmer than this fraction of a photo's brightest one are not matched
  // (a detector would not see them).
  double min_predicted_flux_rel = 1e-4;
  std::vector<double> gate_schedule_px = {40.0, 25.0, 15.0, 8.0, 3.0};
  // Per round, the longest paths (number of events) matched: short paths move least when
  // facets are off (a reflection off the crown moves by twice the facet error, a beam
  // reflected inside six times by much more), so they are fitted first and bring the
  // others within reach.
  std::vector<int> depth_schedule = {4, 4, 4, 30};
  // Per round, how many of the brightest predicted traces are matched: bright traces are
  // few, far apart and detected for sure.
  std::vector<int> count_schedule = {1 << 20};
  // Per round, predictions follow the parameters along their paths and are matched again
  // this many times (the gate shrinking by 0.6 each time) before a re-simulation.
  int passes_per_round = 6;
  // The cap on the matching cost per decade^2 of flux disagreement (inverse/correspondence.h).
  // The weight used is data-driven, 1/(2.5 sigma)^2 from the flux scatter of pairs whose
  // positions agree (inverse/flux_agreement.h), and at most this: fluxes separate
  // neighbouring traces well once the stone is close (they spread over four decades while a
  // facet error of 0.5 deg changes a beam's flux by tens of per cent).
  double match_flux_weight = 16.0;
  // How well the distances are known when a beam's flux is judged (mm): once the beams carry
  // distance slopes, each beam's predicted flux is taken as uncertain by its slopes times
  // this (inverse/flux_agreement.h, distance_flux_sigma), on top of the bulk's spread. A
  // brilliant's slivers change flux by tens of per cent per 10 um, while the fits determine
  // distances to ~10 um (6-9 um rms from one photo, docs/reconstruction.md); judged as
  // strictly as the bulk, their true detections were never matched. 0: every beam alike.
  double flux_distance_sigma_mm = 0.01;
  // The first round is tried with up to this many matching variants (1-4); the one that
  // explains the most detections is kept.
  int first_round_variants = 4;
  // The first round's first passes fit one slope change per tier of facets tied by
  // symmetry and the seat (the tier model of --model tiers, inverse/cut_model.h, with its
  // distances held) before every facet is set free: few parameters cannot bend to fit the
  // wrong matches of a first match. Free facets only.
  int coarse_passes = 0;
  int max_rounds = 10;  // simulate/match/fit rounds
  // Robust (Huber) loss on every residual, in the residual's own sigmas (a position's detector
  // sigma, a flux's flux_sigma_decades).
  double huber_scale_sigmas = 2.0;
  // Before the last gate, matches may still be wrong: a Cauchy loss of gate / this, in px,
  // keeps a wrong one from pulling the fit.
  double early_loss_fraction = 4.0;
  // Floor under the detector's centroid sigma: on real photos overlapping traces and the
  // polygon shapes leave ~0.3 px errors that the detector's own sigma does not include.
  double min_sigma_px = 0.3;
  bool fit_distances = true;
  // Once the matches have settled, the distances are fitted from the traces' centroids
  // (inverse/distance_slopes.h) and, if this is > 0, their fluxes as well: a residual per
  // matched trace, log10 of detected over predicted flux, in units of this sigma. Off by
  // default: with fluxes moved to first order by the distances alone, a brilliant's
  // distances came out worse than from the centroids (14-25 um rms against 8-16 um,
  // docs/reconstruction.md).
  double flux_sigma_decades = 0.0;
  // Parameters whose posterior sigma exceeds this fraction of the prior sigma are "not
  // determined by the photos" and held at their prior value in the final pass.
  double determined_ratio = 0.5;
  // When the final residuals fail the chi-square check against the detections' sigmas, the
  // sigmas of the parameters the fit moved are multiplied by sqrt(chi2 / dof).
  bool inflate_sigmas = true;
  int max_solver_iterations = 50;
  double function_tolerance = 1e-10;
  double parameter_tolerance = 1e-10;
  // Called with one line per round (a library never prints).
  std::function<void(const std::string&)> progress;
};

// One fitted scalar, in the units its name says.
struct FittedParameter {
  // e.g. "crown_1.slope_dev_deg", "crown_1.distance_mm", "photo_1.seat_rotation_x_deg"
  std::string name;
  double value = 0.0;  // deviation from CAD / nominal (angles, offsets) or value (distances)
  double sigma = 0.0;  // posterior standard deviation
  double prior_sigma = 0.0;
  bool determined = true;  // sigma < determined_ratio x prior_sigma
};

// A facet's deviation from CAD, in the stone frame.
struct FacetDeviation {
  std::string name;
  double normal_deg = 0.0;  // angle between fitted and CAD normal
  double normal_sigma_deg = 0.0;
  double distance_mm = 0.0;  // fitted - CAD
  double distance_sigma_mm = 0.0;
  // The final round's matched traces whose path meets the facet. Fewer than kFewTraces
  // leave no redundancy: one wrong match moves the facet with nothing to contradict it,
  // while the covariance still gives it a small sigma (a brilliant's upper girdle facets,
  // docs/reconstruction.md).
  int matched_traces = 0;
};

constexpr int kFewTraces = 3;

// A trace of the final round, for the report.
struct TraceResidual {
  int photo = 0;
  Eigen::Vector2d detected_px = Eigen::Vector2d::Zero();
  Eigen::Vector2d predicted_px = Eigen::Vector2d::Zero();
  std::string path;  // facet names joined by ' '
  std::string events;
  // Image angles (deg, from +u toward +v) of the edge protrusions: the detection's, and the
  // prediction's (none predicted yet).
  std::vector<double> protrusions_detected_deg, protrusions_predicted_deg;
};

struct PhotoTraces {
  std::vector<Eigen::Vector2d> predicted_cad_px;     // from the CAD stone at the nominal pose
  std::vector<Eigen::Vector2d> predicted_fitted_px;  // from the fitted stone and pose
  std::vector<Eigen::Vector2d> detected_px;
  int image_width_px = 0, image_height_px = 0;
};

struct ReconstructResult {
  // In the stone frame, CAD facet names; with the cut model its cut parameters are the
  // fitted ones.
  forward::Stone fitted;
  std::vector<forward::StonePose> fitted_pose;  // per photo, rig_from_stone
  // With the cut model first the cut's values ("cut.crown_angle_deg": the fitted value, not
  // a deviation), then, as with free facets, each facet's deviation and the seat poses.
  std::vector<FittedParameter> parameters;
  std::vector<FacetDeviation> deviations;
  std::vector<TraceResidual> residuals;  // matched traces of the final round
  std::vector<PhotoTraces> photos;
  int matched = 0;
  int unmatched_predicted = 0;
  int unmatched_detected = 0;
  double rms_px = 0.0;      // of the matched traces after the fit
  double rms_cad_px = 0.0;  // of the same traces as predicted by the CAD stone
  int rounds = 0;
  int solver_iterations = 0;
  double time_s = 0.0;
  std::vector<std::string> log;  // one line per round, for progress and the report
  // "ok" or "unreliable" (docs/reconstruction.md, "Status"), with the reasons as sentences.
  std::string status = "ok";
  std::vector<std::string> status_reasons;
  ChiSquareCheck chi_square;
  std::vector<GroupConsistency> facet_consistency;  // free facets only; empty: not checked
  std::vector<GroupConsistency> photo_consistency;  // with two photos or more
  bool ok() const { return status == "ok"; }
};

// Throws InputError when the inputs cannot be fitted (no photo, no trace detected). A fit
// that matches nothing returns the CAD at its nominal pose with status "unreliable".
ReconstructResult reconstruct(const forward::Stone& cad,
                              const std::vector<PhotoObservation>& photos,
                              const ReconstructOptions& options);

}  // namespace facetlab::inverse
