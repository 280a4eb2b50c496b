// Every JSON a command writes carries `provenance` at its top level: facetlab's version and
// commit, the command line, each input's path with the SHA-256 of its bytes (hashed here
// independently of the command), the options in force, and the date.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "rig/rig.h"
#include "rig/rig_json.h"
#include "tests/tools/run_cli.h"
#include "tests/tools/scratch_dir.h"
#include "tests/tools/testdata_paths.h"
#include "util/atomic_file.h"
#include "util/provenance.h"
#include "util/sha256.h"

namespace {

using facetlab::test::CliRun;
using facetlab::test::facetlab;

const std::string kSource = FACETLAB_SOURCE_DIR;
const std::string kDemo = kSource + "/testdata/demo/";
using facetlab::test::kDesign;
using facetlab::test::kPlaneRig;
const std::string kPrismScene = kSource + "/testdata/scenes/prism_example.json";

class ProvenanceCli : public facetlab::test::ScratchDirTest {
 protected:
  ProvenanceCli() : ScratchDirTest("facetlab_provenance_") {}

  void run_ok(const std::string& arguments) const {
    const CliRun run = facetlab(arguments);
    ASSERT_EQ(run.exit_code, 0) << arguments << "\n" << run.out;
  }

  // The provenance of `json_path` written by `command` from exactly `inputs`, in order.
  void expect_provenance(const std::string& json_path, const std::string& command,
                         const std::vector<std::string>& inputs,
                         const std::string& option_in_force) const {
    const nlohmann::json document = nlohmann::json::parse(facetlab::read_text_file(json_path));
    ASSERT_TRUE(document.contains("provenance")) << json_path;
    const nlohmann::json& p = document["provenance"];
    EXPECT_EQ(p["facetlab_version"], facetlab::facetlab_version()) << json_path;
    EXPECT_EQ(p["git"], facetlab::facetlab_git_commit()) << json_path;
    EXPECT_EQ(p["command"].get<std::string>().rfind("facetlab " + command + " ", 0), 0u)
        << json_path << ": " << p["command"];
    ASSERT_EQ(p["inputs"].size(), inputs.size()) << json_path << ": " << p["inputs"];
    for (std::size_t i = 0; i < inputs.size(); ++i) {
      EXPECT_EQ(p["inputs"][i]["path"], inputs[i]) << json_path;
      EXPECT_EQ(p["inputs"][i]["sha256"], facetlab::sha256_hex(facetlab::read_text_file(inputs[i])))
          << json_path << ": " << inputs[i];
    }
    EXPECT_TRUE(p["options"].contains(option_in_force)) << json_path << ": " << p["options"];
    EXPECT_TRUE(p["created"].is_string()) << json_path;
  }

  // The shipped rig with a camera of a quarter of the resolution (same field of view).
  std::string small_rig() const {
    facetlab::rig::Rig rig = facetlab::rig::read_rig_file(kPlaneRig);
    auto& camera = rig.camera;
    camera.width_px /= 4;
    camera.height_px /= 4;
    camera.k_matrix(0, 0) /= 4;
    camera.k_matrix(1, 1) /= 4;
    camera.k_matrix(0, 2) = (camera.k_matrix(0, 2) + 0.5) / 4 - 0.5;
    camera.k_matrix(1, 2) = (camera.k_matrix(1, 2) + 0.5) / 4 - 0.5;
    facetlab::rig::write_rig_file(path("small_rig.json"), rig);
    return path("small_rig.json");
  }
};

TEST_F(ProvenanceCli, StoneTraceBoardAndDetectOutputs) {
  run_ok("stone make chaton --material lead_crystal -o " + path("made.json"));
  expect_provenance(path("made.json"), "stone make", {}, "--material");
  EXPECT_EQ(nlohmann::json::parse(
                facetlab::read_text_file(path("made.json")))["provenance"]["options"]["--material"],
            "lead_crystal");

  run_ok("stone convert " + kDesign + " " + path("design.json") + " --girdle-diameter-mm 8");
  expect_provenance(path("design.json"), "stone convert", {kDesign}, "--girdle-diameter-mm");
  EXPECT_EQ(nlohmann::json::parse(facetlab::read_text_file(
                path("design.json")))["provenance"]["options"]["--girdle-diameter-mm"],
            8.0);
  // A stone with provenance reads back as a stone.
  run_ok("stone show " + path("design.json"));

  run_ok("trace --stone " + path("made.json") + " --scene " + kPrismScene + " -o " +
         path("t.json") + " --tree " + path("tree.json"));
  for (const char* out : {"t.json", "tree.json"})
    expect_provenance(path(out), "trace", {path("made.json"), kPrismScene}, "--stone");

  const std::string rig = small_rig();
  run_ok("render-board --rig " + rig + " --board chessboard:9x6:5 -o " + path("b.png") +
         " --truth " + path("b.json"));
  expect_provenance(path("b.json"), "render-board", {rig}, "--seed");

  run_ok("detect --photo " + kDemo + "chaton_photo.png --rig " + kPlaneRig + " -o " +
         path("d.json"));
  expect_provenance(path("d.json"), "detect", {kDemo + "chaton_photo.png", kPlaneRig}, "--min-snr");
}

// Release only: a render and two fits (about a minute under the sanitizers); the provenance
// code they share is sanitized by the test above.
class ProvenanceCliReleaseOnly : public ProvenanceCli {};

TEST_F(ProvenanceCliReleaseOnly, RenderReconstructAndBatchOutputs) {
  run_ok("stone make chaton -o " + path("chaton.json"));
  const std::string rig = small_rig();
  run_ok("render --stone " + path("chaton.json") + " --rig " + rig + " -o " + path("p.png") +
         " --truth " + path("p.json"));
  expect_provenance(path("p.json"), "render", {path("chaton.json"), rig}, "--exposure-s");

  run_ok("detect --photo " + kDemo + "chaton_photo.png --rig " + kPlaneRig + " -o " +
         path("d.json"));
  const std::string cad = kDemo + "chaton_8mm_cad.json";
  run_ok("reconstruct --photo " + path("d.json") + " --rig " + kPlaneRig + " --stone " + cad +
         " -o " + path("fitted.json"));
  expect_provenance(path("fitted.json"), "reconstruct", {cad, kPlaneRig, path("d.json")},
                    "--prior-normal-deg");

  std::ofstream(path("manifest.csv")) << "id,photo\nsample_1," << path("d.json") << "\n";
  run_ok("batch --manifest " + path("manifest.csv") + " --rig " + kPlaneRig + " --stone " + cad +
         " -o " + path("batch"));
  expect_provenance(path("batch/sample_1/fitted.json"), "batch",
                    {path("manifest.csv"), cad, kPlaneRig, path("d.json")}, "--jobs");
}

}  // namespace
