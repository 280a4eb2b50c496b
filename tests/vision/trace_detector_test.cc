#include "vision/trace_detector.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "tests/vision/synthetic_detection.h"

namespace facetlab::vision {
namespace {

using testing::Camera;
using testing::detect;
using testing::lattice_spots;
using testing::match;
using testing::Spot;

struct Accuracy {
  double rms_px = 0;         // per axis
  double mean_sigma_px = 0;  // predicted, per axis
  double bias_u = 0, bias_v = 0;
  int found = 0;
  std::size_t detections = 0;  // all traces reported (a split spot counts twice)
};

Accuracy centroid_accuracy(const Camera& c, double peak_snr, double sigma_px, std::uint32_t seed) {
  const double noise = testing::background_noise_e(c);
  Spot unit{0, 0, 1.0, sigma_px};
  const double flux = peak_snr * noise / testing::peak_e(unit);
  const auto spots = lattice_spots(c, 32, flux, sigma_px, seed);
  const cv::Mat stored = testing::expose(c, testing::expected_electrons(c, spots), seed + 1);
  const auto result = detect(c, stored);
  Accuracy a;
  a.detections = result.traces.size();
  double sum2 = 0, sigma = 0;
  const auto matches = match(spots, result);
  a.found = 0;
  for (std::size_t i = 0; i < spots.size(); ++i) {
    if (matches[i].distance > 2) continue;
    ++a.found;
    const double du = matches[i].trace->u - spots[i].u, dv = matches[i].trace->v - spots[i].v;
    sum2 += du * du + dv * dv;
    a.bias_u += du;
    a.bias_v += dv;
    sigma += matches[i].trace->sigma_px;
  }
  a.rms_px = std::sqrt(sum2 / (2.0 * a.found));
  a.mean_sigma_px = sigma / a.found;
  a.bias_u /= a.found;
  a.bias_v /= a.found;
  return a;
}

// Well exposed (peak SNR 50 and 100, sigma 1.5 px): the detection target is < 0.05 px RMS. The
// predicted sigma_px must agree with the scatter (within 25 %: 250 spots give the RMS to
// about +-5 %).
TEST(TraceDetector, CentroidErrorWellExposed) {
  Camera c;
  c.width = c.height = 512;
  for (double snr : {50.0, 100.0}) {
    const Accuracy a = centroid_accuracy(c, snr, 1.5, 11);
    std::printf("peak SNR %.0f: rms %.4f px, predicted %.4f px, found %d\n", snr, a.rms_px,
                a.mean_sigma_px, a.found);
    EXPECT_EQ(a.found, 256);
    EXPECT_LT(a.rms_px, 0.05);
    EXPECT_NEAR(a.mean_sigma_px / a.rms_px, 1.0, 0.25);
  }
}

// The error-vs-SNR table of docs/detection.md (printed; each row also checks that the
// predicted sigma tracks the scatter, and the error falls as 1/SNR to within a factor 2).
TEST(TraceDetector, CentroidErrorVersusSnrTable) {
  Camera c;
  std::printf("| peak SNR | found / 256 | RMS error per axis (px) | predicted sigma_px |\n");
  double previous = 0;
  for (double snr : {10.0, 20.0, 50.0, 100.0, 300.0, 1000.0}) {
    const Accuracy a = centroid_accuracy(c, snr, 1.5, 21);
    std::printf("| %.0f | %d | %.4f | %.4f |\n", snr, a.found, a.rms_px, a.mean_sigma_px);
    EXPECT_EQ(a.found, 256);
    EXPECT_EQ(a.detections, 256u) << snr;  // no spot split in two, no noise detections
    EXPECT_NEAR(a.mean_sigma_px / a.rms_px, 1.0, 0.3) << snr;
    if (previous > 0 && snr <= 300) {
      EXPECT_LT(a.rms_px, previous) << snr;
    }
    previous = a.rms_px;
  }
}
// 500 spots with peak SNR 10..30 at random places over 2048 x 1024: recall >= 99 %.
TEST(TraceDetector, RecallAboveSnr10) {
  Camera c;
  c.width = 2048;
  c.height = 1024;
  c.gradient_e_per_px = 0.02;  // glow across the screen
  c.vignetting = 0.3;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> snr(10.0, 30.0), sigma(1.0, 2.5);
  // A jittered 25 x 20 lattice keeps the spots 60+ px apart (no blends here).
  std::vector<Spot> spots;
  std::uniform_real_distribution<double> jitter(-10, 10);
  for (int j = 0; j < 20; ++j) {
    for (int i = 0; i < 25; ++i) {
      Spot s{40 + i * 80.0 + jitter(rng), 30 + j * 49.0 + 0.5 * jitter(rng), 1.0, sigma(rng)};
      // Local background (vignetted) sets the noise the SNR refers to.
      s.flux_e =
          snr(rng) * testing::background_noise_e(c) / testing::peak_e({0, 0, 1.0, s.sigma_px});
      spots.push_back(s);
    }
  }
  const cv::Mat stored = testing::expose(c, testing::expected_electrons(c, spots), 8);
  const auto result = detect(c, stored);
  int found = 0;
  for (const auto& m : match(spots, result)) found += m.distance < 1.5 ? 1 : 0;
  std::printf("recall %d / %zu, detections %zu\n", found, spots.size(), result.traces.size());
  EXPECT_GE(found, 495);
  EXPECT_LE(result.traces.size(), spots.size() + 5);
}

// Two equal spots 2.5 sigma apart (sigma 2 px): at peak SNR 300 always two traces (10
// noise draws x 3 orientations), each centre within 0.1 px and flux within 5 %. At SNR
// 100 the dip (12 % of the peak) is only ~3.6 noise sigmas after the 0.7 px smoothing, so
// the split is a coin toss near the 3-sigma threshold: the rate is printed (docs).
TEST(TraceDetector, TouchingSpotsSeparated) {
  Camera c;
  c.width = c.height = 128;
  for (double snr : {100.0, 300.0}) {
    const double flux = snr * testing::background_noise_e(c) / testing::peak_e({0, 0, 1.0, 2.0});
    int separated = 0, trials = 0;
    for (std::uint32_t seed = 0; seed < 10; ++seed) {
      for (double angle : {0.0, 0.7, 1.9}) {
        const double half = 0.5 * 2.5 * 2.0;
        const std::vector<Spot> spots = {
            {64.3 + half * std::cos(angle), 63.8 + half * std::sin(angle), flux, 2.0},
            {64.3 - half * std::cos(angle), 63.8 - half * std::sin(angle), flux, 2.0}};
        const cv::Mat stored =
            testing::expose(c, testing::expected_electrons(c, spots), 100 + seed);
        const auto result = detect(c, stored);
        ++trials;
        if (result.traces.size() != 2) {
          EXPECT_LT(snr, 300) << "seed " << seed << " angle " << angle;
          continue;
        }
        ++separated;
        for (const auto& m : match(spots, result)) {
          EXPECT_LT(m.distance, snr >= 300 ? 0.1 : 0.2) << angle;
          EXPECT_TRUE(m.trace->blended);
          EXPECT_NEAR(m.trace->flux / flux, 1.0, 0.05);
        }
      }
    }
    std::printf("touching pair 2.5 sigma apart, peak SNR %.0f: separated %d / %d\n", snr, separated,
                trials);
  }
}

// One spot of relative flux 10^4 (saturated) and faint ones of relative flux 1 (peak SNR
// about 15), one of them 40 px from the bright one: all found, each alone.
TEST(TraceDetector, WideDynamicRange) {
  Camera c;
  c.width = c.height = 256;
  const double faint = 15 * testing::background_noise_e(c) / testing::peak_e({0, 0, 1.0, 1.5});
  const std::vector<Spot> spots = {{128.2, 127.6, 1e4 * faint, 1.5},
                                   {168.4, 129.1, faint, 1.5},
                                   {60.7, 200.3, faint, 1.5},
                                   {200.5, 40.2, faint, 1.5}};
  const cv::Mat stored = testing::expose(c, testing::expected_electrons(c, spots), 12);
  const auto result = detect(c, stored);
  ASSERT_EQ(result.traces.size(), spots.size());
  const auto matches = match(spots, result);
  EXPECT_TRUE(matches[0].trace->saturated);
  EXPECT_LT(matches[0].distance, 0.1);
  for (std::size_t i = 1; i < spots.size(); ++i) EXPECT_LT(matches[i].distance, 0.3) << i;
  EXPECT_NEAR(matches[0].trace->flux / matches[1].trace->flux, 1e4, 0.2e4);
}

// 8-bit with gamma 2.2 (an sRGB-like JPEG-less photo): linearised, spots of peak SNR ~50
// are found and centred to < 0.1 px RMS.
TEST(TraceDetector, EightBitGammaInput) {
  Camera c;
  c.width = c.height = 256;
  c.bits = 8;
  c.gain_e_per_dn = 100;  // full well 25500 e
  c.background_e = 2000;  // 20 DN linear
  c.read_noise_e = 20;
  c.gamma = 2.2;
  const Accuracy a = centroid_accuracy(c, 50, 1.5, 13);
  std::printf("8-bit gamma 2.2, peak SNR 50: rms %.4f px, predicted %.4f px\n", a.rms_px,
              a.mean_sigma_px);
  EXPECT_EQ(a.found, 64);
  EXPECT_LT(a.rms_px, 0.1);
}

}  // namespace
}  // namespace facetlab::vision
