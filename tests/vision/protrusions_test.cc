#include "vision/protrusions.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "tests/vision/synthetic_photo.h"

namespace facetlab::vision {
namespace {

using testing::Camera;
using testing::Spot;
using testing::Streak;

double angle_difference_deg(double a_rad, double b_rad) {
  double d = std::remainder(a_rad - b_rad, 2 * M_PI);
  return std::fabs(d) * 180 / M_PI;
}

struct StreakScene {
  std::vector<Spot> spots;
  std::vector<Streak> streaks;
};

DetectionResult detect_scene(const Camera& c, const StreakScene& scene, std::uint32_t seed) {
  const cv::Mat stored =
      testing::expose(c, testing::expected_electrons(c, scene.spots, scene.streaks), seed);
  DetectOptions options;
  options.gain_e_per_dn = c.gain_e_per_dn;
  return detect_traces(linearise(stored, {}, "synthetic"), options);
}

const Trace* nearest(const DetectionResult& result, double u, double v, std::size_t* index) {
  const Trace* best = nullptr;
  double best_d = 1e300;
  for (std::size_t i = 0; i < result.traces.size(); ++i) {
    const double d = std::hypot(result.traces[i].u - u, result.traces[i].v - v);
    if (d < best_d) {
      best_d = d;
      best = &result.traces[i];
      *index = i;
    }
  }
  return best_d < 1 ? best : nullptr;
}

// Saturated spots (as in thesis Fig. 8.1) with one to three faint streaks each (peak 8 x the
// background noise on their axis, falling off over 12 px, sigma 1.2 px across), with other
// spots 25-30 px away: every streak found within 3 degrees, no extra ones.
TEST(Protrusions, DirectionsWithinThreeDegrees) {
  Camera c;
  c.width = c.height = 512;
  const double noise = testing::background_noise_e(c);
  const double bright = 3 * 65535 / testing::peak_e({0, 0, 1.0, 1.8});
  const double medium = 200 * noise / testing::peak_e({0, 0, 1.0, 1.5});
  StreakScene scene;
  struct Case {
    double u, v;
    std::vector<double> angles_deg;
  };
  const std::vector<Case> cases = {{100.3, 100.7, {30}},
                                   {300.6, 110.2, {-75, 160}},
                                   {120.4, 320.5, {5, 95, -140}},
                                   {350.2, 360.8, {-170, -45}}};
  for (const auto& k : cases) {
    scene.spots.push_back({k.u, k.v, bright, 1.8});
    for (double a : k.angles_deg)
      scene.streaks.push_back({k.u, k.v, a * M_PI / 180, 8 * noise, 12, 1.2});
  }
  // Neighbours that must not read as streaks, off the streaks' paths.
  scene.spots.push_back({100.3 - 26, 100.7 + 8, medium, 1.5});
  scene.spots.push_back({300.6 + 20, 110.2 + 18, medium, 1.5});
  scene.spots.push_back({120.4 - 12, 320.5 - 26, medium, 1.5});
  scene.spots.push_back({350.2 + 27, 360.8 + 5, medium, 1.5});
  const auto result = detect_scene(c, scene, 31);
  const auto protrusions = find_protrusions(result, cv::Mat::zeros(c.height, c.width, CV_8U), {});
  double worst = 0;
  for (const auto& k : cases) {
    std::size_t index = 0;
    const Trace* t = nearest(result, k.u, k.v, &index);
    ASSERT_NE(t, nullptr);
    const auto& found = protrusions[index];
    for (const auto& p : found) {
      std::printf("  trace at (%.1f, %.1f): %.2f deg, snr %.1f, strength %.2e\n", k.u, k.v,
                  p.angle_rad * 180 / M_PI, p.snr, p.strength);
    }
    EXPECT_EQ(found.size(), k.angles_deg.size()) << k.u;
    for (double a : k.angles_deg) {
      double best = 1e9;
      for (const auto& p : found)
        best = std::min(best, angle_difference_deg(p.angle_rad, a * M_PI / 180));
      worst = std::max(worst, best);
      EXPECT_LT(best, 3.0) << k.u << " " << a;
    }
  }
  std::printf("protrusions: worst direction error %.3f deg\n", worst);
  // The neighbours have no streaks.
  for (const auto& s : scene.spots) {
    if (s.flux_e != medium) continue;
    std::size_t index = 0;
    ASSERT_NE(nearest(result, s.u, s.v, &index), nullptr);
    EXPECT_TRUE(protrusions[index].empty()) << s.u;
  }
}

// Strength: the streak's flux in the annulus over the trace's flux grows with the streak;
// a spot with no streak has none.
TEST(Protrusions, StrengthScalesWithStreak) {
  Camera c;
  c.width = c.height = 160;
  const double noise = testing::background_noise_e(c);
  const double flux = 300 * noise / testing::peak_e({0, 0, 1.0, 1.5});
  double previous = 0;
  for (double peak : {0.0, 10.0, 20.0}) {
    StreakScene scene;
    scene.spots.push_back({80.4, 79.6, flux, 1.5});
    if (peak > 0) scene.streaks.push_back({80.4, 79.6, 1.0, peak * noise, 12, 1.2});
    const auto result = detect_scene(c, scene, 40);
    ASSERT_EQ(result.traces.size(), 1u);
    const auto protrusions = find_protrusions(result, cv::Mat::zeros(c.height, c.width, CV_8U), {});
    if (peak == 0) {
      EXPECT_TRUE(protrusions[0].empty());
      continue;
    }
    ASSERT_EQ(protrusions[0].size(), 1u);
    EXPECT_LT(angle_difference_deg(protrusions[0][0].angle_rad, 1.0), 3.0);
    EXPECT_GT(protrusions[0][0].strength, previous * 1.5);
    previous = protrusions[0][0].strength;
  }
}

}  // namespace
}  // namespace facetlab::vision
