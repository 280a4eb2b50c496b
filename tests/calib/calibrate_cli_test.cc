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
#include "util/provenance.h"
#include "util/sha256.h"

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
  // `document`'s provenance names `command` and exactly `inputs`, each with the SHA-256 of
  // its bytes hashed here.
  static void expect_provenance(const nlohmann::json& document, const std::string& command,
                                const std::vector<std::string>& inputs) {
    ASSERT_TRUE(document.contains("provenance"));
    const nlohmann::json& p = document["provenance"];
    EXPECT_EQ(p["facetlab_version"], facetlab_version());
    EXPECT_EQ(p["command"].get<std::string>().rfind("facetlab " + command + " ", 0), 0u)
        << p["command"];
    ASSERT_EQ(p["inputs"].size(), inputs.size()) << p["inputs"];
    for (size_t i = 0; i < inputs.size(); ++i) {
      EXPECT_EQ(p["inputs"][i]["path"], inputs[i]);
      EXPECT_EQ(p["inputs"][i]["sha256"], sha256_hex(read_text_file(inputs[i]))) << inputs[i];
    }
    EXPECT_TRUE(p["options"].contains("--board")) << p["options"];
  }
};

TEST_F(CalibrateCli, IntrinsicsWritesACameraOnlyRigWithSigmas) {
  write_views(8);
  const auto run = facetlab("calibrate intrinsics --images '" + path("v*.png") +
                            "' --board chessboard:9x6:20 --model 5 -o " + path("cam.json") +
                            " --yaml " + path("cam.yaml") + " --json --quiet");
  ASSERT_EQ(run.exit_code, 0) << run.out;
  // The summary on stdout is the calibration block, with the files written.
  const nlohmann::json summary = nlohmann::json::parse(run.out);
  EXPECT_EQ(summary["outputs"], nlohmann::json({path("cam.json"), path("cam.yaml")}));
  const rig::Camera camera = rig::read_camera_file(path("cam.json"));
  EXPECT_NEAR(camera.k_matrix(0, 0), 600, 3);
  const nlohmann::json doc = read_json("cam.json");
  EXPECT_EQ(doc["format"], "facetlab.rig/1");
  EXPECT_EQ(doc["calibration"]["views"].size(), 8u);
  EXPECT_GT(doc["calibration"]["sigma"]["fx"].get<double>(), 0.0);
  EXPECT_EQ(doc["calibration"]["sigma"]["distortion"].size(), 5u);
  EXPECT_EQ(summary["rms_px"], doc["calibration"]["rms_px"]);
  std::vector<std::string> images;
  for (int i = 0; i < 8; ++i) images.push_back(path("v" + std::to_string(10 + i) + ".png"));
  expect_provenance(doc, "calibrate intrinsics", images);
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
  const nlohmann::json doc = read_json("rig.json");
  EXPECT_GT(doc["calibration"]["screen"]["direction_sigma_deg"]["max"].get<double>(), 0.0);
  // Inputs in the order read: the camera, the placement, then the photo.
  expect_provenance(doc, "calibrate screen",
                    {path("cam.yaml"), path("placement.json"), path("screen.png")});
  EXPECT_NE(run.out.find("wrote " + path("rig.json")), std::string::npos) << run.out;
}

// The conventions' usage errors come before any image is read: the glob here matches
// nothing, and a bad option or a missing output folder is what is reported.
TEST_F(CalibrateCli, OptionsAndOutputFoldersAreCheckedFirst) {
  const std::string gone = path("no_such_folder");
  const std::string images = " --images '" + path("none*.png") + "' --board chessboard:9x6:20";
  const std::string screen = "calibrate screen --image " + path("none.png") +
                             " --board chessboard:9x6:20 --camera " + path("none.json") +
                             " --board-in-rig " + path("none_placement.json");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"calibrate intrinsics" + images + " -o " + gone + "/cam.json", gone + " does not exist"},
      {"calibrate intrinsics" + images + " -o " + path("cam.json") + " --yaml " + gone + "/c.yaml",
       gone + " does not exist"},
      {"calibrate check" + images + " -o " + gone + "/check.json", gone + " does not exist"},
      {screen + " -o " + gone + "/rig.json --hole-radius-mm 3 --laser-radius-mm 2",
       gone + " does not exist"},
      {"calibrate intrinsics" + images + " -o " + path("cam.json") + " --model 6", "--model"},
      {"calibrate check" + images + " -o " + path("check.json") + " --model 12", "--model"},
      {screen + " -o " + path("rig.json") + " --laser-radius-mm 2", "--hole-radius-mm"},
      {screen + " -o " + path("rig.json") +
           " --hole-radius-mm 3 --laser-radius-mm 2"
           " --laser-direction 0 0 0",
       "--laser-direction"},
      {"calibrate intrinsics" + images + " -o " + path("cam.json") + " --quiet --verbose",
       "--quiet"},
  };
  for (const auto& [line, named] : cases) {
    const auto run = facetlab(line);
    EXPECT_EQ(run.exit_code, 2) << line << ": " << run.out;
    EXPECT_NE(run.out.find(named), std::string::npos) << line << ": " << run.out;
    EXPECT_EQ(std::count(run.out.begin(), run.out.end(), '\n'), 1) << line << ": " << run.out;
  }
  EXPECT_TRUE(std::filesystem::is_empty(dir_));
}

TEST_F(CalibrateCli, MissingOrUnknownSubcommandIsAUsageError) {
  const auto missing = facetlab("calibrate");
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.out.find("missing command after 'calibrate'"), std::string::npos)
      << missing.out;
  const auto unknown = facetlab("calibrate intrinsic");
  EXPECT_EQ(unknown.exit_code, 2);
  EXPECT_NE(unknown.out.find("unknown command 'calibrate intrinsic'"), std::string::npos)
      << unknown.out;
}

// A truncated PNG among the board photos is one line naming it, not libpng's own output.
TEST_F(CalibrateCli, TruncatedImageIsOneLine) {
  write_views(1);
  const std::string bytes = read_text_file(path("v10.png"));
  write_file_atomically(path("v10.png"), bytes.substr(0, bytes.size() / 2));
  const auto run = facetlab("calibrate intrinsics --images '" + path("v*.png") +
                            "' --board chessboard:9x6:20 -o " + path("cam.json"));
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_EQ(run.out.rfind(path("v10.png") + ": ", 0), 0u) << run.out;
  EXPECT_NE(run.out.find("truncated PNG"), std::string::npos) << run.out;
  EXPECT_EQ(std::count(run.out.begin(), run.out.end(), '\n'), 1) << run.out;
  EXPECT_FALSE(std::filesystem::exists(path("cam.json")));
}

}  // namespace
}  // namespace facetlab::calib
