#pragma once

// Synthetic inputs of the matcher (inverse/correspondence.h), shared by its tests and
// bench/correspondence_bench.cc: a realistic layout of predicted traces (clusters, four
// decades of flux) with detections displaced coherently (a global shift plus a smooth
// field plus noise), some missing and some spurious; single traces at given pixels; and
// the documented pair cost, written out independently of the implementation.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <random>
#include <vector>

#include "inverse/correspondence.h"
#include "util/math.h"

namespace facetlab::inverse::testing {

// ---- The documented pair cost ----

inline double wrapped_rad(double a) {
  return std::fabs(std::remainder(a, 2 * kPi));
}

inline double mean_nearest_angle_rad(const std::vector<double>& a, const std::vector<double>& b) {
  double sum = 0;
  for (double x : a) {
    double best = kPi;
    for (double y : b) best = std::min(best, wrapped_rad(x - y));
    sum += best;
  }
  for (double y : b) {
    double best = kPi;
    for (double x : a) best = std::min(best, wrapped_rad(x - y));
    sum += best;
  }
  return sum / static_cast<double>(a.size() + b.size());
}

// correspondence.h, step 5: (r / gate)^2 + flux_weight dlog10^2 + protrusion_weight dangle^2.
inline double documented_cost(const PredictedTrace& p, const DetectedTrace& d, double residual_px,
                              double gate_px, double log10_scale, const MatchOptions& o) {
  double cost = (residual_px / gate_px) * (residual_px / gate_px);
  if (p.flux_w > 0 && d.flux > 0) {
    double delta = std::log10(d.flux / p.flux_w) - log10_scale;
    if (d.saturated && delta < 0) delta = 0;
    cost += o.flux_weight * delta * delta;
  }
  if (!p.protrusion_angles_rad.empty() && !d.protrusion_angles_rad.empty()) {
    const double a = mean_nearest_angle_rad(p.protrusion_angles_rad, d.protrusion_angles_rad);
    cost += o.protrusion_weight * a * a;
  }
  return cost;
}

// ---- Single traces ----

inline PredictedTrace predicted_at(double u, double v, double flux_w = 1e-3) {
  PredictedTrace p;
  p.pixel = {u, v};
  p.flux_w = flux_w;
  return p;
}

inline DetectedTrace detected_at(double u, double v, double flux = 1e3) {
  DetectedTrace d;
  d.pixel = {u, v};
  d.flux = flux;
  return d;
}

// ---- A realistic layout: clusters, four decades of flux, coherent displacement ----

struct Layout {
  std::vector<PredictedTrace> predicted;
  std::vector<DetectedTrace> detected;
  std::vector<int> truth;  // per detected: its predicted trace, -1 for spurious
  int surviving = 0;       // predicted traces that have a detection
};

struct LayoutOptions {
  double missing_fraction = 0.3;
  double spurious_fraction = 0.3;
  Eigen::Vector2d global_shift_px{12, -9};  // |.| = 15 px
  double field_amplitude_px = 5;            // each component varies by 2 x 5 px across
  double noise_px = 0.3;
  double flux_noise_decades = 0.1;
  double random_displacement_px = 0;  // per trace, independent, uniform in a disc
};

inline constexpr double kImagePx = 2000;
inline constexpr double kDnPerWatt = 2e6;  // the detected flux unit differs from the predicted

// Smooth field: per-region shifts, each component varying by ~2 * amplitude across.
inline Eigen::Vector2d field_px(const Eigen::Vector2d& pixel, double amplitude_px) {
  const double x = kPi * pixel.x() / kImagePx, y = kPi * pixel.y() / kImagePx;
  return amplitude_px * Eigen::Vector2d(std::cos(x + 0.4 * y), std::sin(y - 0.3 * x));
}

inline Layout make_layout(std::uint32_t seed, const LayoutOptions& lo) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(0, 1);
  std::normal_distribution<double> gauss(0, 1);
  Layout out;
  constexpr double kMinSpacingPx = 10;
  auto far_enough = [&](const Eigen::Vector2d& x) {
    for (const PredictedTrace& p : out.predicted)
      if ((p.pixel - x).norm() < kMinSpacingPx) return false;
    return true;
  };
  auto add = [&](const Eigen::Vector2d& x) {
    PredictedTrace p;
    p.pixel = x;
    p.flux_w = std::pow(10.0, -6 + 4 * unit(rng));  // log-uniform over 4 decades
    out.predicted.push_back(p);
  };
  // 8 clusters of 15 traces within 35 px (spacing 10-20 px), then 180 scattered.
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector2d centre(200 + 1600 * unit(rng), 200 + 1600 * unit(rng));
    for (int placed = 0, tries = 0; placed < 15 && tries < 10000; ++tries) {
      const double r = 35 * std::sqrt(unit(rng)), phi = 2 * kPi * unit(rng);
      const Eigen::Vector2d x = centre + r * Eigen::Vector2d(std::cos(phi), std::sin(phi));
      if (far_enough(x)) add(x), ++placed;
    }
  }
  while (out.predicted.size() < 300) {
    const Eigen::Vector2d x(50 + 1900 * unit(rng), 50 + 1900 * unit(rng));
    if (far_enough(x)) add(x);
  }

  std::vector<int> order(out.predicted.size());
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), rng);
  const int missing = static_cast<int>(std::lround(lo.missing_fraction * 300));
  for (std::size_t k = missing; k < order.size(); ++k) {
    const PredictedTrace& p = out.predicted[order[k]];
    DetectedTrace d;
    d.pixel = p.pixel + lo.global_shift_px + field_px(p.pixel, lo.field_amplitude_px) +
              lo.noise_px * Eigen::Vector2d(gauss(rng), gauss(rng));
    if (lo.random_displacement_px > 0) {
      const double r = lo.random_displacement_px * std::sqrt(unit(rng)), phi = 2 * kPi * unit(rng);
      d.pixel += r * Eigen::Vector2d(std::cos(phi), std::sin(phi));
    }
    d.sigma_px = 0.1;
    d.flux = kDnPerWatt * p.flux_w * std::pow(10.0, lo.flux_noise_decades * gauss(rng));
    if (d.flux > kDnPerWatt * std::pow(10.0, -2.4)) {
      d.saturated = true;  // the brightest ~15 %: clipped, flux underestimated
      d.flux *= 0.4 + 0.6 * unit(rng);
    }
    out.detected.push_back(d);
    out.truth.push_back(order[k]);
  }
  out.surviving = static_cast<int>(out.detected.size());
  const int spurious = static_cast<int>(std::lround(lo.spurious_fraction * 300));
  for (int k = 0; k < spurious; ++k) {
    DetectedTrace d;
    d.pixel = {kImagePx * unit(rng), kImagePx * unit(rng)};
    d.sigma_px = 0.1;
    d.flux = kDnPerWatt * std::pow(10.0, -6 + 4 * unit(rng));
    out.detected.push_back(d);
    out.truth.push_back(-1);
  }
  // Shuffle the detections so that index order says nothing.
  std::vector<int> perm(out.detected.size());
  std::iota(perm.begin(), perm.end(), 0);
  std::shuffle(perm.begin(), perm.end(), rng);
  Layout shuffled = out;
  for (std::size_t k = 0; k < perm.size(); ++k) {
    shuffled.detected[k] = out.detected[perm[k]];
    shuffled.truth[k] = out.truth[perm[k]];
  }
  return shuffled;
}

struct Score {
  int found = 0, wrong = 0, returned = 0;
};

inline Score score(const Layout& layout, const MatchResult& result) {
  Score s;
  for (const TraceMatch& match : result.matches) {
    ++s.returned;
    if (layout.truth[match.detected] == match.predicted)
      ++s.found;
    else
      ++s.wrong;
  }
  return s;
}

}  // namespace facetlab::inverse::testing
