#include "inverse/correspondence.h"

// dlib is used header-only. Its link-time ODR check references a symbol that only the
// compiled libdlib defines (and unoptimised builds keep the reference), so skip that
// header; the assert configuration it guards is uniform here, as nothing links libdlib.
#define DLIB_TEST_FOR_ODR_VIOLATIONS_H_
#include <dlib/assert.h>
#include <dlib/config.h>
#include <dlib/optimization/max_cost_assignment.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "inverse/pixel_grid.h"
#include "inverse/vote_support.h"
#include "util/error.h"
#include "util/math.h"
#include "util/union_find.h"

namespace facetlab::inverse {
namespace {

constexpr const char* kWhere = "match_traces";
constexpr int kSweeps = 4;  // local displacement sweeps (step 3); the window halves each time
// The detections' grid (inverse/pixel_grid.h): windows run from ~3 px (the final gate) to
// max_displacement_px (50 px), visiting ~4 to ~80 cells.
constexpr double kDetectionCellPx = 8.0;

// ---- Input checks ----

void require(bool ok, const std::string& place, const std::string& problem) {
  if (!ok) throw InputError(located(kWhere, place, problem));
}

void check_angles(const std::vector<double>& angles_rad, const std::string& place) {
  for (double a : angles_rad) require(std::isfinite(a), place, "protrusion angle is not finite");
}

void check_inputs(const std::vector<PredictedTrace>& predicted,
                  const std::vector<DetectedTrace>& detected, const MatchOptions& o) {
  for (std::size_t i = 0; i < predicted.size(); ++i) {
    const std::string place = "predicted trace " + std::to_string(i);
    require(predicted[i].pixel.allFinite(), place, "pixel is not finite");
    require(std::isfinite(predicted[i].flux_w), place, "flux_w is not finite");
    require(std::isfinite(predicted[i].log10_flux_sigma) && predicted[i].log10_flux_sigma >= 0,
            place, "log10_flux_sigma must be finite and >= 0");
    check_angles(predicted[i].protrusion_angles_rad, place);
  }
  for (std::size_t j = 0; j < detected.size(); ++j) {
    const std::string place = "detected trace " + std::to_string(j);
    require(detected[j].pixel.allFinite(), place, "pixel is not finite");
    require(std::isfinite(detected[j].flux), place, "flux is not finite");
    require(std::isfinite(detected[j].sigma_px) && detected[j].sigma_px >= 0, place,
            "sigma_px must be finite and >= 0");
    check_angles(detected[j].protrusion_angles_rad, place);
  }
  auto positive = [](double x) { return std::isfinite(x) && x > 0; };
  auto non_negative = [](double x) { return std::isfinite(x) && x >= 0; };
  require(positive(o.gate_px), "options", "gate_px must be finite and > 0");
  require(non_negative(o.flux_weight), "options", "flux_weight must be finite and >= 0");
  require(non_negative(o.protrusion_weight), "options",
          "protrusion_weight must be finite and >= 0");
  require(o.neighbours >= 0, "options", "neighbours must be >= 0");
  require(positive(o.max_displacement_px) && o.max_displacement_px <= 1e4, "options",
          "max_displacement_px must be in (0, 1e4]");
  require(positive(o.local_search_px), "options", "local_search_px must be finite and > 0");
  require(positive(o.consensus_tolerance_px), "options",
          "consensus_tolerance_px must be finite and > 0");
  require(positive(o.residual_gate_sigmas), "options",
          "residual_gate_sigmas must be finite and > 0");
  require(positive(o.min_residual_sigma_px), "options",
          "min_residual_sigma_px must be finite and > 0");
  require(positive(o.rank_sigma), "options", "rank_sigma must be finite and > 0");
  require(positive(o.max_model_sigma_px), "options", "max_model_sigma_px must be finite and > 0");
  require(!o.log10_flux_scale || std::isfinite(*o.log10_flux_scale), "options",
          "log10_flux_scale is not finite");
}

// ---- Pair costs ----

// Everything the cost of one pair needs besides the two traces.
struct CostModel {
  double gate_px = 1;
  double log10_flux_scale = 0;
  double flux_weight = 0;
  double protrusion_weight = 0;
};

double nearest_angle_rad(double a, const std::vector<double>& others) {
  double best = kPi;
  for (double b : others) best = std::min(best, std::fabs(std::remainder(a - b, 2 * kPi)));
  return best;
}

// Mean distance of each angle to the nearest on the other side, both ways; 0 unless both
// sides have protrusions.
double protrusion_disagreement_rad(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.empty() || b.empty()) return 0;
  double sum = 0;
  for (double x : a) sum += nearest_angle_rad(x, b);
  for (double y : b) sum += nearest_angle_rad(y, a);
  return sum / static_cast<double>(a.size() + b.size());
}

double flux_cost(const PredictedTrace& p, const DetectedTrace& d, const CostModel& m) {
  return pair_flux_cost(m.flux_weight, p.flux_w, p.log10_flux_sigma, d, m.log10_flux_scale);
}

double pair_cost(const PredictedTrace& p, const DetectedTrace& d, double residual_px,
                 const CostModel& m) {
  const double r = residual_px / m.gate_px;
  double cost = r * r + flux_cost(p, d, m);
  if (m.protrusion_weight > 0) {
    const double a = protrusion_disagreement_rad(p.protrusion_angles_rad, d.protrusion_angles_rad);
    cost += m.protrusion_weight * a * a;
  }
  return cost;
}

// ---- Flux ranks and scale ----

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

struct Pair {
  int predicted;
  int detected;
};

// Median log10 ratio over pairs with both fluxes known, unsaturated; without any, the
// difference of the median log fluxes.
double estimate_log10_flux_scale(const std::vector<PredictedTrace>& predicted,
                                 const std::vector<DetectedTrace>& detected,
                                 const std::vector<Pair>& pairs) {
  std::vector<double> ratios;
  for (const Pair& pair : pairs) {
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

// ---- Candidate pairs under a displacement model ----

struct Candidate {
  int detected;
  Eigen::Vector2d displacement_px;  // detected - predicted
  double weight;
};

// The detected traces and the grid of their pixels.
struct Detections {
  const std::vector<DetectedTrace>& traces;
  PixelGrid grid;
};

std::vector<Eigen::Vector2d> pixels_of(const std::vector<DetectedTrace>& detected) {
  std::vector<Eigen::Vector2d> pixels;
  for (const DetectedTrace& d : detected) pixels.push_back(d.pixel);
  return pixels;
}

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

// Mutual-best pairs: each one's lowest-cost candidate is the other.
std::vector<Pair> mutual_best_pairs(const std::vector<PredictedTrace>& predicted,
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
  std::vector<Pair> pairs;
  for (std::size_t i = 0; i < predicted.size(); ++i) {
    const int j = best_of_predicted[i];
    if (j >= 0 && best_of_detected[j] == static_cast<int>(i)) pairs.push_back({int(i), j});
  }
  return pairs;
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

// ---- Step 5: gated optimal assignment ----

struct Edge {
  int predicted;
  int detected;
  double cost;  // < 1 (gate cost units)
};

// Optimal partial assignment of one connected component. Rows: its predicted traces,
// then one dummy per detected trace; columns: its detected traces, then one dummy per
// predicted trace. A trace to its own dummy costs 1/2, dummy to dummy 0, anything else not
// an edge is forbidden. dlib maximises integer benefits, so benefit = ceiling - cost with
// cost in units of 1/resolution of the gate cost and forbidden = 0; ceiling exceeds the
// cost of leaving everything unmatched, so a forbidden entry is never worth it.
void assign_component(const std::vector<Edge>& edges, const std::vector<int>& rows_predicted,
                      const std::vector<int>& cols_detected, std::vector<TraceMatch>* matches) {
  const long n = static_cast<long>(rows_predicted.size());
  const long m = static_cast<long>(cols_detected.size());
  const long size = n + m;
  // Entries stay <= ceiling ~ size * resolution / 2 and the total of an assignment
  // <= size * ceiling <= 1e9, far from overflow in dlib's label arithmetic.
  long resolution = std::min(1L << 20, 2000000000L / (size * (size + 2)));
  resolution = std::max(2L, resolution - resolution % 2);  // even: the dummy cost is exact
  const long ceiling = size * resolution / 2 + resolution;
  dlib::matrix<long> benefit(size, size);
  benefit = 0;
  for (long k = 0; k < n; ++k) benefit(k, m + k) = ceiling - resolution / 2;
  for (long k = 0; k < m; ++k) benefit(n + k, k) = ceiling - resolution / 2;
  for (long r = n; r < size; ++r)
    for (long c = m; c < size; ++c) benefit(r, c) = ceiling;
  for (const Edge& e : edges) {
    const long cost = std::lround(e.cost * static_cast<double>(resolution));
    benefit(e.predicted, e.detected) = ceiling - cost;
  }
  const std::vector<long> column_of_row = dlib::max_cost_assignment(benefit);
  for (const Edge& e : edges)
    if (column_of_row[e.predicted] == e.detected)
      matches->push_back({rows_predicted[e.predicted], cols_detected[e.detected], 0, e.cost});
}

// Splits the edges into connected components and assigns each optimally.
std::vector<TraceMatch> assign_all(const std::vector<Edge>& edges, int n_predicted,
                                   int n_detected) {
  // Nodes: the predicted traces, then the detected ones.
  UnionFind sets(n_predicted + n_detected);
  for (const Edge& e : edges) {
    const int detected_root = sets.find(n_predicted + e.detected);
    sets.attach(sets.find(e.predicted), detected_root);
  }
  // Local indices within each component, in order of appearance.
  const std::size_t nodes = static_cast<std::size_t>(sets.size());
  std::vector<int> component_of_root(nodes, -1), local(nodes, -1);
  struct Component {
    std::vector<int> predicted, detected;
    std::vector<Edge> edges;
  };
  std::vector<Component> components;
  auto local_index = [&](int node) {
    const int root = sets.find(node);
    if (component_of_root[root] < 0) {
      component_of_root[root] = static_cast<int>(components.size());
      components.emplace_back();
    }
    Component& c = components[component_of_root[root]];
    if (local[node] < 0) {
      std::vector<int>& side = node < n_predicted ? c.predicted : c.detected;
      local[node] = static_cast<int>(side.size());
      side.push_back(node < n_predicted ? node : node - n_predicted);
    }
    return std::make_pair(component_of_root[root], local[node]);
  };
  for (const Edge& e : edges) {
    const auto [component, row] = local_index(e.predicted);
    const int col = local_index(n_predicted + e.detected).second;
    components[component].edges.push_back({row, col, e.cost});
  }
  std::vector<TraceMatch> matches;
  for (const Component& c : components)
    assign_component(c.edges, c.predicted, c.detected, &matches);
  return matches;
}

// Per-axis residual scale from the mutual-best pairs. The 90th percentile of the radii,
// not the median: model errors are heavy-tailed (a trace at the edge of its neighbourhood
// extrapolates the field), and the gate must hold the tail. For a 2D Gaussian of per-axis
// sigma, P(radius > r) = exp(-r^2 / (2 sigma^2)), so the 90th percentile is
// sigma sqrt(2 ln 10); up to 10 % wrong pairs leave it bounded.
std::optional<double> residual_sigma_px(const std::vector<PredictedTrace>& predicted,
                                        const std::vector<DetectedTrace>& detected,
                                        const std::vector<Pair>& pairs,
                                        const std::vector<Eigen::Vector2d>& displacement_px) {
  constexpr std::size_t kMinPairs = 5;  // fewer say nothing about a spread
  if (pairs.size() < kMinPairs) return std::nullopt;
  std::vector<double> radii;
  for (const Pair& pair : pairs)
    radii.push_back((detected[pair.detected].pixel - predicted[pair.predicted].pixel -
                     displacement_px[pair.predicted])
                        .norm());
  const std::size_t k = (radii.size() * 9) / 10;
  std::nth_element(radii.begin(), radii.begin() + k, radii.end());
  return radii[k] / std::sqrt(2 * std::log(10.0));
}

}  // namespace

double flux_disagreement_decades(double predicted_flux_w, const DetectedTrace& d,
                                 double log10_flux_scale) {
  if (predicted_flux_w <= 0 || d.flux <= 0) return 0;
  const double delta = std::log10(d.flux) - std::log10(predicted_flux_w) - log10_flux_scale;
  return d.saturated ? std::max(delta, 0.0) : delta;
}

double pair_flux_cost(double flux_weight, double predicted_flux_w, double log10_flux_sigma,
                      const DetectedTrace& d, double log10_flux_scale) {
  if (!(flux_weight > 0) || predicted_flux_w <= 0 || d.flux <= 0) return 0;
  const double dlog10 = flux_disagreement_decades(predicted_flux_w, d, log10_flux_scale);
  // s^2 / sigma^2, with sigma^2 = 1 / (6.25 flux_weight).
  const double widening = 1 + 6.25 * flux_weight * log10_flux_sigma * log10_flux_sigma;
  return flux_weight / widening * dlog10 * dlog10 + std::log(widening) / 6.25;
}

MatchResult match_traces(const std::vector<PredictedTrace>& predicted,
                         const std::vector<DetectedTrace>& detected, const MatchOptions& options) {
  check_inputs(predicted, detected, options);
  const int n = static_cast<int>(predicted.size());
  const int m = static_cast<int>(detected.size());
  MatchResult result;
  result.displacement_px.assign(n, Eigen::Vector2d::Zero());
  const Detections detections{detected, PixelGrid(pixels_of(detected), kDetectionCellPx)};

  CostModel model;
  model.flux_weight = options.flux_weight;
  model.protrusion_weight = options.protrusion_weight;
  model.gate_px = options.gate_px;
  const bool estimate_scale = !options.log10_flux_scale.has_value();
  model.log10_flux_scale = options.log10_flux_scale.value_or(0);

  if (n > 0 && m > 0 && options.use_displacement_model) {
    result.global_shift_px = estimate_global_shift(predicted, detections, options);
    result.displacement_px.assign(n, result.global_shift_px);
    const std::vector<std::vector<int>> neighbours =
        nearest_neighbours(predicted, options.neighbours);

    // The flux scale first from the global shift, then sweeps (step 3) whose window
    // shrinks and whose agreement tolerance follows the residual scale they reach (step 4).
    double window_px = options.local_search_px;
    double tolerance_px = options.consensus_tolerance_px;
    model.gate_px = window_px;
    if (estimate_scale)
      model.log10_flux_scale = estimate_log10_flux_scale(
          predicted, detected,
          mutual_best_pairs(predicted, detections, result.displacement_px, window_px, model));
    std::vector<Pair> pairs;
    std::optional<double> sigma;
    // Without neighbours a trace would follow its own best candidate: no model at all.
    const int sweeps = options.neighbours > 0 ? kSweeps : 0;
    for (int sweep = 0; sweep < sweeps; ++sweep) {
      result.displacement_px =
          local_displacement_sweep(predicted, detections, neighbours, result.displacement_px,
                                   window_px, tolerance_px, model);
      pairs = mutual_best_pairs(predicted, detections, result.displacement_px, window_px, model);
      if (estimate_scale)
        model.log10_flux_scale = estimate_log10_flux_scale(predicted, detected, pairs);
      sigma = residual_sigma_px(predicted, detected, pairs, result.displacement_px);
      const double sigma_px = std::max(sigma.value_or(0), options.min_residual_sigma_px);
      // Two displacements of per-axis spread sigma differ by less than 2.5 sigma in ~80 %
      // of cases; a window of 5 sigma holds nearly every true candidate.
      tolerance_px = std::max(options.consensus_tolerance_px, 2.5 * sigma_px);
      window_px = std::max(window_px / 2, 5 * sigma_px);
      model.gate_px = window_px;
    }
    model.gate_px = options.gate_px;
    if (sigma) result.residual_sigma_px = std::max(*sigma, options.min_residual_sigma_px);
    if (result.residual_sigma_px > options.max_model_sigma_px) {
      // The local model does not explain the data: displacements are not coherent between
      // neighbours, and following them only adds noise. Keep the global shift alone.
      result.local_model_rejected = true;
      result.displacement_px.assign(n, result.global_shift_px);
    } else if (sigma) {
      model.gate_px =
          std::min(options.gate_px, options.residual_gate_sigmas * result.residual_sigma_px);
    }
  } else if (n > 0 && m > 0 && estimate_scale) {
    // No displacement model: the flux scale from the mutual-best pairs within the gate.
    model.log10_flux_scale = estimate_log10_flux_scale(
        predicted, detected,
        mutual_best_pairs(predicted, detections, result.displacement_px, options.gate_px, model));
  }
  result.log10_flux_scale = model.log10_flux_scale;
  result.effective_gate_px = model.gate_px;

  // Step 5: every pair within the gate that beats leaving both unmatched is an edge.
  std::vector<Edge> edges;
  std::vector<int> near;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d expected = predicted[i].pixel + result.displacement_px[i];
    detections.grid.within(expected, model.gate_px, &near);
    for (int j : near) {
      const double residual2 = (detected[j].pixel - expected).squaredNorm();
      const double cost = pair_cost(predicted[i], detected[j], std::sqrt(residual2), model);
      if (cost < 1) edges.push_back({i, j, cost});
    }
  }
  result.matches = assign_all(edges, n, m);
  std::sort(result.matches.begin(), result.matches.end(),
            [](const TraceMatch& a, const TraceMatch& b) { return a.predicted < b.predicted; });

  std::vector<bool> predicted_used(n, false), detected_used(m, false);
  for (TraceMatch& match : result.matches) {
    match.distance_px = (detected[match.detected].pixel - predicted[match.predicted].pixel -
                         result.displacement_px[match.predicted])
                            .norm();
    predicted_used[match.predicted] = detected_used[match.detected] = true;
  }
  for (int i = 0; i < n; ++i)
    if (!predicted_used[i]) result.unmatched_predicted.push_back(i);
  for (int j = 0; j < m; ++j)
    if (!detected_used[j]) result.unmatched_detected.push_back(j);
  return result;
}

}  // namespace facetlab::inverse
