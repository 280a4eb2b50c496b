#include "vision/detect_photo.h"

#include <gtest/gtest.h>

#include <cstdio>

#include <opencv2/imgcodecs.hpp>

#include "tests/vision/synthetic_photo.h"
#include "util/error.h"
#include "vision/overlay.h"

namespace facetlab::vision {
namespace {

// Camera 150 mm below a plane screen at z = 100 (rig frame), looking along +z with no
// distortion: pixel (u, v) sees the screen point (150 (u - cx) / f, 150 (v - cy) / f, 100)
// (rig x = camera x, rig y = camera y). The hole (5 mm) is 800 x 5 / 150 = 26.7 px round.
rig::Rig test_rig(int width, int height) {
  rig::Rig rig;
  rig.camera.width_px = width;
  rig.camera.height_px = height;
  rig.camera.k_matrix << 800, 0, 0.5 * (width - 1), 0, 800, 0.5 * (height - 1), 0, 0, 1;
  rig.camera.rig_from_camera_translation_mm = Eigen::Vector3d(0, 0, -50);
  rig.screen.kind = forward::Screen::Kind::kPlane;
  rig.screen.point_in_rig = Eigen::Vector3d(0, 0, 100);
  rig.screen.normal_in_rig = Eigen::Vector3d(0, 0, 1);
  rig.screen.hole_radius_mm = 5;
  return rig;
}

std::string png_bytes(const cv::Mat& image) {
  std::vector<uchar> bytes;
  cv::imencode(".png", image, bytes);
  return std::string(bytes.begin(), bytes.end());
}

DetectPhotoRequest request_for(const cv::Mat& image) {
  DetectPhotoRequest request;
  request.photo_bytes = png_bytes(image);
  request.photo_name = "photo.png";
  request.detect.gain_e_per_dn = 1;
  return request;
}

std::string message_of(const DetectPhotoRequest& request, const rig::Rig& rig) {
  try {
    detect_photo(request, rig);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(DetectPhoto, JsonCarriesContractKeysAndRigMaps) {
  testing::Camera c;
  c.width = 320;
  c.height = 240;
  const rig::Rig rig = test_rig(c.width, c.height);
  const double cx = 159.5, cy = 119.5;
  // One spot in the hole (must be ignored), two outside.
  const std::vector<testing::Spot> spots = {
      {cx + 5, cy - 3, 50000, 1.5}, {cx + 80.3, cy + 40.6, 50000, 1.5}, {30.2, 200.7, 20000, 1.5}};
  const cv::Mat stored = testing::expose(c, testing::expected_electrons(c, spots), 3);
  const DetectPhotoResult result = detect_photo(request_for(stored), rig);
  const auto& traces = result.json.at("traces");
  ASSERT_EQ(traces.size(), 2u);
  EXPECT_EQ(result.json.at("format"), kDetectionsFormat);
  for (const auto& t : traces) {
    for (const char* key : {"pixel", "sigma_px", "flux", "saturated", "screen", "direction",
                            "protrusions", "id", "area_px", "moments", "peak_snr"}) {
      EXPECT_TRUE(t.contains(key)) << key;
    }
    const double u = t.at("pixel")[0], v = t.at("pixel")[1];
    const double x = 150 * (u - cx) / 800, y = 150 * (v - cy) / 800;
    EXPECT_NEAR(t.at("screen")[0].get<double>(), x, 1e-9);
    EXPECT_NEAR(t.at("screen")[1].get<double>(), y, 1e-9);
    EXPECT_NEAR(t.at("screen")[2].get<double>(), 100, 1e-9);
    const Eigen::Vector3d d = Eigen::Vector3d(x, y, 100).normalized();
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(t.at("direction")[i].get<double>(), d[i], 1e-12);
  }
  // The hole: 26.7 px + 1 around the principal point.
  const auto hole = hole_in_pixels(rig);
  ASSERT_TRUE(hole.has_value());
  EXPECT_NEAR(hole->radius_px, 800.0 * 5 / 150 + 1, 1e-6);
  EXPECT_NEAR(hole->u, cx, 1e-9);
  // The overlay encodes to a PNG of the photo's width, with the legend in a band below it.
  const std::string png = overlay_png(result.detections, result.protrusions);
  const cv::Mat overlay =
      cv::imdecode(std::vector<uchar>(png.begin(), png.end()), cv::IMREAD_COLOR);
  EXPECT_EQ(overlay.cols, stored.cols);
  EXPECT_GT(overlay.rows, stored.rows);
}

TEST(DetectPhoto, MaskedRegionIgnored) {
  testing::Camera c;
  c.width = 320;
  c.height = 240;
  const rig::Rig rig = test_rig(c.width, c.height);
  const std::vector<testing::Spot> spots = {{60.3, 60.6, 50000, 1.5}, {260.2, 180.7, 50000, 1.5}};
  const cv::Mat stored = testing::expose(c, testing::expected_electrons(c, spots), 4);
  DetectPhotoRequest request = request_for(stored);
  // Black (0) is ignored, any other value used: the top-left 120 x 120 px are masked.
  cv::Mat mask(c.height, c.width, CV_8U, cv::Scalar(255));
  mask(cv::Rect(0, 0, 120, 120)).setTo(0);
  request.mask_bytes = png_bytes(mask);
  request.mask_name = "mask.png";
  const DetectPhotoResult result = detect_photo(request, rig);
  // The bright spot under the mask is gone; the other is found (pure-noise detections,
  // about 1 per Mpx at SNR 5, may appear elsewhere, but none under the mask).
  bool found_other = false;
  for (const auto& t : result.detections.traces) {
    EXPECT_FALSE(t.u < 120.5 && t.v < 120.5) << t.u << " " << t.v;
    found_other = found_other || std::hypot(t.u - 260.2, t.v - 180.7) < 0.1;
  }
  EXPECT_TRUE(found_other);

  // The overlay outlines the mask (magenta, BGR 255 80 255) along its edges
  // (x = 119, y = 100) and draws the hole's circle (orange, BGR 0 200 255; test_rig's hole: 26.7 px
  // + 1 px round the image centre); the tone-mapped photo itself is grey (B = G = R).
  const cv::Mat overlay = draw_overlay(result.detections, result.protrusions);
  auto colour_near = [&](int x, int y, auto&& is_colour) {
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        if (is_colour(overlay.at<cv::Vec3b>(y + dy, x + dx))) return true;
      }
    }
    return false;
  };
  // Anti-aliased lines blend with the grey below: compare channels, not levels.
  auto magenta = [](const cv::Vec3b& p) { return p[0] > p[1] + 60 && p[2] > p[1] + 60; };
  auto orange = [](const cv::Vec3b& p) { return p[2] > p[0] + 100 && p[1] > p[0] + 60; };
  EXPECT_TRUE(colour_near(119, 100, magenta));
  EXPECT_TRUE(colour_near(119, 10, magenta));  // where a legend over the photo would sit
  EXPECT_TRUE(colour_near(70, 119, magenta));
  EXPECT_FALSE(colour_near(200, 100, magenta));
  ASSERT_TRUE(result.detections.hole.has_value());
  const PixelCircle hole = *result.detections.hole;
  EXPECT_NEAR(hole.radius_px, 800.0 * 5 / 150 + 1, 1e-6);
  EXPECT_TRUE(colour_near(static_cast<int>(std::lround(hole.u + hole.radius_px)),
                          static_cast<int>(std::lround(hole.v)), orange));
  EXPECT_TRUE(colour_near(static_cast<int>(std::lround(hole.u)),
                          static_cast<int>(std::lround(hole.v - hole.radius_px)), orange));
  EXPECT_FALSE(colour_near(static_cast<int>(std::lround(hole.u)),
                           static_cast<int>(std::lround(hole.v)), orange));
}

// A trace in the top-left corner, where a legend drawn over the photo would sit, keeps its
// green circle: the legend has its own band below the photo.
TEST(DetectPhoto, LegendLeavesCornerTracesVisible) {
  testing::Camera c;
  c.width = 320;
  c.height = 240;
  const rig::Rig rig = test_rig(c.width, c.height);
  const std::vector<testing::Spot> spots = {{25.3, 22.6, 50000, 1.5}};
  const cv::Mat stored = testing::expose(c, testing::expected_electrons(c, spots), 5);
  const DetectPhotoResult result = detect_photo(request_for(stored), rig);
  const cv::Mat overlay = draw_overlay(result.detections, result.protrusions);
  ASSERT_GT(overlay.rows, c.height);
  int green = 0;  // circle pixels within 20 px of the trace, anti-aliased into the grey
  for (int y = 5; y < 45; ++y) {
    for (int x = 5; x < 45; ++x) {
      const cv::Vec3b p = overlay.at<cv::Vec3b>(y, x);
      green += p[1] > p[0] + 60 && p[1] > p[2] + 60;
    }
  }
  EXPECT_GT(green, 10);
}

TEST(DetectPhoto, BadPhotosGiveOneLineMessages) {
  const rig::Rig rig = test_rig(64, 48);
  DetectPhotoRequest garbage;
  garbage.photo_bytes = "not a png";
  garbage.photo_name = "photo.png";
  EXPECT_NE(message_of(garbage, rig).find("photo.png: not an image"), std::string::npos);

  cv::Mat wrong_size(40, 64, CV_16U, cv::Scalar(100));
  EXPECT_NE(message_of(request_for(wrong_size), rig).find("image is 64 x 40 px but the rig's"),
            std::string::npos);
  EXPECT_NE(message_of(request_for(cv::Mat::zeros(48, 64, CV_8U)), rig).find("all black"),
            std::string::npos);
  EXPECT_NE(message_of(request_for(cv::Mat(48, 64, CV_16U, cv::Scalar(1234))), rig).find("flat"),
            std::string::npos);
  cv::Mat burnt(48, 64, CV_8U, cv::Scalar(255));
  burnt(cv::Rect(0, 0, 10, 10)).setTo(20);
  EXPECT_NE(message_of(request_for(burnt), rig).find("over-exposed"), std::string::npos);

  testing::Camera small;
  small.width = 64;
  small.height = 48;
  DetectPhotoRequest bad_mask =
      request_for(testing::expose(small, testing::expected_electrons(small, {}), 6));
  bad_mask.mask_bytes = png_bytes(cv::Mat::zeros(10, 10, CV_8U));
  bad_mask.mask_name = "mask.png";
  EXPECT_NE(message_of(bad_mask, rig).find("mask.png: mask is 10 x 10 px"), std::string::npos);
  for (const auto& m : {message_of(garbage, rig), message_of(bad_mask, rig)}) {
    EXPECT_EQ(m.find('\n'), std::string::npos);
  }
}

// Pure noise is a valid photo with no traces: a warning, not an error.
TEST(DetectPhoto, NoTracesIsAWarning) {
  testing::Camera c;
  c.width = 160;
  c.height = 120;
  const cv::Mat stored = testing::expose(c, testing::expected_electrons(c, {}), 5);
  const DetectPhotoResult result = detect_photo(request_for(stored), test_rig(c.width, c.height));
  EXPECT_TRUE(result.detections.traces.empty());
  ASSERT_EQ(result.warnings.size(), 1u);
  EXPECT_NE(result.warnings[0].find("no traces found"), std::string::npos);
  EXPECT_TRUE(result.json.at("traces").empty());
}

}  // namespace
}  // namespace facetlab::vision
