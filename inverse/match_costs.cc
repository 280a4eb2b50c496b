#include "inverse/match_costs.h"

#include <algorithm>
#include <cmath>

#include "util/math.h"

namespace facetlab::inverse {
namespace {

// The angle (rad, in [0, pi]) from a to the nearest of `others`, modulo 2 pi.
double nearest_angle_rad(double a, const std::vector<double>& others) {
  double best = kPi;
  for (double b : others) best = std::min(best, std::fabs(std::remainder(a - b, 2 * kPi)));
  return best;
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

}  // namespace facetlab::inverse
