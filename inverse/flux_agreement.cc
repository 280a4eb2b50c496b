#include "inverse/flux_agreement.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "util/math.h"

namespace facetlab::inverse {
double matched_flux_scale(const std::vector<PredictedBeam>& beams, const PhotoObservation& photo,
                          const MatchResult& match) {
  std::vector<double> ratios;
  for (const TraceMatch& m : match.matches) {
    const DetectedTrace& d = photo.detected[m.detected];
    const double predicted_w = beams[m.predicted].flux_w;
    if (d.saturated || !(d.flux > 0) || !(predicted_w > 0)) continue;
    ratios.push_back(std::log10(d.flux / predicted_w));
  }
  if (ratios.empty()) return match.log10_flux_scale;
  return upper_median_in_place(ratios);
}

std::vector<double> rank_flux_scales(const std::vector<std::vector<PredictedBeam>>& predicted,
                                     const std::vector<PhotoObservation>& photos) {
  constexpr std::size_t kTopRanks = 20;
  std::vector<double> scales;
  for (std::size_t p = 0; p < photos.size(); ++p) {
    std::vector<double> predicted_w, detected;
    for (const PredictedBeam& b : predicted[p])
      if (b.flux_w > 0) predicted_w.push_back(b.flux_w);
    for (const DetectedTrace& d : photos[p].detected)
      if (d.flux > 0) detected.push_back(d.flux);
    std::sort(predicted_w.rbegin(), predicted_w.rend());
    std::sort(detected.rbegin(), detected.rend());
    const std::size_t n = std::min({kTopRanks, predicted_w.size(), detected.size()});
    if (n == 0) return {};  // no flux information: let the matcher estimate
    std::vector<double> ratios;
    for (std::size_t k = 0; k < n; ++k) ratios.push_back(std::log10(detected[k] / predicted_w[k]));
    scales.push_back(upper_median_in_place(ratios));
  }
  return scales;
}

double supported_flux_weight(const std::vector<std::vector<PredictedBeam>>& beams,
                             const std::vector<PhotoObservation>& photos,
                             const std::vector<double>& flux_scales, double max_weight,
                             double current_weight) {
  constexpr std::size_t kMinPairs = 10;
  constexpr double kAgreedPx = 1.0, kSigmas = 2.5, kMadToSigma = 1.4826;
  if (flux_scales.size() != photos.size()) return current_weight;
  std::vector<double> log_ratios;
  for (std::size_t p = 0; p < photos.size(); ++p) {
    const std::vector<DetectedTrace>& detected = photos[p].detected;
    auto nearest_detection = [&](const Eigen::Vector2d& pixel) {
      int best = -1;
      double best_px = kAgreedPx;
      for (std::size_t j = 0; j < detected.size(); ++j) {
        const double d = (detected[j].pixel - pixel).norm();
        if (d < best_px) best_px = d, best = static_cast<int>(j);
      }
      return best;
    };
    for (std::size_t i = 0; i < beams[p].size(); ++i) {
      const PredictedBeam& beam = beams[p][i];
      const int j = nearest_detection(beam.pixel);
      if (j < 0) continue;
      const DetectedTrace& d = detected[j];
      bool mutual = true;  // no other beam nearer to this detection
      for (std::size_t k = 0; k < beams[p].size() && mutual; ++k)
        mutual = k == i || (beams[p][k].pixel - d.pixel).norm() >= (beam.pixel - d.pixel).norm();
      if (!mutual || d.saturated || !(d.flux > 0) || !(beam.flux_w > 0)) continue;
      log_ratios.push_back(std::log10(d.flux / beam.flux_w) - flux_scales[p]);
    }
  }
  if (log_ratios.size() < kMinPairs) return current_weight;
  // Each median reorders log_ratios, which changes neither the order statistic nor the
  // element-wise deviations taken from it.
  const double center = upper_median_in_place(log_ratios);
  for (double& r : log_ratios) r = std::abs(r - center);
  const double sigma = kMadToSigma * upper_median_in_place(log_ratios);
  if (!(sigma > 0)) return max_weight;
  return std::min(max_weight, 1.0 / std::pow(kSigmas * sigma, 2));
}

double distance_flux_sigma(const PredictedBeam& beam, double distance_sigma_mm) {
  double variance = 0.0;
  for (const PredictedBeam::DistanceSlope& slope : beam.distance_slopes)
    variance += std::pow(slope.log10_flux_per_mm * distance_sigma_mm, 2);
  return std::sqrt(variance);
}

FluxSigmasByPath flux_sigmas_by_path(const std::vector<std::vector<PredictedBeam>>& beams) {
  FluxSigmasByPath sigmas(beams.size());
  for (std::size_t p = 0; p < beams.size(); ++p)
    for (const PredictedBeam& b : beams[p])
      if (b.log10_flux_sigma > 0) sigmas[p][{b.path, b.events}] = b.log10_flux_sigma;
  return sigmas;
}

void carry_flux_sigmas(const FluxSigmasByPath& sigmas,
                       std::vector<std::vector<PredictedBeam>>* beams) {
  for (std::size_t p = 0; p < beams->size() && p < sigmas.size(); ++p)
    for (PredictedBeam& b : (*beams)[p]) {
      const auto it = sigmas[p].find({b.path, b.events});
      if (it != sigmas[p].end()) b.log10_flux_sigma = it->second;
    }
}

}  // namespace facetlab::inverse
