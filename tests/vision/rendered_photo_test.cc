// Detection on photos from the renderer (render/photo_renderer.h), whose truth is known: a
// chaton (forward::make_cut) lit by the laser of testdata/rigs/lab_plane.json, traced,
// and photographed at half the rig's resolution (1000 x 1000: K and image_size halved, so
// the test stays fast; the traces are the same polygons, half as large). The renderer's
// truth per exit beam is the energy centroid of its deposited light before speckle, noise
// and saturation (RenderedTrace::pixel), which is what the moments measure.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <random>
#include <vector>

#include "forward/cuts.h"
#include "forward/material.h"
#include "forward/tracer.h"
#include "render/photo_renderer.h"
#include "rig/rig_json.h"
#include "vision/detect_photo.h"

namespace facetlab::vision {
namespace {

// K and image_size scaled by `scale`: pixel centres map as (u + 0.5) scale - 0.5, the
// distortion acts on normalised coordinates and stays.
rig::Rig scaled_lab_plane(double scale) {
  rig::Rig rig =
      rig::read_rig_file(std::string(FACETLAB_SOURCE_DIR) + "/testdata/rigs/lab_plane.json");
  rig.camera.width_px = static_cast<int>(std::lround(rig.camera.width_px * scale));
  rig.camera.height_px = static_cast<int>(std::lround(rig.camera.height_px * scale));
  auto& k = rig.camera.k_matrix;
  k(0, 0) *= scale;
  k(1, 1) *= scale;
  k(0, 2) = (k(0, 2) + 0.5) * scale - 0.5;
  k(1, 2) = (k(1, 2) + 0.5) * scale - 0.5;
  return rig;
}

// "Realistic" sensor: the renderer's default (16 bit, full well 20000 e-, read noise 5 e-,
// shot noise, black level 16 DN) with some room light on the screen.
constexpr double kAmbientE = 25.0;

struct Scene {
  rig::Rig rig = scaled_lab_plane(0.5);
  render::RenderOptions options;
  render::SensorSettings sensor;
  forward::TraceResult traced;
  render::RenderedLight light;
};

const Scene& chaton_scene() {
  static const Scene scene = [] {
    Scene s;
    s.options.ambient_e_per_px = kAmbientE;
    const forward::Stone stone =
        forward::make_cut("chaton", {}, *forward::named_material("lead_crystal"));
    s.traced = forward::trace_scene(stone, rig::scene_for_rig(s.rig));
    s.light = render::render_light(s.rig, s.traced, s.options);
    return s;
  }();
  return scene;
}

DetectPhotoResult detect_rendered(const Scene& scene, const render::Photo& photo,
                                  DetectOptions options = {}) {
  std::vector<uchar> png;
  cv::imencode(".png", photo.image, png);
  DetectPhotoRequest request;
  request.photo_bytes.assign(png.begin(), png.end());
  request.photo_name = "rendered.png";
  request.detect = options;
  // The sensor's conversion is known here; a user passes --gain and --black-level.
  request.detect.gain_e_per_dn = 1.0 / render::effective_dn_per_e(scene.sensor);
  request.detect.black_level_dn = scene.sensor.black_level_dn;
  return detect_photo(request, scene.rig);
}

// The traces' mean light in electrons (no ambient, speckle or noise).
cv::Mat trace_electrons(const Scene& scene) {
  return scene.light.flux_w * (scene.sensor.exposure_s * scene.sensor.gain_e_per_j);
}

// Background noise: room light's shot noise and the read noise.
double background_noise_e(const Scene& scene) {
  return std::sqrt(kAmbientE + scene.sensor.read_noise_e * scene.sensor.read_noise_e);
}

struct Truth {
  Eigen::Vector2d pixel;
  double peak_snr = 0;  // peak of the trace's mean light / background noise (no speckle)
  bool saturated = false;
  bool isolated = false;
  bool near_hole = false;
};

// Truth from the noiseless light. Isolated: no other trace's centroid (visible or not)
// within 10 px; the largest traces at this scale are ~9 px long, so traces closer than
// that touch. Near the hole: within 6 px of its rim, where the detector ignores the rim
// (+1 px) and the hole cuts the trace, so its light there is lost to the measurement.
std::vector<Truth> truths_of(const Scene& scene, const std::optional<PixelCircle>& hole) {
  const double noise_e = background_noise_e(scene);
  const cv::Mat electrons = trace_electrons(scene);
  std::vector<Eigen::Vector2d> all;
  for (const auto& t : scene.light.traces) {
    if (t.pixel) all.push_back(*t.pixel);
  }
  std::vector<Truth> out;
  for (const auto& t : scene.light.traces) {
    if (!t.visible || !t.pixel) continue;
    Truth truth;
    truth.pixel = *t.pixel;
    double nearest = 1e300;
    for (const auto& p : all) {
      const double d = (p - truth.pixel).norm();
      if (d > 1e-9) nearest = std::min(nearest, d);
    }
    truth.isolated = nearest > 10.0;
    const int cx =
        std::clamp(static_cast<int>(std::lround(truth.pixel.x())), 0, electrons.cols - 1);
    const int cy =
        std::clamp(static_cast<int>(std::lround(truth.pixel.y())), 0, electrons.rows - 1);
    const cv::Rect box =
        cv::Rect(cx - 4, cy - 4, 9, 9) & cv::Rect(0, 0, electrons.cols, electrons.rows);
    double peak = 0;
    cv::minMaxLoc(electrons(box), nullptr, &peak);
    truth.peak_snr = peak / noise_e;
    // The detector flags codes from 98 % of the top (vision::kSaturationFraction).
    truth.saturated = peak + kAmbientE >= kSaturationFraction * scene.sensor.full_well_e;
    if (hole) {
      truth.near_hole =
          std::hypot(truth.pixel.x() - hole->u, truth.pixel.y() - hole->v) < hole->radius_px + 6;
    }
    out.push_back(truth);
  }
  return out;
}

struct Evaluation {
  int truths = 0, matched = 0;
  int unsaturated_n = 0;          // isolated, not near the hole, peak SNR >= 50
  double unsaturated_rms_px = 0;  // per axis
  int saturated_n = 0;
  double saturated_bias_u = 0, saturated_bias_v = 0, saturated_rms_px = 0;
  int recall_n = 0, recall_found = 0;  // isolated, peak SNR > 10
  int detections = 0, unmatched = 0, false_detections = 0;
  int protrusions = 0;
  std::vector<int> detection_of;  // per truth, -1 when missed
};

// One-to-one matching, nearest pairs first, within 2 px. A detection without a truth is
// false when the traces' noiseless light at its centre is below one background sigma (it
// was made of noise) or when it is a second detection within 2 px of a truth. The others are real
// light the truth lists differently: traces closer than they can be resolved (seen as one, between
// them), or a trace whose centroid lies in the laser hole (not visible) with part of its light
// outside.
Evaluation evaluate(const std::vector<Truth>& truths, const DetectPhotoResult& detected,
                    const cv::Mat& light_e, double noise_e) {
  const auto& traces = detected.detections.traces;
  Evaluation e;
  e.truths = static_cast<int>(truths.size());
  e.detections = static_cast<int>(traces.size());
  struct Pair {
    double d;
    int t, k;
  };
  std::vector<Pair> pairs;
  for (int t = 0; t < e.truths; ++t) {
    for (int k = 0; k < e.detections; ++k) {
      const double d = std::hypot(
          traces[static_cast<std::size_t>(k)].u - truths[static_cast<std::size_t>(t)].pixel.x(),
          traces[static_cast<std::size_t>(k)].v - truths[static_cast<std::size_t>(t)].pixel.y());
      if (d < 2.0) pairs.push_back({d, t, k});
    }
  }
  std::sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) { return a.d < b.d; });
  e.detection_of.assign(truths.size(), -1);
  std::vector<int> truth_of(traces.size(), -1);
  for (const auto& p : pairs) {
    if (e.detection_of[static_cast<std::size_t>(p.t)] >= 0 ||
        truth_of[static_cast<std::size_t>(p.k)] >= 0)
      continue;
    e.detection_of[static_cast<std::size_t>(p.t)] = p.k;
    truth_of[static_cast<std::size_t>(p.k)] = p.t;
  }
  double sum_unsaturated = 0, sum_saturated = 0;
  for (std::size_t t = 0; t < truths.size(); ++t) {
    const Truth& truth = truths[t];
    const int k = e.detection_of[t];
    if (k >= 0) ++e.matched;
    if (!truth.isolated || truth.near_hole) continue;
    if (truth.peak_snr > 10) {
      ++e.recall_n;
      if (k >= 0) ++e.recall_found;
    }
    if (k < 0) continue;
    const double du = traces[static_cast<std::size_t>(k)].u - truth.pixel.x();
    const double dv = traces[static_cast<std::size_t>(k)].v - truth.pixel.y();
    if (truth.saturated) {
      ++e.saturated_n;
      e.saturated_bias_u += du;
      e.saturated_bias_v += dv;
      sum_saturated += du * du + dv * dv;
    } else if (truth.peak_snr >= 50) {
      ++e.unsaturated_n;
      sum_unsaturated += du * du + dv * dv;
    }
  }
  e.unsaturated_rms_px = std::sqrt(sum_unsaturated / std::max(1, 2 * e.unsaturated_n));
  e.saturated_rms_px = std::sqrt(sum_saturated / std::max(1, 2 * e.saturated_n));
  e.saturated_bias_u /= std::max(1, e.saturated_n);
  e.saturated_bias_v /= std::max(1, e.saturated_n);
  for (std::size_t k = 0; k < traces.size(); ++k) {
    if (truth_of[k] >= 0) continue;
    ++e.unmatched;
    const int x = std::clamp(static_cast<int>(std::lround(traces[k].u)), 0, light_e.cols - 1);
    const int y = std::clamp(static_cast<int>(std::lround(traces[k].v)), 0, light_e.rows - 1);
    bool duplicate = false;  // a second detection on a truth matched already
    for (const auto& truth : truths) {
      duplicate = duplicate ||
                  std::hypot(traces[k].u - truth.pixel.x(), traces[k].v - truth.pixel.y()) < 2.0;
    }
    if (duplicate || light_e.at<double>(y, x) < noise_e) ++e.false_detections;
  }
  for (const auto& list : detected.protrusions) e.protrusions += static_cast<int>(list.size());
  return e;
}

void print(const char* what, const Evaluation& e) {
  std::printf(
      "%s: %d / %d traces matched; unsaturated isolated peak SNR >= 50: %d, RMS %.4f px/axis; "
      "saturated isolated: %d, bias (%.4f, %.4f) px, RMS %.4f px/axis; recall (isolated, peak "
      "SNR > 10) %d / %d; unmatched %d, of them false %d / %d; protrusions %d\n",
      what, e.matched, e.truths, e.unsaturated_n, e.unsaturated_rms_px, e.saturated_n,
      e.saturated_bias_u, e.saturated_bias_v, e.saturated_rms_px, e.recall_found, e.recall_n,
      e.unmatched, e.false_detections, e.detections, e.protrusions);
}

struct Outcome {
  std::vector<Truth> truths;
  DetectPhotoResult detected;
  Evaluation evaluation;
};

const Outcome& without_speckle() {
  static const Outcome outcome = [] {
    const Scene& scene = chaton_scene();
    Outcome o;
    const render::Photo photo = render::photograph(scene.light, scene.options, scene.sensor, 5);
    const auto hole = hole_in_pixels(scene.rig);
    o.truths = truths_of(scene, hole);
    o.detected = detect_rendered(scene, photo);
    o.evaluation =
        evaluate(o.truths, o.detected, trace_electrons(scene), background_noise_e(scene));
    print("rendered chaton, no speckle", o.evaluation);
    return o;
  }();
  return outcome;
}

// The detection targets (docs/detection.md), on a photo with shot and read noise and no speckle:
// centroid RMS < 0.05 px for isolated unsaturated traces of peak SNR >= 50, saturation
// bias < 0.1 px, recall >= 99 % above peak SNR 10, false detections <= 1 %. The counts
// guard against a photo that would test nothing (the chaton throws ~490 visible traces,
// dozens of each kind).
TEST(RenderedPhoto, ChatonCentroidsRecallAndFalseDetections) {
  const Evaluation& e = without_speckle().evaluation;
  ASSERT_GE(e.unsaturated_n, 20);
  ASSERT_GE(e.saturated_n, 10);
  ASSERT_GE(e.recall_n, 50);
  EXPECT_LT(e.unsaturated_rms_px, 0.05);
  EXPECT_LT(std::fabs(e.saturated_bias_u), 0.1);
  EXPECT_LT(std::fabs(e.saturated_bias_v), 0.1);
  EXPECT_GE(e.recall_found, 0.99 * e.recall_n);
  EXPECT_LE(e.false_detections, 0.01 * e.detections);
}

// The curve of centroid error against peak SNR on the rendered photo (isolated traces,
// not near the hole; saturated ones in their own row), printed for docs/detection.md.
// Every bin's RMS must stay within 3x the detector's own predicted sigma_px: the
// polygonal shapes add no error the noise model does not explain. Release only: 48 s under
// the sanitizers, where ChatonCentroidsRecallAndFalseDetections runs the same detection.
TEST(RenderedPhotoReleaseOnly, CentroidErrorVersusSnrTable) {
  const Outcome& o = without_speckle();
  const auto& traces = o.detected.detections.traces;
  struct Bin {
    double low, high;
    int n = 0;
    double sum2 = 0, sigma = 0;
  };
  std::vector<Bin> bins = {{10, 20}, {20, 50}, {50, 100}, {100, 300}, {300, 1e300}};
  Bin saturated{0, 0};
  for (std::size_t t = 0; t < o.truths.size(); ++t) {
    const Truth& truth = o.truths[t];
    const int k = o.evaluation.detection_of[t];
    if (!truth.isolated || truth.near_hole || k < 0) continue;
    const Trace& found = traces[static_cast<std::size_t>(k)];
    const double d2 =
        std::pow(found.u - truth.pixel.x(), 2) + std::pow(found.v - truth.pixel.y(), 2);
    Bin* bin = nullptr;
    if (truth.saturated) {
      bin = &saturated;
    } else {
      for (auto& b : bins) {
        if (truth.peak_snr >= b.low && truth.peak_snr < b.high) bin = &b;
      }
    }
    if (!bin) continue;
    ++bin->n;
    bin->sum2 += d2;
    bin->sigma += found.sigma_px;
  }
  bins.push_back(saturated);
  std::printf("| peak SNR | traces | RMS error per axis (px) | predicted sigma_px (mean) |\n");
  for (const auto& b : bins) {
    if (b.n == 0) continue;
    const double rms = std::sqrt(b.sum2 / (2 * b.n));
    const double sigma = b.sigma / b.n;
    if (b.high == 0) {
      std::printf("| saturated | %d | %.4f | %.4f |\n", b.n, rms, sigma);
    } else if (b.high > 1e299) {
      std::printf("| >= %.0f | %d | %.4f | %.4f |\n", b.low, b.n, rms, sigma);
    } else {
      std::printf("| %.0f-%.0f | %d | %.4f | %.4f |\n", b.low, b.high, b.n, rms, sigma);
    }
    if (b.n >= 5 && b.high != 0) {
      EXPECT_LT(rms, 3 * sigma) << b.low;
    }
  }
}

// The chaton's photo has no protrusions (the renderer does not draw edge streaks yet), so
// any reported protrusion is the detector mistaking a trace's own elongated, polygonal or
// blurred shape, or a neighbour, for a streak. Release only: 47 s under the sanitizers,
// where ChatonCentroidsRecallAndFalseDetections runs the same detection.
TEST(RenderedPhotoReleaseOnly, NoProtrusionsOnChaton) {
  const Outcome& o = without_speckle();
  for (std::size_t i = 0; i < o.detected.protrusions.size(); ++i) {
    for (const auto& p : o.detected.protrusions[i]) {
      const Trace& t = o.detected.detections.traces[i];
      ADD_FAILURE() << "protrusion at trace (" << t.u << ", " << t.v << ") angle "
                    << p.angle_rad * 180 / M_PI << " deg, snr " << p.snr;
    }
  }
  EXPECT_EQ(o.evaluation.protrusions, 0);
}

// Energy centroid of one exit beam's light weighted by `factor` (1: the truth itself).
Eigen::Vector2d weighted_centroid(const cv::Mat& light, const cv::Mat& factor) {
  double s = 0, su = 0, sv = 0;
  for (int y = 0; y < light.rows; ++y) {
    for (int x = 0; x < light.cols; ++x) {
      const double w = light.at<double>(y, x) * (factor.empty() ? 1.0 : factor.at<double>(y, x));
      s += w;
      su += w * x;
      sv += w * y;
    }
  }
  return {su / s, sv / s};
}

// Speckle on (grain 1 px here, i.e. 2 px at the rig's full resolution): the energy
// centroid of the speckled light is not the truth (the truth is before speckle), so part
// of the error is the photo's. Measured per isolated unsaturated trace of peak SNR >= 50:
// the centroid of the trace's own light (rendered alone) times the photo's speckle
// pattern (the same seed) against the truth, and the detector against both. No detector
// can know the speckle-free light; it should follow the speckled light, closer than the
// truth. What is left (docs/detection.md: ~0.25 px) is the moment window cutting a lumpy
// trace's grains, which the noise-limited window rule does not foresee. Release only: 45 s
// under the sanitizers; the speckle renderer is sanitized by the photo renderer's tests.
TEST(RenderedPhotoReleaseOnly, SpeckleMovesTheEnergyCentroid) {
  const Scene& scene = chaton_scene();
  Scene speckled = scene;
  speckled.sensor.speckle_grain_px = 1.0;
  const std::uint64_t seed = 9;
  const render::Photo photo = render::photograph(scene.light, scene.options, speckled.sensor, seed);
  // The speckle is the first thing the photo's generator draws (render::mean_electrons).
  std::mt19937_64 rng(seed);
  const cv::Mat speckle =
      render::speckle_pattern(photo.image.size(), speckled.sensor.speckle_grain_px, rng);
  const auto hole = hole_in_pixels(scene.rig);
  const std::vector<Truth> truths = truths_of(scene, hole);
  // Speckle grains make dips inside a trace that the default split (0.7 px smoothing,
  // tuned to separate touching spots) takes for two traces; smoothing over the grain
  // keeps a speckled trace whole (0.7 px: 66 unmatched detections, 1.5 px: 9).
  DetectOptions options;
  options.split_smoothing_sigma_px = 1.5;
  const DetectPhotoResult detected = detect_rendered(speckled, photo, options);
  const Evaluation e =
      evaluate(truths, detected, trace_electrons(scene), background_noise_e(scene));
  print("rendered chaton, speckle grain 1 px", e);
  // Each measured trace's own light, rendered alone (its exit beam only, no room light).
  render::RenderOptions alone_options = scene.options;
  alone_options.ambient_e_per_px = 0;
  std::vector<int> beam_of_truth;
  for (const auto& t : scene.light.traces) {
    if (t.visible && t.pixel) beam_of_truth.push_back(t.exit_beam);
  }
  double photo2 = 0, detector_truth2 = 0, detector_speckled2 = 0, method = 0;
  int n = 0;
  const auto& traces = detected.detections.traces;
  for (std::size_t t = 0; t < truths.size(); ++t) {
    const Truth& truth = truths[t];
    const int k = e.detection_of[t];
    if (!truth.isolated || truth.near_hole || truth.saturated || truth.peak_snr < 50 || k < 0) {
      continue;
    }
    forward::TraceResult one = scene.traced;
    one.exit_beams = {scene.traced.exit_beams[static_cast<std::size_t>(beam_of_truth[t])]};
    const cv::Mat light = render::render_light(scene.rig, one, alone_options).flux_w;
    const Eigen::Vector2d unmoved = weighted_centroid(light, {});
    const Eigen::Vector2d moved = weighted_centroid(light, speckle);
    const Eigen::Vector2d found(traces[static_cast<std::size_t>(k)].u,
                                traces[static_cast<std::size_t>(k)].v);
    method = std::max(method, (unmoved - truth.pixel).norm());
    photo2 += (moved - truth.pixel).squaredNorm();
    detector_truth2 += (found - truth.pixel).squaredNorm();
    detector_speckled2 += (found - moved).squaredNorm();
    ++n;
  }
  ASSERT_GE(n, 10);
  const double photo_rms = std::sqrt(photo2 / (2 * n));
  const double detector_truth_rms = std::sqrt(detector_truth2 / (2 * n));
  const double detector_speckled_rms = std::sqrt(detector_speckled2 / (2 * n));
  std::printf(
      "speckle: %d traces; speckled light's centroid - truth %.4f px/axis RMS; detector - "
      "truth %.4f; detector - speckled centroid %.4f (unspeckled centroid - truth, worst "
      "%.1e)\n",
      n, photo_rms, detector_truth_rms, detector_speckled_rms, method);
  // The trace rendered alone reproduces the truth (the same energy centroid), so the
  // speckled centroid is what the photo holds.
  EXPECT_LT(method, 1e-6);
  // The speckle moves the centroids by more than the noise does (0.03 px without) ...
  EXPECT_GT(photo_rms, 0.05);
  // ... and the detector follows the speckled light more closely than the truth.
  EXPECT_LT(detector_speckled_rms, detector_truth_rms);
}

}  // namespace
}  // namespace facetlab::vision
