#include "calib/intrinsics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "calib_fixtures.h"
#include "util/error.h"

namespace facetlab::calib {
namespace {

using testing::chessboard;
using testing::images_of;
using testing::random_views;
using testing::render_view;
using testing::small_camera;
using testing::true_intrinsics;

// The detected corners' error against the renderer's true corners, per coordinate: the
// corner noise that an honest calibration's residual sigma must match.
double true_corner_sigma_px(const std::vector<testing::RenderedView>& views,
                            const render::BoardSpec& spec) {
  double sse = 0;
  int n = 0;
  for (const auto& view : views) {
    const BoardDetection d = detect_board(view.image.image, spec, DetectionOptions{});
    for (size_t i = 0; i < d.ids.size(); ++i) {
      // The detector may list the corners from either end: take the nearer true corner.
      const auto& t1 = view.true_corners[static_cast<size_t>(d.ids[i])];
      const auto& t2 =
          view.true_corners[view.true_corners.size() - 1 - static_cast<size_t>(d.ids[i])];
      const double e =
          std::min((d.pixels[i] - *t1).squaredNorm(), (d.pixels[i] - *t2).squaredNorm());
      sse += e;
      n += 2;
    }
  }
  return std::sqrt(sse / n);
}

TEST(Intrinsics, RecoversTheCameraWithinItsReportedUncertainty) {
  const rig::Camera truth = small_camera();
  const auto views = random_views(truth, chessboard(), 12, 7);
  IntrinsicsOptions options;
  options.model = DistortionModel::kFive;
  const IntrinsicsResult result = calibrate_intrinsics(images_of(views), chessboard(), options);
  ASSERT_EQ(result.intrinsics.size(), 9u);
  ASSERT_EQ(result.covariance.rows(), 9);
  const std::vector<double> expected = true_intrinsics(truth, 5);
  for (int i = 0; i < 4; ++i) {
    const double sigma = std::sqrt(result.covariance(i, i));
    EXPECT_GT(sigma, 0.0);
    EXPECT_LT(
        std::abs(result.intrinsics[static_cast<size_t>(i)] - expected[static_cast<size_t>(i)]),
        4 * sigma)
        << "parameter " << i << " sigma " << sigma;
  }
  EXPECT_EQ(result.views.size(), 12u);
  // The residual sigma is the corner noise (measured against the truth), within the
  // estimate's own spread and the detector's small systematic share.
  const double noise = true_corner_sigma_px(views, chessboard());
  EXPECT_GT(result.residual_sigma_px, 0.7 * noise);
  EXPECT_LT(result.residual_sigma_px, 1.3 * noise);
  for (const ViewReport& v : result.views) EXPECT_LE(v.rms_px, v.worst_px);
}

TEST(Intrinsics, RejectsViewsWithTheReason) {
  const rig::Camera truth = small_camera();
  auto views = random_views(truth, chessboard(), 8, 11);
  std::vector<NamedImage> images = images_of(views);
  // A photo without the board, and one too blurred to trust.
  images.push_back({"empty.png", cv::Mat(truth.height_px, truth.width_px, CV_8U, cv::Scalar(90))});
  images.push_back(
      render_view(truth, chessboard(), Eigen::Vector3d(0, 0, 350), 25, 10, 5, "blurred.png", 4.0)
          .image);
  IntrinsicsOptions options;
  options.model = DistortionModel::kFive;
  const IntrinsicsResult result = calibrate_intrinsics(images, chessboard(), options);
  std::string reasons;
  for (const RejectedView& r : result.rejected) reasons += r.name + ": " + r.reason + "; ";
  ASSERT_EQ(result.rejected.size(), 2u) << reasons;
  EXPECT_EQ(result.rejected[0].name, "empty.png");
  EXPECT_EQ(result.rejected[0].reason, "board not found (image 9)");
  EXPECT_EQ(result.rejected[1].name, "blurred.png");
  EXPECT_EQ(result.rejected[1].reason.rfind("blur", 0), 0u) << result.rejected[1].reason;
  EXPECT_EQ(result.views.size(), 8u);
}

// Release only: 4 cross-validations of 10 views each (about 30 s in Release).
TEST(IntrinsicsReleaseOnly, ChoosesTheDistortionModelByHeldOutViews) {
  // A strong rational lens needs 8 coefficients; the mild lens is served by 5, and its
  // held-out RMS does not reward the 3 extra.
  const auto rational = random_views(testing::rational_camera(), chessboard(), 10, 3);
  const IntrinsicsResult wide =
      calibrate_intrinsics(images_of(rational), chessboard(), IntrinsicsOptions{});
  ASSERT_EQ(wide.model_scores.size(), 2u);
  EXPECT_EQ(wide.intrinsics.size(), 12u);
  EXPECT_LT(wide.model_scores[1].heldout_rms_px, wide.model_scores[0].heldout_rms_px);
  const auto mild = random_views(small_camera(), chessboard(), 10, 3);
  const IntrinsicsResult plain =
      calibrate_intrinsics(images_of(mild), chessboard(), IntrinsicsOptions{});
  EXPECT_EQ(plain.intrinsics.size(), 9u);
  // The training RMS always favours the richer model; the choice did not follow it.
  EXPECT_LE(plain.model_scores[1].training_rms_px, plain.model_scores[0].training_rms_px);
}

// The sigmas' coverage: over 12 random view sets, the share of the estimates of fx, fy, cx,
// cy, k1 and k2 within 1 reported sigma of the truth must be near the 68.3 % of a normal
// error. 72 estimates, correlated within a set, so the band is wide: a share in [45, 88] %
// passes, while sigmas half or twice the true spread would give about 38 % or 95 %. Twelve
// sets keep the test near a minute in Release; 20 would narrow the band only by a quarter.
TEST(IntrinsicsReleaseOnly, SigmasCoverTheirShareOfTheErrors) {
  const rig::Camera truth = small_camera();
  const std::vector<double> expected = true_intrinsics(truth, 5);
  const int parameters[] = {0, 1, 2, 3, 4, 5};
  int within = 0, total = 0;
  for (std::uint64_t set = 0; set < 12; ++set) {
    const auto views = random_views(truth, chessboard(), 8, 100 + set);
    IntrinsicsOptions options;
    options.model = DistortionModel::kFive;
    const IntrinsicsResult r = calibrate_intrinsics(images_of(views), chessboard(), options);
    ASSERT_EQ(r.covariance.rows(), 9);
    for (int i : parameters) {
      const double z = (r.intrinsics[static_cast<size_t>(i)] - expected[static_cast<size_t>(i)]) /
                       std::sqrt(r.covariance(i, i));
      within += std::abs(z) < 1 ? 1 : 0;
      ++total;
    }
  }
  const double share = static_cast<double>(within) / total;
  EXPECT_GT(share, 0.45);
  EXPECT_LT(share, 0.88);
  RecordProperty("share_within_1_sigma", std::to_string(share));
}

std::string error_of(const std::vector<NamedImage>& images, const IntrinsicsOptions& options = {}) {
  try {
    calibrate_intrinsics(images, chessboard(), options);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Intrinsics, TooFewGoodViewsIsAnError) {
  auto views = random_views(small_camera(), chessboard(), 3, 5);
  std::vector<NamedImage> images = images_of(views);
  images.push_back({"empty.png", cv::Mat(480, 640, CV_8U, cv::Scalar(90))});
  EXPECT_EQ(error_of(images),
            "images: too few good views: 3 with the board, 6 needed (empty.png: board not found "
            "(image 4))");
}

TEST(Intrinsics, ParallelBoardsAreADegenerateViewSet) {
  // Six boards in one plane 340 mm from the camera, moved across it.
  std::vector<NamedImage> images;
  render::BoardRenderOptions options;
  options.supersample = 8;
  for (int v = 0; v < 6; ++v) {
    render::BoardPlacement placement;
    placement.origin_in_rig = Eigen::Vector3d(-150 + 20 * v, -90 + 15 * (v % 3), 340);
    images.push_back({"p" + std::to_string(v) + ".png",
                      render::render_board(small_camera(), chessboard(), placement, options,
                                           testing::board_sensor(), static_cast<std::uint64_t>(v))
                          .image});
  }
  const std::string error = error_of(images);

  EXPECT_EQ(error.rfind("images: degenerate view set: all boards are parallel", 0), 0u) << error;
}

TEST(Intrinsics, BoardsOnlyAtTheCentreAreADegenerateViewSet) {
  std::vector<NamedImage> images;
  const render::BoardSpec small = render::parse_board_spec("chessboard:9x6:10");
  for (int v = 0; v < 6; ++v) {
    images.push_back(render_view(small_camera(), small, Eigen::Vector3d(0, 0, 400), 30, 60.0 * v,
                                 static_cast<std::uint64_t>(v), "c" + std::to_string(v) + ".png")
                         .image);
  }
  try {
    calibrate_intrinsics(images, small, IntrinsicsOptions{});
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(
                  "images: degenerate view set: all boards are near the centre", 0),
              0u)
        << e.what();
  }
}

TEST(Intrinsics, ImagesOfDifferentSizesAreAnError) {
  auto views = random_views(small_camera(), chessboard(), 6, 5);
  std::vector<NamedImage> images = images_of(views);
  cv::Mat smaller;
  cv::resize(images[2].image, smaller, cv::Size(320, 240));
  images[2].image = smaller;
  EXPECT_EQ(error_of(images), "view2.png: image size 320x240 differs from view0.png's 640x480");
}

}  // namespace
}  // namespace facetlab::calib
