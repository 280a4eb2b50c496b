#pragma once

// Detection of the synthetic photos of synthetic_photo.h and its matching to their truth,
// shared by the vision tests that run the whole detector.

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "tests/vision/synthetic_photo.h"
#include "vision/trace_detector.h"

namespace facetlab::vision::testing {

struct Match {
  const Trace* trace = nullptr;
  double distance = 1e300;
};

// Nearest detection to each truth spot (brute force).
inline std::vector<Match> match(const std::vector<Spot>& spots, const DetectionResult& result) {
  std::vector<Match> out(spots.size());
  for (std::size_t i = 0; i < spots.size(); ++i) {
    for (const auto& t : result.traces) {
      const double d = std::hypot(t.u - spots[i].u, t.v - spots[i].v);
      if (d < out[i].distance) out[i] = {&t, d};
    }
  }
  return out;
}

// Spots on a regular lattice with random sub-pixel offsets, `spacing` px apart.
inline std::vector<Spot> lattice_spots(const Camera& c, int spacing, double flux_e, double sigma_px,
                                       std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> offset(-0.5, 0.5);
  std::vector<Spot> spots;
  for (int y = spacing / 2; y + spacing / 2 <= c.height; y += spacing) {
    for (int x = spacing / 2; x + spacing / 2 <= c.width; x += spacing) {
      spots.push_back({x + offset(rng), y + offset(rng), flux_e, sigma_px});
    }
  }
  return spots;
}

// The detector on a stored photo of camera c (its gamma and, unless options say, gain).
inline DetectionResult detect(const Camera& c, const cv::Mat& stored, DetectOptions options = {}) {
  Linearisation linearisation;
  linearisation.gamma = c.gamma;
  if (options.gain_e_per_dn == 0) options.gain_e_per_dn = c.gain_e_per_dn;
  return detect_traces(linearise(stored, linearisation, "synthetic"), options);
}

}  // namespace facetlab::vision::testing
