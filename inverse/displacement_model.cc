#include "inverse/displacement_model.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <utility>

#include "inverse/vote_support.h"
#include "util/math.h"

namespace facetlab::inverse {
namespace {

constexpr int kSweeps = 4;  // local displacement sweeps (step 3); the window halves each time

// ---- Flux ranks ----

// Quantile in [0, 1] of each value among the positive ones (ties share their mean rank);
// -1 for unknown fluxes.
std::vector<double> flux_quantiles(const std::vector<double>& flux) {
  std::vector<int> order;
  for (std::size_t i = 0; i < flux.size(); ++i)
    if (flux[i] > 0) order.push_back(static_cast<int>(i));
  std::sort(order.begin(), order.end(), [&](int a, int b) { return flux[a] < flux[b]; });
  std::vector<double> q(flux.size(), -1.0);
  const double denominator = order.size() > 1 ? static_cast<double>(order.size() - 1) : 1.0;
  for (std::size_t begin = 0; begin < order.size();) {
    std::size_t end = begin + 1;
    while (end < order.size() && flux[order[end]] == flux[order[begin]]) ++end;
    const double mean_rank = 0.5 * static_cast<double>(begin + end - 1);
    for (std::size_t k = begin; k < end; ++k) q[order[k]] = mean_rank / denominator;
    begin = end;
  }
  return q;
}

// Weight of a candidate pair in the global vote from its flux-rank agreement; one-sided
// for saturated detections, like the cost.
double rank_weight(double q_predicted, double q_detected, bool saturated, double rank_sigma) {
  if (q_predicted < 0 || q_detected < 0) return 1;
  double delta = q_detected - q_predicted;
  if (saturated) delta = std::max(delta, 0.0);
  const double z = delta / rank_sigma;
  return std::exp(-0.5 * z * z);
}

// ---- Candidate pairs under a displacement model ----

struct Candidate {
  int detected;
  Eigen::Vector2d displacement_px;  // detected - predicted
  double weight;
};

// Per predicted trace, the detections within window_px of pixel + displacement, in index
// order.
std::vector<std::vector<Candidate>> gather_candidates(
    const std::vector<PredictedTrace>& predicted, const Detections& detections,
    const std::vector<Eigen::Vector2d>& displacement_px, double window_px) {
  std::vector<std::vector<Candidate>> out(predicted.size());
  std::vector<int> near;
  for (std::size_t i = 0; i < predicted.size(); ++i) {
    detections.grid.within(predicted[i].pixel + displacement_px[i], window_px, &near);
    for (int j : near) out[i].push_back({j, detections.traces[j].pixel - predicted[i].pixel, 1.0});
  }
  return out;
}

void normalise_weights(std::vector<Candidate>& candidates) {
  double sum = 0;
  for (const Candidate& c : candidates) sum += c.weight;
  if (sum <= 0) {
    candidates.clear();
    return;
  }
  for (Candidate& c : candidates) c.weight /= sum;
}

// ---- Step 1: global shift ----

Eigen::Vector2d estimate_global_shift(const std::vector<PredictedTrace>& predicted,
                                      const Detections& detections, const MatchOptions& o) {
  const std::vector<DetectedTrace>& detected = detections.traces;
  std::vector<double> flux_p, flux_d;
  for (const PredictedTrace& p : predicted) flux_p.push_back(p.flux_w);
  for (const DetectedTrace& d : detected) flux_d.push_back(d.flux);
  const std::vector<double> q_p = flux_quantiles(flux_p), q_d = flux_quantiles(flux_d);

  const std::vector<Eigen::Vector2d> zero(predicted.size(), Eigen::Vector2d::Zero());
  std::vector<std::vector<Candidate>> candidates =
      gather_candidates(predicted, detections, zero, o.max_displacement_px);
  for (std::size_t i = 0; i < predicted.size(); ++i) {
    if (o.flux_weight > 0)
      for (Candidate& c : candidates[i])
        c.weight =
            rank_weight(q_p[i], q_d[c.detected], detected[c.detected].saturated, o.rank_sigma);
    normalise_weights(candidates[i]);
  }

  // Kernel density of the votes (disc kernel) on a 1 px grid over the search square.
  // The disc is wide enough to hold a smooth field's spread of true displacements.
  const double radius_px = std::max(o.consensus_tolerance_px, o.local_search_px / 3);
  const int half = static_cast<int>(std::ceil(o.max_displacement_px));
  const int side = 2 * half + 1;
  std::vector<double> density(static_cast<std::size_t>(side) * side, 0.0);
  const int reach = static_cast<int>(std::ceil(radius_px));
  bool any_vote = false;
  for (const auto& list : candidates) {
    for (const Candidate& c : list) {
      any_vote = true;
      const int cu = static_cast<int>(std::lround(c.displacement_px.x()));
      const int cv = static_cast<int>(std::lround(c.displacement_px.y()));
      for (int v = std::max(-half, cv - reach); v <= std::min(half, cv + reach); ++v)
        for (int u = std::max(-half, cu - reach); u <= std::min(half, cu + reach); ++u)
          if ((Eigen::Vector2d(u, v) - c.displacement_px).squaredNorm() <= radius_px * radius_px)
            density[static_cast<std::size_t>(v + half) * side + (u + half)] += c.weight;
    }
  }
  if (!any_vote) return Eigen::Vector2d::Zero();
  const std::size_t peak =
      static_cast<std::size_t>(std::max_element(density.begin(), density.end()) - density.begin());
  const Eigen::Vector2d peak_px(static_cast<double>(peak % side) - half,
                                static_cast<double>(peak / side) - half);

  // Refine by mean shift with a shrinking disc: the weighted mean of the votes around
  // the current estimate. The wide disc found the peak; the narrower ones drop the wrong
  // votes it still held at its rim.
  Eigen::Vector2d shift_px = peak_px;
  for (double r = radius_px; r >= std::min(radius_px, o.consensus_tolerance_px) - 1e-12; r /= 2) {
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    double weight = 0;
    for (const auto& list : candidates)
      for (const Candidate& c : list)
        if ((c.displacement_px - shift_px).squaredNorm() <= r * r)
          sum += c.weight * c.displacement_px, weight += c.weight;
    if (weight <= 0) break;
    shift_px = sum / weight;
  }
  return shift_px;
}

// ---- Step 3: local displacement ----

// Indices of the k nearest other predicted traces of each.
std::vector<std::vector<int>> nearest_neighbours(const std::vector<PredictedTrace>& predicted,
                                                 int k) {
  const int n = static_cast<int>(predicted.size());
  const int count = std::min(k, n - 1);
  std::vector<std::vector<int>> out(n);
  if (count <= 0) return out;
  std::vector<std::pair<double, int>> by_distance;
  for (int i = 0; i < n; ++i) {
    by_distance.clear();
    for (int j = 0; j < n; ++j)
      if (j != i)
        by_distance.push_back({(predicted[j].pixel - predicted[i].pixel).squaredNorm(), j});
    std::partial_sort(by_distance.begin(), by_distance.begin() + count, by_distance.end());
    for (int m = 0; m < count; ++m) out[i].push_back(by_distance[m].second);
  }
  return out;
}

// The mode of weighted displacement votes: the vote with the largest weighted support
// within tolerance_px, then the weighted mean of its supporters. (A local affine fit of the
// supporters, to follow the field's gradient, did worse on noisy data in the tests' layouts:
// its gradient amplifies the noise more than it removes the extrapolation error.) False
// when no vote has a support of at least min_support.
bool consensus_displacement(const std::vector<const Candidate*>& votes, double tolerance_px,
                            double min_support, const Eigen::Vector2d& current_px,
                            Eigen::Vector2d* out_px) {
  const double tolerance2 = tolerance_px * tolerance_px;
  std::vector<Eigen::Vector2d> vote_px;
  std::vector<double> vote_weight;
  for (const Candidate* v : votes) {
    vote_px.push_back(v->displacement_px);
    vote_weight.push_back(v->weight);
  }
  const std::vector<double> supports = vote_support(vote_px, vote_weight, tolerance_px);
  double best_support = -1, best_offset2 = 0;
  const Candidate* best = nullptr;
  for (std::size_t k = 0; k < votes.size(); ++k) {
    const Candidate* a = votes[k];
    const double support = supports[k];
    // Ties go to the vote nearer the current estimate, so the result is deterministic.
    const double offset2 = (a->displacement_px - current_px).squaredNorm();
    if (support > best_support + 1e-12 ||
        (support > best_support - 1e-12 && offset2 < best_offset2)) {
      best_support = support, best_offset2 = offset2, best = a;
    }
  }
  if (best == nullptr || best_support < min_support) return false;
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  double weight = 0;
  for (const Candidate* b : votes)
    if ((best->displacement_px - b->displacement_px).squaredNorm() <= tolerance2)
      sum += b->weight * b->displacement_px, weight += b->weight;
  *out_px = sum / weight;
  return true;
}

// One Jacobi sweep: every predicted trace's displacement becomes the consensus of its own
// and its neighbours' candidates within window_px of their current estimates.
std::vector<Eigen::Vector2d> local_displacement_sweep(
    const std::vector<PredictedTrace>& predicted, const Detections& detections,
    const std::vector<std::vector<int>>& neighbours,
    const std::vector<Eigen::Vector2d>& displacement_px, double window_px, double tolerance_px,
    const CostModel& model) {
  const std::vector<DetectedTrace>& detected = detections.traces;
  std::vector<std::vector<Candidate>> candidates =
      gather_candidates(predicted, detections, displacement_px, window_px);
  for (std::size_t i = 0; i < predicted.size(); ++i) {
    // Flux agreement weights the candidates: a mismatch of 1 decade (at the default
    // weight) leaves a third of the vote.
    for (Candidate& c : candidates[i])
      c.weight = std::exp(-4 * flux_cost(predicted[i], detected[c.detected], model));
    normalise_weights(candidates[i]);
  }
  std::vector<Eigen::Vector2d> out = displacement_px;
  std::vector<const Candidate*> votes;
  for (std::size_t i = 0; i < predicted.size(); ++i) {
    votes.clear();
    int members = 0;
    auto add = [&](std::size_t k) {
      if (!candidates[k].empty()) ++members;
      for (const Candidate& c : candidates[k]) votes.push_back(&c);
    };
    add(i);
    for (int k : neighbours[i]) add(static_cast<std::size_t>(k));
    // Two agreeing traces in a larger neighbourhood; a lone trace may follow its own.
    const double min_support = std::min(1.5, 0.75 * members);
    consensus_displacement(votes, tolerance_px, min_support, displacement_px[i], &out[i]);
  }
  return out;
}

// ---- Step 4: residual scale ----

// Per-axis residual scale from the mutual-best pairs. The 90th percentile of the radii,
// not the median: model errors are heavy-tailed (a trace at the edge of its neighbourhood
// extrapolates the field), and the gate must hold the tail. For a 2D Gaussian of per-axis
// sigma, P(radius > r) = exp(-r^2 / (2 sigma^2)), so the 90th percentile is
// sigma sqrt(2 ln 10); up to 10 % wrong pairs leave it bounded.
std::optional<double> residual_sigma_px(const std::vector<PredictedTrace>& predicted,
                                        const std::vector<DetectedTrace>& detected,
                                        const std::vector<TracePair>& pairs,
                                        const std::vector<Eigen::Vector2d>& displacement_px) {
  constexpr std::size_t kMinPairs = 5;  // fewer say nothing about a spread
  if (pairs.size() < kMinPairs) return std::nullopt;
  std::vector<double> radii;
  for (const TracePair& pair : pairs)
    radii.push_back((detected[pair.detected].pixel - predicted[pair.predicted].pixel -
                     displacement_px[pair.predicted])
                        .norm());
  const std::size_t k = (radii.size() * 9) / 10;
  std::nth_element(radii.begin(), radii.begin() + k, radii.end());
  return radii[k] / std::sqrt(2 * std::log(10.0));
}

}  // namespace

std::vector<Eigen::Vector2d> pixels_of(const std::vector<DetectedTrace>& detected) {
  std::vector<Eigen::Vector2d> pixels;
  for (const DetectedTrace& d : detected) pixels.push_back(d.pixel);
  return pixels;
}

double estimate_log10_flux_scale(const std::vector<PredictedTrace>& predicted,
                                 const std::vector<DetectedTrace>& detected,
                                 const std::vector<TracePair>& pairs) {
  std::vector<double> ratios;
  for (const TracePair& pair : pairs) {
    const PredictedTrace& p = predicted[pair.predicted];
    const DetectedTrace& d = detected[pair.detected];
    if (p.flux_w > 0 && d.flux > 0 && !d.saturated)
      ratios.push_back(std::log10(d.flux) - std::log10(p.flux_w));
  }
  if (!ratios.empty()) return median(ratios);
  std::vector<double> log_p, log_d;
  for (const PredictedTrace& p : predicted)
    if (p.flux_w > 0) log_p.push_back(std::log10(p.flux_w));
  for (const DetectedTrace& d : detected)
    if (d.flux > 0 && !d.saturated) log_d.push_back(std::log10(d.flux));
  if (log_p.empty() || log_d.empty()) return 0;
  return median(log_d) - median(log_p);
}

std::vector<TracePair> mutual_best_pairs(const std::vector<PredictedTrace>& predicted,
                                         const Detections& detections,
                                         const std::vector<Eigen::Vector2d>& displacement_px,
                                         double window_px, const CostModel& model) {
  const std::vector<DetectedTrace>& detected = detections.traces;
  const std::vector<std::vector<Candidate>> candidates =
      gather_candidates(predicted, detections, displacement_px, window_px);
  constexpr double kNone = std::numeric_limits<double>::infinity();
  std::vector<int> best_of_predicted(predicted.size(), -1);
  std::vector<int> best_of_detected(detected.size(), -1);
  std::vector<double> best_cost_of_detected(detected.size(), kNone);
  for (std::size_t i = 0; i < predicted.size(); ++i) {
    double best = kNone;
    for (const Candidate& c : candidates[i]) {
      const double residual = (c.displacement_px - displacement_px[i]).norm();
      const double cost = pair_cost(predicted[i], detected[c.detected], residual, model);
      if (cost < best) best = cost, best_of_predicted[i] = c.detected;
      if (cost < best_cost_of_detected[c.detected]) {
        best_cost_of_detected[c.detected] = cost;
        best_of_detected[c.detected] = static_cast<int>(i);
      }
    }
  }
  std::vector<TracePair> pairs;
  for (std::size_t i = 0; i < predicted.size(); ++i) {
    const int j = best_of_predicted[i];
    if (j >= 0 && best_of_detected[j] == static_cast<int>(i)) pairs.push_back({int(i), j});
  }
  return pairs;
}

void fit_displacement_model(const std::vector<PredictedTrace>& predicted,
                            const Detections& detections, const MatchOptions& options,
                            bool estimate_scale, CostModel* model, MatchResult* result) {
  const int n = static_cast<int>(predicted.size());
  const std::vector<DetectedTrace>& detected = detections.traces;
  result->global_shift_px = estimate_global_shift(predicted, detections, options);
  result->displacement_px.assign(n, result->global_shift_px);
  const std::vector<std::vector<int>> neighbours =
      nearest_neighbours(predicted, options.neighbours);

  // The flux scale first from the global shift, then sweeps (step 3) whose window
  // shrinks and whose agreement tolerance follows the residual scale they reach (step 4).
  double window_px = options.local_search_px;
  double tolerance_px = options.consensus_tolerance_px;
  model->gate_px = window_px;
  if (estimate_scale)
    model->log10_flux_scale = estimate_log10_flux_scale(
        predicted, detected,
        mutual_best_pairs(predicted, detections, result->displacement_px, window_px, *model));
  std::vector<TracePair> pairs;
  std::optional<double> sigma;
  // Without neighbours a trace would follow its own best candidate: no model at all.
  const int sweeps = options.neighbours > 0 ? kSweeps : 0;
  for (int sweep = 0; sweep < sweeps; ++sweep) {
    result->displacement_px =
        local_displacement_sweep(predicted, detections, neighbours, result->displacement_px,
                                 window_px, tolerance_px, *model);
    pairs = mutual_best_pairs(predicted, detections, result->displacement_px, window_px, *model);
    if (estimate_scale)
      model->log10_flux_scale = estimate_log10_flux_scale(predicted, detected, pairs);
    sigma = residual_sigma_px(predicted, detected, pairs, result->displacement_px);
    const double sigma_px = std::max(sigma.value_or(0), options.min_residual_sigma_px);
    // Two displacements of per-axis spread sigma differ by less than 2.5 sigma in ~80 %
    // of cases; a window of 5 sigma holds nearly every true candidate.
    tolerance_px = std::max(options.consensus_tolerance_px, 2.5 * sigma_px);
    window_px = std::max(window_px / 2, 5 * sigma_px);
    model->gate_px = window_px;
  }
  model->gate_px = options.gate_px;
  if (sigma) result->residual_sigma_px = std::max(*sigma, options.min_residual_sigma_px);
  if (result->residual_sigma_px > options.max_model_sigma_px) {
    // The local model does not explain the data: displacements are not coherent between
    // neighbours, and following them only adds noise. Keep the global shift alone.
    result->local_model_rejected = true;
    result->displacement_px.assign(n, result->global_shift_px);
  } else if (sigma) {
    model->gate_px =
        std::min(options.gate_px, options.residual_gate_sigmas * result->residual_sigma_px);
  }
}

}  // namespace facetlab::inverse
