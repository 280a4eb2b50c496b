// `facetlab calibrate` run as a user runs it, on board photos rendered into a scratch folder.

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <filesystem>

#include "calib/camera_io.h"
#include "calib_fixtures.h"
#include "rig/rig_json.h"
#include "tests/tools/run_cli.h"
#include "tests/tools/scratch_dir.h"
#include "util/atomic_file.h"
#include "util/json_access.h"

namespace facetlab::calib {
namespace {

using test::facetlab;

class CalibrateCli : public test::ScratchDirTest {
 protected:
  CalibrateCli() : ScratchDirTest("facetlab_calibrate_") {}

  void write_views(int count) {
    const render::BoardSpec spec = render::parse_board_spec("chessboard:9x6:20");
    const auto views = testing::random_views(testing::small_camera(), spec, count, 31);
    for (size_t i = 0; i < views.size(); ++i) {
      cv::imwrite(path("v" + std::to_string(10 + i) + ".png"), views[i].image.image);
    }
  }
  nlohmann::json read_json(const std::string& name) {
    return parse_json_text(read_text_file(path(name)), name);
  }
};

TEST_F(CalibrateCli, IntrinsicsWritesACameraOnlyRigWithSigmas) {
  write_views(8);
  const auto run = facetlab("calibrate intrinsics --images '" + path("v*.png") +
                            "' --board chessboard:9x6:20 --model 5 --out " + path("cam.json") +
                            " --yaml " + path("cam.yaml"));
  ASSERT_EQ(run.exit_code, 0) << run.out;
  const rig::Camera camera = rig::read_camera_file(path("cam.json"));
  EXPECT_NEAR(camera.k_matrix(0, 0), 600, 3);
  const nlohmann::json doc = read_json("cam.json");
  EXPECT_EQ(doc["format"], "facetlab.rig/1");
  EXPECT_EQ(doc["calibration"]["views"].size(), 8u);
  EXPECT_GT(doc["calibration"]["sigma"]["fx"].get<double>(), 0.0);
  EXPECT_EQ(doc["calibration"]["sigma"]["distortion"].size(), 5u);
  // The YAML export holds the same camera.
  EXPECT_EQ(read_camera_any(path("cam.yaml")).k_matrix, camera.k_matrix);
}

TEST_F(CalibrateCli, BadInputIsOneLineAndExitTwo) {
  const auto board = facetlab(
      "calibrate intrinsics --images 'x*.png' --board chessboard:9:20 --out " + path("cam.json"));
  EXPECT_EQ(board.exit_code, 2);
  EXPECT_EQ(board.out, "board 'chessboard:9:20': size '9' must be COLSxROWS\n");
  const auto glob = facetlab("calibrate intrinsics --images '" + path("none*.png") +
                             "' --board chessboard:9x6:20 --out " + path("cam.json"));
  EXPECT_EQ(glob.exit_code, 2);
  EXPECT_EQ(glob.out, path("none*.png") + ": no file matches --images\n");
  write_file_atomically(path("placement.json"),
                        R"({"origin": [0, 0, 120], "x_axis": [1, 0, 0], "y_axis": [0.2, 1, 0]})");
  const auto placement =
      facetlab("calibrate screen --image " + path("none.png") +
               " --board chessboard:9x6:20 --camera " + FACETLAB_SOURCE_DIR +
               "/testdata/rigs/lab_plane.json --board-in-rig " + path("placement.json") +
               " --out " + path("rig.json") + " --hole-radius-mm 3.5 --laser-radius-mm 3");
  EXPECT_EQ(placement.exit_code, 2);
  EXPECT_EQ(placement.out.rfind(path("placement.json") + ": placement axes are not orthonormal", 0),
            0u)
      << placement.out;
  EXPECT_EQ(std::count(placement.out.begin(), placement.out.end(), '\n'), 1);
  EXPECT_FALSE(std::filesystem::exists(path("rig.json")));
}

TEST_F(CalibrateCli, ScreenWritesARigTheReaderAccepts) {
  const rig::Rig truth =
      rig::read_rig_file(std::string(FACETLAB_SOURCE_DIR) + "/testdata/rigs/lab_plane.json");
  const render::BoardSpec spec = render::parse_board_spec("chessboard:13x10:5");
  const render::BoardPlacement placement = render::board_on_screen(truth, spec);
  render::BoardRenderOptions options;
  options.supersample = 8;
  cv::imwrite(path("screen.png"), render::render_board(truth.camera, spec, placement, options,
                                                       testing::board_sensor(), 2)
                                      .image);
  write_file_atomically(path("placement.json"), dump_json(render::placement_to_json(placement)));
  write_file_atomically(path("cam.yaml"), rig::intrinsics_to_opencv_yaml(truth.camera));
  const auto run = facetlab("calibrate screen --image " + path("screen.png") +
                            " --board chessboard:13x10:5 --camera " + path("cam.yaml") +
                            " --board-in-rig " + path("placement.json") + " --out " +
                            path("rig.json") + " --hole-radius-mm 3.5 --laser-radius-mm 3");
  ASSERT_EQ(run.exit_code, 0) << run.out;
  const rig::Rig rig = rig::read_rig_file(path("rig.json"));
  EXPECT_LT(
      (rig.camera.rig_from_camera_translation_mm - truth.camera.rig_from_camera_translation_mm)
          .norm(),
      0.02);
  EXPECT_EQ(rig.screen.hole_radius_mm, 3.5);
  EXPECT_GT(
      read_json("rig.json")["calibration"]["screen"]["direction_sigma_deg"]["max"].get<double>(),
      0.0);
}

}  // namespace
}  // namespace facetlab::calib
