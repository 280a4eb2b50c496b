// Runs `facetlab render` as a user would: exit codes, one-line errors, PNG bit depths read
// back by OpenCV, truth JSON, determinism by seed.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include "tests/tools/run_cli.h"
#include "tests/tools/testdata_paths.h"

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>

#include "forward/scene_json.h"
#include "rig/rig.h"
#include "rig/rig_json.h"
#include "tests/tools/scratch_dir.h"

namespace {

namespace fs = std::filesystem;

using facetlab::test::CliRun;
using facetlab::test::facetlab;

std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

using facetlab::test::kPlaneRig;
const std::string kSphereRig = std::string(FACETLAB_SOURCE_DIR) + "/testdata/rigs/lab_sphere.json";

// The shipped rig with a camera of a quarter of the resolution (same field of view), so the
// command tests stay quick, under the sanitizers too.
constexpr int kShrink = 4;
void write_small_rig(const std::string& from, const std::string& to) {
  facetlab::rig::Rig rig = facetlab::rig::read_rig_file(from);
  auto& camera = rig.camera;
  camera.width_px /= kShrink;
  camera.height_px /= kShrink;
  // Pixel centres sit at whole numbers (OpenCV), so c' = (c + 0.5) / s - 0.5.
  camera.k_matrix(0, 0) /= kShrink;
  camera.k_matrix(1, 1) /= kShrink;
  camera.k_matrix(0, 2) = (camera.k_matrix(0, 2) + 0.5) / kShrink - 0.5;
  camera.k_matrix(1, 2) = (camera.k_matrix(1, 2) + 0.5) / kShrink - 0.5;
  facetlab::rig::write_rig_file(to, rig);
}

class RenderCli : public facetlab::test::ScratchDirTest {
 protected:
  RenderCli() : ScratchDirTest("facetlab_render_") {}
  void SetUp() override {
    ScratchDirTest::SetUp();
    plane_rig_ = path("plane_rig.json");
    sphere_rig_ = path("sphere_rig.json");
    write_small_rig(kPlaneRig, plane_rig_);
    write_small_rig(kSphereRig, sphere_rig_);
    stone_ = path("chaton.json");
    const CliRun made = facetlab("stone make chaton --out " + stone_);
    ASSERT_EQ(made.exit_code, 0) << made.out;
  }
  std::string render(const std::string& name, const std::string& extra) const {
    return "render --stone " + stone_ + " --rig " + plane_rig_ + " --out " + path(name + ".png") +
           " --truth " + path(name + ".json") + " " + extra;
  }
  std::string stone_;
  std::string plane_rig_;
  std::string sphere_rig_;
};

// Whole renders through the CLI cost minutes each under ASan; the renderer they drive is
// sanitized in-process by tests/render, so these run in the Release pass only (scripts/test).
class RenderCliReleaseOnly : public RenderCli {};

TEST_F(RenderCli, HelpListsEveryOptionWithItsUnit) {
  const CliRun help = facetlab("render --help");
  ASSERT_EQ(help.exit_code, 0) << help.out;
  for (const char* needle : {"--stone",
                             "--rig",
                             "--out",
                             "--truth",
                             "--scene",
                             "--seed",
                             "--exposure-s",
                             "s\n",
                             "--gain-e-per-j",
                             "e-/(W s)",
                             "--full-well-e",
                             "--read-noise-e",
                             "--black-level-dn",
                             "DN",
                             "--dn-per-e",
                             "DN/e-",
                             "--bits",
                             "--gamma",
                             "--noise",
                             "--speckle-grain-px",
                             "--blur-px",
                             "sigma in px",
                             "--cell-px",
                             "--ambient-e",
                             "--mask",
                             "--girdle-diameter-mm",
                             "mm"}) {
    EXPECT_NE(help.out.find(needle), std::string::npos) << needle;
  }
}

bool one_line(const std::string& text) {
  return !text.empty() && text.find('\n') == text.size() - 1;
}

TEST_F(RenderCli, BadInputExitsTwoWithOneLineAndWritesNothing) {
  const std::string missing_rig = "render --stone " + stone_ + " --rig " + path("no_rig.json") +
                                  " --out " + path("p.png") + " --truth " + path("t.json");
  for (const std::string& arguments :
       {missing_rig, render("p", "--bits 12"), render("p", "--noise maybe"),
        render("p", "--exposure-s -1"), render("p", "--blur-px -2"),
        render("p", "--mask " + path("no_mask.png")),
        "render --stone " + stone_ + " --rig " + plane_rig_ + " --out " + path("p.jpg") +
            " --truth " + path("t.json"),
        "render --rig " + plane_rig_ + " --out " + path("p.png") + " --truth " + path("t.json")}) {
    const CliRun run = facetlab(arguments);
    EXPECT_EQ(run.exit_code, 2) << arguments << "\n" << run.out;
    EXPECT_TRUE(one_line(run.out)) << arguments << "\n" << run.out;
    EXPECT_FALSE(fs::exists(path("p.png"))) << arguments;
    EXPECT_FALSE(fs::exists(path("t.json"))) << arguments;
  }
  EXPECT_NE(facetlab(missing_rig).out.find("no_rig.json"), std::string::npos);
  EXPECT_NE(facetlab(render("p", "--bits 12")).out.find("--bits"), std::string::npos);
}

// Release only: 96 s under the sanitizers (two full renders); the renderer is sanitized by
// render's PhotoRenderer tests, the command's input handling by the tests around this one.
TEST_F(RenderCliReleaseOnly, WritesEightAndSixteenBitPngsAndTheTruth) {
  for (int bits : {8, 16}) {
    const std::string name = "photo" + std::to_string(bits);
    const CliRun run =
        facetlab(render(name, "--bits " + std::to_string(bits) + " --noise off --ambient-e 0"));
    ASSERT_EQ(run.exit_code, 0) << run.out;
    const cv::Mat image = cv::imread(path(name + ".png"), cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(image.empty());
    EXPECT_EQ(image.type(), bits == 8 ? CV_8UC1 : CV_16UC1);
    EXPECT_EQ(image.cols, 2000 / kShrink);
    EXPECT_EQ(image.rows, 2000 / kShrink);
    std::ifstream in(path(name + ".json"));
    const nlohmann::json truth = nlohmann::json::parse(in);
    EXPECT_EQ(truth["format"], "facetlab.render_truth/1");
    EXPECT_EQ(truth["sensor"]["bits"], bits);
    EXPECT_EQ(truth["rig"]["format"], "facetlab.rig/1");
    EXPECT_EQ(truth["scene"]["format"], "facetlab.scene/1");
    ASSERT_FALSE(truth["traces"].empty());
    // The brightest visible trace shows as a bright spot at its truth pixel: above black by
    // more than a tenth of the brightest pixel (a blurred spot is brightest near its
    // centroid; without noise the dark screen is exactly black).
    double best_flux = 0;
    nlohmann::json best;
    for (const auto& trace : truth["traces"]) {
      if (trace["visible"] && trace["flux_W"].get<double>() > best_flux) {
        best_flux = trace["flux_W"];
        best = trace;
      }
    }
    ASSERT_GT(best_flux, 0);
    const int u = static_cast<int>(std::lround(best["pixel"][0].get<double>()));
    const int v = static_cast<int>(std::lround(best["pixel"][1].get<double>()));
    cv::Mat as_double;
    image.convertTo(as_double, CV_64F);
    const double black = truth["sensor"]["black_level_dn"];
    double lowest = 0, highest = 0;
    cv::minMaxLoc(as_double, &lowest, &highest);
    EXPECT_EQ(lowest, black);
    EXPECT_GT(as_double.at<double>(v, u) - black, 0.1 * (highest - black));
    // Energy bookkeeping of the file: image + outside + hole + masked = on the screen.
    const auto& e = truth["energy"];
    EXPECT_NEAR(e["image_W"].get<double>() + e["outside_W"].get<double>() +
                    e["hole_W"].get<double>() + e["masked_W"].get<double>(),
                e["screen_W"].get<double>(), 1e-12 * e["screen_W"].get<double>());
  }
}

TEST_F(RenderCliReleaseOnly, AutoExposureKeepsABrightSphereRigBelowSaturation) {
  // lab_sphere's laser has no Stokes vector: the scene's 1 W/mm^2 default floods the
  // default exposure; --auto-exposure 0.8 puts the brightest pixel at 80% of the well,
  // i.e. below the top DN even with its shot noise (sqrt(16000) e- = 0.8% of the well).
  const std::string sphere = sphere_rig_;
  const CliRun run =
      facetlab("render --stone " + stone_ + " --rig " + sphere + " --out " + path("s.png") +
               " --truth " + path("s.json") + " --auto-exposure 0.8");
  ASSERT_EQ(run.exit_code, 0) << run.out;
  const cv::Mat image = cv::imread(path("s.png"), cv::IMREAD_UNCHANGED);
  double highest = 0;
  cv::minMaxLoc(image, nullptr, &highest);
  EXPECT_LT(highest, 65535.0);
  EXPECT_GT(highest, 0.7 * 65535.0);
  std::ifstream in(path("s.json"));
  EXPECT_LT(nlohmann::json::parse(in)["sensor"]["exposure_s"].get<double>(), 0.01);
  EXPECT_EQ(facetlab(render("p", "--auto-exposure -1")).exit_code, 2);
}

TEST_F(RenderCliReleaseOnly, SameSeedSameBytesOtherSeedOtherBytes) {
  ASSERT_EQ(facetlab(render("a", "--seed 5 --speckle-grain-px 1.5 --ambient-e 20")).exit_code, 0);
  ASSERT_EQ(facetlab(render("b", "--seed 5 --speckle-grain-px 1.5 --ambient-e 20")).exit_code, 0);
  ASSERT_EQ(facetlab(render("c", "--seed 6 --speckle-grain-px 1.5 --ambient-e 20")).exit_code, 0);
  EXPECT_EQ(read_bytes(path("a.png")), read_bytes(path("b.png")));
  // The truths are the same but for their provenance (output names, time of writing).
  nlohmann::json truth_a = nlohmann::json::parse(read_bytes(path("a.json")));
  nlohmann::json truth_b = nlohmann::json::parse(read_bytes(path("b.json")));
  truth_a.erase("provenance");
  truth_b.erase("provenance");
  EXPECT_EQ(truth_a.dump(), truth_b.dump());
  EXPECT_NE(read_bytes(path("a.png")), read_bytes(path("c.png")));
}

TEST_F(RenderCliReleaseOnly, SceneOptionReplacesTheRigsScene) {
  // A scene with a thinner laser than the rig's: the truth embeds it, and less light
  // enters (input flux scales with the beam's area: (1.5 / 3)^2 of the rig's).
  const facetlab::rig::Rig rig = facetlab::rig::read_rig_file(plane_rig_);
  facetlab::forward::Scene scene = facetlab::rig::scene_for_rig(rig);
  scene.beams[0].radius_mm = 1.5;
  std::ofstream(path("scene.json")) << facetlab::forward::scene_to_json(scene).dump();
  ASSERT_EQ(facetlab(render("thin", "--scene " + path("scene.json"))).exit_code, 0);
  ASSERT_EQ(facetlab(render("full", "")).exit_code, 0);
  std::ifstream thin_in(path("thin.json"));
  std::ifstream full_in(path("full.json"));
  const nlohmann::json thin = nlohmann::json::parse(thin_in);
  const nlohmann::json full = nlohmann::json::parse(full_in);
  EXPECT_EQ(thin["scene"]["beams"][0]["radius_mm"], 1.5);
  EXPECT_NEAR(thin["energy"]["input_W"].get<double>() / full["energy"]["input_W"].get<double>(),
              0.25, 1e-9);
}

}  // namespace

namespace {

TEST_F(RenderCli, RenderBoardWritesThePhotoAndTheTrueCorners) {
  const std::string base = "render-board --rig " + plane_rig_ + " --out " + path("board.png") +
                           " --truth " + path("board.json") + " ";
  const CliRun run = facetlab(base + "--board chessboard:9x6:12");
  ASSERT_EQ(run.exit_code, 0) << run.out;
  const cv::Mat image = cv::imread(path("board.png"), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(image.type(), CV_8UC1);
  std::ifstream in(path("board.json"));
  const nlohmann::json truth = nlohmann::json::parse(in);
  EXPECT_EQ(truth["format"], "facetlab.board_truth/1");
  EXPECT_EQ(truth["board"], "chessboard:9x6:12");
  ASSERT_EQ(truth["corners"].size(), 54u);  // 9 x 6 inner corners
  fs::remove(path("board.png"));
  fs::remove(path("board.json"));
  for (const std::string& bad :
       {base + "--board chessboard:9x6", base + "--board charuco:5x5:10:12:DICT_4X4_50",
        base + "--board chessboard:9x6:12 --bits 10",
        base + "--board chessboard:9x6:12 --pose 1 2 3"}) {
    const CliRun failed = facetlab(bad);
    EXPECT_EQ(failed.exit_code, 2) << bad << "\n" << failed.out;
    EXPECT_TRUE(one_line(failed.out)) << bad << "\n" << failed.out;
    EXPECT_FALSE(fs::exists(path("board.png"))) << bad;
  }
}

}  // namespace
