// Calibration speed, step by step, on 12 rendered 640 x 480 views of a 9x6 chessboard
// (the test fixture's camera and poses) and one 2000 x 2000 screen photo of the shipped
// plane rig: corner detection per image, the 5-coefficient solve (calibrateCamera start +
// Ceres refinement with covariance + second corner refinement), the held-out score of one
// model (5 folds), the whole `calibrate intrinsics` (both models, choice, final solve),
// and the screen pose with its uncertainty map.
#include <benchmark/benchmark.h>

#include "calib/intrinsics.h"
#include "calib/screen_pose.h"
#include "rig/rig_json.h"
#include "tests/calib/calib_fixtures.h"

namespace facetlab::calib {
namespace {

const render::BoardSpec& board() {
  static const render::BoardSpec spec = render::parse_board_spec("chessboard:9x6:20");
  return spec;
}

const std::vector<NamedImage>& images() {
  static const std::vector<NamedImage> views =
      testing::images_of(testing::random_views(testing::small_camera(), board(), 12, 7));
  return views;
}

void BM_DetectChessboard(benchmark::State& state) {
  const cv::Mat& image = images()[0].image;
  for (auto _ : state) benchmark::DoNotOptimize(detect_board(image, board(), DetectionOptions{}));
}
BENCHMARK(BM_DetectChessboard)->Unit(benchmark::kMillisecond);

void BM_SolveFiveCoefficients(benchmark::State& state) {
  const DetectedViews views = detect_views(images(), board(), DetectionOptions{});
  for (auto _ : state) {
    benchmark::DoNotOptimize(calibrate_detected(views, 5, IntrinsicsOptions{}, true, &images()));
  }
}
BENCHMARK(BM_SolveFiveCoefficients)->Unit(benchmark::kMillisecond);

void BM_HeldOutScore(benchmark::State& state) {
  const DetectedViews views = detect_views(images(), board(), DetectionOptions{});
  for (auto _ : state)
    benchmark::DoNotOptimize(heldout_rms_px(views, static_cast<int>(state.range(0)), 5));
}
BENCHMARK(BM_HeldOutScore)->Arg(5)->Arg(8)->Unit(benchmark::kMillisecond);

void BM_CalibrateIntrinsics(benchmark::State& state) {
  for (auto _ : state)
    benchmark::DoNotOptimize(calibrate_intrinsics(images(), board(), IntrinsicsOptions{}));
}
BENCHMARK(BM_CalibrateIntrinsics)->Unit(benchmark::kMillisecond);

void BM_ScreenPose(benchmark::State& state) {
  const rig::Rig rig =
      rig::read_rig_file(std::string(FACETLAB_SOURCE_DIR) + "/testdata/rigs/lab_plane.json");
  const render::BoardSpec spec = render::parse_board_spec("chessboard:13x10:5");
  const render::BoardPlacement placement = render::board_on_screen(rig, spec);
  render::BoardRenderOptions options;
  options.supersample = 8;
  const cv::Mat image =
      render::render_board(rig.camera, spec, placement, options, testing::board_sensor(), 3).image;
  for (auto _ : state) {
    benchmark::DoNotOptimize(calibrate_screen_pose(image, spec, rig.camera, {}, placement,
                                                   Eigen::Vector3d::Zero(), ScreenPoseOptions{},
                                                   "screen.png"));
  }
}
BENCHMARK(BM_ScreenPose)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace facetlab::calib

BENCHMARK_MAIN();
