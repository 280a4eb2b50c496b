// Detection on the photos lab cameras make besides the soft 16-bit kind: 8-bit photos whose
// noise is below one code step, and any 12-Mpx photo at all (pure noise, noise clipped at
// black, all saturated, thousands of traces), which must be handled in bounded work.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "tests/vision/synthetic_detection.h"
#include "tests/vision/synthetic_photo.h"
#include "vision/background.h"
#include "vision/trace_detector.h"

namespace facetlab::vision {
namespace {

// Gaussian noise of sigma_dn about level_dn(x, y), rounded and clipped to the depth.
template <typename Level>
cv::Mat noisy_photo(int width, int height, int bits, double sigma_dn, Level level_dn,
                    std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, sigma_dn);
  const double top = bits == 8 ? 255.0 : 65535.0;
  cv::Mat out(height, width, bits == 8 ? CV_8U : CV_16U);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const double code = std::clamp(std::round(level_dn(x, y) + normal(rng)), 0.0, top);
      if (bits == 8) {
        out.at<uchar>(y, x) = static_cast<uchar>(code);
      } else {
        out.at<ushort>(y, x) = static_cast<ushort>(code);
      }
    }
  }
  return out;
}

DetectionResult detect_stored(const cv::Mat& stored, DetectOptions options = {}) {
  options.gain_e_per_dn = 1.0;
  return detect_traces(linearise(stored, {}, "photo"), options);
}

TEST(Quantisation, StepVarianceIsATwelfthOfTheStepSquared) {
  // Linear 8-bit: every step is 1 DN, variance 1/12. Gamma 2.2: linear = 255 (c/255)^2.2,
  // so the step at code 100 is 255 ((101/255)^2.2 - (100/255)^2.2).
  const LinearImage linear = linearise(cv::Mat(4, 4, CV_8U, cv::Scalar(7)), {}, "a");
  EXPECT_NEAR(quantisation_variance(linear, 16.3), 1.0 / 12.0, 1e-12);
  Linearisation gamma;
  gamma.gamma = 2.2;
  const LinearImage encoded = linearise(cv::Mat(4, 4, CV_8U, cv::Scalar(7)), gamma, "b");
  const double step = 255 * (std::pow(101 / 255.0, 2.2) - std::pow(100 / 255.0, 2.2));
  const double at_100 = 255 * std::pow(100 / 255.0, 2.2);
  EXPECT_NEAR(quantisation_variance(encoded, at_100 + 0.01), step * step / 12.0, 1e-4);
}

TEST(Quantisation, EightBitScreenBelowOneCodeGivesNoTraces) {
  // A dim screen in an 8-bit photo: level 16.2-16.8 DN across the image (a glow gradient),
  // noise 0.09 DN (the shipped demo photo's: 55 e- of noise at 0.012 DN/e-). Most pixels
  // read 16 or 17 in patches that follow the level; the measured scatter (~0.3 DN) is
  // less than what rounding alone can put on a pixel. With the rounding's 1/12 DN^2 in the
  // noise, pure noise gives at most ~1 detection per Mpx (docs/detection.md), here <= 2.
  const cv::Mat stored = noisy_photo(
      2000, 1000, 8, 0.09,
      [](int x, int y) { return 16.2 + 0.6 * x / 2000.0 + 0.1 * std::sin(y / 150.0); }, 11);
  const DetectionResult result = detect_stored(stored);
  EXPECT_TRUE(result.refusal.empty());
  EXPECT_LE(result.traces.size(), 2u);
  EXPECT_GE(result.background.median_noise, std::sqrt(1.0 / 12.0));
}

TEST(Quantisation, TheSecondBackgroundPassKeepsTheRoundingNoise) {
  // A flat 16.3 DN screen with 0.09 DN of noise reads 16 on ~99 % of the pixels and 17 on
  // the rest (P(noise > 0.2 DN) = P(z > 2.2)): the measured, sigma-clipped scatter is near 0,
  // so without the rounding's 1/12 DN^2 each 17 would be a trace of huge SNR. The second
  // background pass (refine_background) replaces the first's noise and must keep it too;
  // the bound on the count is the first pass's (EightBitScreenBelowOneCodeGivesNoTraces).
  const cv::Mat stored = noisy_photo(
      1000, 1000, 8, 0.09, [](int, int) { return 16.3; }, 12);
  DetectOptions options;
  options.refine_background = true;
  const DetectionResult result = detect_stored(stored, options);
  EXPECT_TRUE(result.refusal.empty());
  EXPECT_GE(result.background.median_noise, std::sqrt(1.0 / 12.0));
  EXPECT_LE(result.traces.size(), 2u);
}

TEST(Quantisation, EightBitFaintSpotsStillFound) {
  // A like screen (16.4 DN at 1000 e-/DN: photon noise 0.13 DN) with 64 spots of peak
  // 12 DN (sigma 1.5 px): every one is found, within 0.5 px.
  testing::Camera c;
  c.width = 512;
  c.height = 512;
  c.bits = 8;
  c.gain_e_per_dn = 1000;
  c.background_e = 16400;
  c.read_noise_e = 10;
  const double flux = 12000.0 / testing::peak_e({0, 0, 1.0, 1.5});
  const auto spots = testing::lattice_spots(c, 64, flux, 1.5, 3);
  const cv::Mat stored = testing::expose(c, testing::expected_electrons(c, spots), 5);
  const DetectionResult result = testing::detect(c, stored);
  const auto matches = testing::match(spots, result);
  int found = 0;
  for (const auto& m : matches) found += m.distance < 0.5 ? 1 : 0;
  EXPECT_EQ(found, static_cast<int>(spots.size()));
  EXPECT_LE(result.traces.size(), spots.size() + 1);
}

TEST(BoundedWork, NoiseClippedAtBlackIsRefusedOrBounded) {
  // Black level 0 and read noise 500 DN: half the pixels read 0 (this once ran for minutes
  // at 24 GB). The photo is refused with a reason, or its traces are few and small.
  const cv::Mat stored = noisy_photo(
      1000, 800, 16, 500, [](int, int) { return 0.0; }, 3);
  const DetectionResult result = detect_stored(stored);
  std::printf("clipped noise: %zu traces, refusal \"%s\"\n", result.traces.size(),
              result.refusal.c_str());
  if (result.refusal.empty()) {
    EXPECT_LE(result.traces.size(), 8u);
  } else {
    EXPECT_TRUE(result.traces.empty());
  }
}

// 12 Mpx (4000 x 3000), as the lab camera; Release only for the time it takes to draw.
constexpr int kWidth = 4000, kHeight = 3000;

TEST(BoundedWorkReleaseOnly, TwelveMegapixelPureNoiseGivesAlmostNothing) {
  const cv::Mat stored = noisy_photo(
      kWidth, kHeight, 16, 12.0, [](int, int) { return 1000.0; }, 1);
  const DetectionResult result = detect_stored(stored);
  EXPECT_TRUE(result.refusal.empty());
  EXPECT_LE(result.traces.size(), 12u);  // ~1 per Mpx at most
}

TEST(BoundedWorkReleaseOnly, TwelveMegapixelClippedNoiseIsRefusedOrBounded) {
  const cv::Mat stored = noisy_photo(
      kWidth, kHeight, 16, 500, [](int, int) { return 0.0; }, 2);
  const DetectionResult result = detect_stored(stored);
  if (result.refusal.empty()) {
    EXPECT_LE(result.traces.size(), 120u);
  } else {
    EXPECT_TRUE(result.traces.empty());
  }
}

TEST(BoundedWorkReleaseOnly, TwelveMegapixelAllSaturatedIsRefused) {
  const cv::Mat stored(kHeight, kWidth, CV_16U, cv::Scalar(65535));
  const DetectionResult result = detect_stored(stored);
  EXPECT_NE(result.refusal.find("over-exposed"), std::string::npos) << result.refusal;
  EXPECT_TRUE(result.traces.empty());
}

TEST(BoundedWorkReleaseOnly, TwelveMegapixelThousandsOfTraces) {
  // 4800 spots on a 50-px lattice, peaks 2x the full range (all saturated): each is found
  // once.
  testing::Camera c;
  c.width = kWidth;
  c.height = kHeight;
  const double flux = 2 * 65535 / testing::peak_e({0, 0, 1.0, 1.5});
  const auto spots = testing::lattice_spots(c, 50, flux, 1.5, 9);
  const cv::Mat stored = testing::expose(c, testing::expected_electrons(c, spots), 4);
  const DetectionResult result = testing::detect(c, stored);
  EXPECT_TRUE(result.refusal.empty());
  const auto matches = testing::match(spots, result);
  int found = 0;
  for (const auto& m : matches) found += m.distance < 0.5 ? 1 : 0;
  EXPECT_EQ(found, static_cast<int>(spots.size()));
  EXPECT_EQ(result.traces.size(), spots.size());
}

}  // namespace
}  // namespace facetlab::vision
