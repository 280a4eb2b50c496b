// Runs `trace` through CLI11 in-process and checks outputs and input errors.
#include "tools/trace_command.h"

#include <gtest/gtest.h>
#include <CLI/CLI.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <vector>

#include "tests/tools/scratch_dir.h"
#include "util/atomic_file.h"
#include "util/error.h"
#include "util/sha256.h"

namespace facetlab::cli {
namespace {

namespace fs = std::filesystem;

class TraceCommand : public facetlab::test::ScratchDirTest {
 protected:
  TraceCommand() : ScratchDirTest("facetlab_trace_") {}
  void SetUp() override {
    ScratchDirTest::SetUp();
    // The thesis ch. 7.4 prism: hypotenuse z = h/2 (h = 10 / sqrt 2), legs at 45 deg, n = 1.5.
    std::ofstream(path("prism.json")) << R"({
      "format": "facetlab.stone/1",
      "material": {"refractive_index": 1.5, "absorption_per_mm": 0},
      "facets": [
        {"name": "hypotenuse", "normal": [0, 0, 1], "distance": 3.5355339059327378},
        {"name": "leg_a", "normal": [-0.7071067811865476, 0, -0.7071067811865476], "distance": 2.5},
        {"name": "leg_b", "normal": [0.7071067811865476, 0, -0.7071067811865476], "distance": 2.5},
        {"name": "end_a", "normal": [0, -1, 0], "distance": 5},
        {"name": "end_b", "normal": [0, 1, 0], "distance": 5}
      ]})";
  }

  void run(std::vector<std::string> arguments) {
    CLI::App app{"test"};
    add_trace_command(app);
    arguments.insert(arguments.begin(), "trace");
    std::reverse(arguments.begin(), arguments.end());  // CLI11 takes them reversed
    app.parse(arguments);
  }
};

const std::string kPrismScene =
    std::string(FACETLAB_SOURCE_DIR) + "/testdata/scenes/prism_example.json";

TEST_F(TraceCommand, WritesTracesTreeAndPlots) {
  run({"--stone", path("prism.json"), "--scene", kPrismScene, "--out", path("t.json"), "--tree",
       path("tree.json"), "--plot", path("p.png"), "--screen-plot", path("s.png")});
  const auto traces = nlohmann::json::parse(read_text_file(path("t.json")));
  EXPECT_EQ(traces["format"], "facetlab.traces/1");
  ASSERT_GT(traces["exit_beams"].size(), 0u);
  // Energy conservation (trace_result.h): input = exited + absorbed + untraced + missed; the
  // input is S0 x area = 1 W/mm^2 x 1 mm^2.
  EXPECT_NEAR(traces["energy"]["input_W"].get<double>(), 1.0, 1e-12);
  EXPECT_LT(traces["energy"]["relative_error"].get<double>(), 1e-12);
  for (const auto& beam : traces["exit_beams"]) {
    EXPECT_EQ(beam["path"].size(), beam["events"].get<std::string>().size());
    // Every ray stays in an xz plane (no end facet) and meets the legs at 45 deg > the
    // critical angle 41.8 deg (thesis ch. 7.4): light leaves through the hypotenuse only.
    EXPECT_EQ(beam["path"].back(), "hypotenuse");
  }
  // Parsed in-process, without cli::run: the provenance rebuilds the command line from the
  // parse, and hashes both inputs.
  const nlohmann::json& provenance = traces["provenance"];
  EXPECT_EQ(provenance["command"].get<std::string>().rfind(
                "facetlab trace --stone " + path("prism.json") + " --scene " + kPrismScene, 0),
            0u)
      << provenance["command"];
  ASSERT_EQ(provenance["inputs"].size(), 2u);
  EXPECT_EQ(provenance["inputs"][1]["sha256"], sha256_hex(read_text_file(kPrismScene)));
  const auto tree = nlohmann::json::parse(read_text_file(path("tree.json")));
  EXPECT_EQ(tree["format"], "facetlab.beamtree/1");
  for (const char* png : {"p.png", "s.png"}) {
    const cv::Mat image = cv::imread(path(png));
    EXPECT_EQ(image.cols, 1200) << png;
    EXPECT_EQ(image.rows, 650) << png;
  }
}

TEST_F(TraceCommand, BadInputNamesTheFileAndWritesNothing) {
  auto message_of = [&](std::vector<std::string> arguments) -> std::string {
    try {
      run(std::move(arguments));
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  };
  std::ofstream(path("bad_scene.json")) << R"({"format": "facetlab.scene/1", "beams": []})";
  EXPECT_EQ(message_of({"--stone", path("prism.json"), "--scene", path("bad_scene.json"), "--out",
                        path("t.json")}),
            path("bad_scene.json") + ": /beams: no beams");
  const std::string plot_error = message_of({"--stone", path("prism.json"), "--scene", kPrismScene,
                                             "--out", path("t.json"), "--plot", path("p.jpg")});
  EXPECT_EQ(plot_error.rfind(path("p.jpg") + ": ", 0), 0u) << plot_error;
  EXPECT_NE(
      message_of({"--stone", path("missing.json"), "--scene", kPrismScene, "--out", path("t.json")})
          .find(path("missing.json")),
      std::string::npos);
  EXPECT_FALSE(fs::exists(path("t.json")));
  EXPECT_THROW(run({"--stone", path("prism.json"), "--scene", kPrismScene}), CLI::RequiredError);
}

}  // namespace
}  // namespace facetlab::cli
