#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>

#include "forward/stone_file.h"
#include "inverse/stone_comparison.h"
#include "rig/rig_json.h"
#include "tests/tools/run_cli.h"
#include "util/atomic_file.h"
#include "util/json_access.h"
#include "util/math.h"

namespace facetlab {
namespace {

const std::string kSource = FACETLAB_SOURCE_DIR;
const std::string kDemo = kSource + "/testdata/demo/";
const std::string kRig = kSource + "/testdata/rigs/lab_plane.json";

std::string temp_dir(const std::string& name) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("facetlab_" + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir.string();
}

forward::StonePose pose_from_fit(const nlohmann::json& fitted) {
  const auto& p = fitted.at("fit").at("poses").at(0);
  forward::StonePose pose;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) pose.rig_from_stone_rotation(r, c) = p.at("R").at(r).at(c);
  for (int k = 0; k < 3; ++k) pose.rig_from_stone_translation_mm[k] = p.at("t").at(k);
  return pose;
}

// The chaton target (every facet within 0.02 deg) on a rendered photo with noise
// (testdata/demo/README.md): the facets were off by up to 0.5 deg and 20 um and the stone tilted
// 0.4 deg and 40 um off centre; every facet normal must come back within 0.02 deg (in the rig
// frame, the frame the photo measures). Distances are reported with their sigmas; the traces'
// centroids determine them to 8-22 um (docs/reconstruction.md).
TEST(ReconstructCli, ChatonFromTheRenderedDemoPhoto) {
  const std::string dir = temp_dir("reconstruct_demo");
  const test::CliRun run = test::facetlab(
      "reconstruct --photo " + kDemo + "chaton_photo.png --rig " + kRig + " --stone " + kDemo +
      "chaton_8mm_cad.json --out " + dir + "/fitted.json --report " + dir + "/report.html");
  ASSERT_EQ(run.exit_code, 0) << run.out;
  EXPECT_NE(run.out.find("round 1.1"), std::string::npos) << "progress lines on stderr";
  const std::string text = read_text_file(dir + "/fitted.json");
  const nlohmann::json fitted = parse_json_text(text, "fitted.json");
  EXPECT_LT(fitted.at("fit").at("rms_px").get<double>(), 0.6);
  EXPECT_GT(fitted.at("fit").at("matched").get<int>(), 100);
  EXPECT_EQ(fitted.at("fit").at("status"), "ok") << fitted.at("fit").at("status_reasons").dump();
  EXPECT_NE(run.out.find("status: ok"), std::string::npos) << run.out;
  // Every matched trace's residual carries the detection's protrusion angles.
  int with_protrusions = 0;
  for (const nlohmann::json& r : fitted.at("fit").at("residuals")) {
    ASSERT_TRUE(r.at("protrusions_predicted_deg").is_array());
    with_protrusions += !r.at("protrusions_detected_deg").empty();
  }
  EXPECT_GT(with_protrusions, 0);
  const forward::Stone stone = forward::read_stone_file(dir + "/fitted.json");
  const forward::Stone truth = forward::read_stone_file(kDemo + "chaton_8mm_truth.json");
  const forward::StonePose truth_pose =
      rig::read_rig_file(kDemo + "lab_plane_truth_pose.json").stone_pose;
  const inverse::StoneDifference d =
      inverse::compare_in_rig(stone, pose_from_fit(fitted), truth, truth_pose);
  EXPECT_EQ(d.facets.size(), 17u);
  EXPECT_LT(d.worst_normal_deg, 0.02);
  EXPECT_LT(d.worst_distance_mm, 0.05);  // 2.5 times the largest sigma (crown, ~20 um)
  const std::string html = read_text_file(dir + "/report.html");
  EXPECT_NE(html.find("<svg"), std::string::npos);
  // The laser is taken as the rig says unless asked for (--prior-laser-deg).
  EXPECT_EQ(text.find("laser_tilt_x_deg\""), std::string::npos);

  // compare prints the same worst normal.
  const test::CliRun compare =
      test::facetlab("compare " + dir + "/fitted.json " + kDemo + "chaton_8mm_truth.json " +
                     "--reference-rig " + kDemo + "lab_plane_truth_pose.json");
  ASSERT_EQ(compare.exit_code, 0) << compare.out;
  char worst[64];
  std::snprintf(worst, sizeof worst, "worst normal %.4f deg", d.worst_normal_deg);
  EXPECT_NE(compare.out.find(worst), std::string::npos) << compare.out;
}

// The demo photo was rendered with the laser exactly where the rig puts it: with the laser's
// direction fitted too, its tilt comes out zero within its own sigma (3.5 sigma: two
// angles exceed it by chance with p < 0.1 %), and the facets still meet the chaton target.
TEST(ReconstructCliReleaseOnly, LaserTiltOfTheDemoPhotoIsZeroWithinItsSigma) {
  const std::string dir = temp_dir("reconstruct_laser");
  const test::CliRun run = test::facetlab(
      "reconstruct --photo " + kDemo + "chaton_photo.png --rig " + kRig + " --stone " + kDemo +
      "chaton_8mm_cad.json --out " + dir + "/fitted.json --prior-laser-deg 1 --quiet");
  ASSERT_EQ(run.exit_code, 0) << run.out;
  EXPECT_NE(run.out.find("\nlaser tilt (deg): photo_1 x "), std::string::npos) << run.out;
  const nlohmann::json fitted =
      parse_json_text(read_text_file(dir + "/fitted.json"), "fitted.json");
  EXPECT_EQ(fitted.at("fit").at("options").at("prior").at("laser_tilt_deg").get<double>(), 1.0);
  int tilts = 0;
  for (const nlohmann::json& p : fitted.at("fit").at("parameters")) {
    const std::string name = p.at("name").get<std::string>();
    if (name.find(".laser_tilt_") == std::string::npos) continue;
    ++tilts;
    EXPECT_TRUE(p.at("determined").get<bool>()) << name;
    EXPECT_LT(std::abs(p.at("value").get<double>()), 3.5 * p.at("sigma").get<double>()) << name;
  }
  EXPECT_EQ(tilts, 2);
  const inverse::StoneDifference d =
      inverse::compare_in_rig(forward::read_stone_file(dir + "/fitted.json"), pose_from_fit(fitted),
                              forward::read_stone_file(kDemo + "chaton_8mm_truth.json"),
                              rig::read_rig_file(kDemo + "lab_plane_truth_pose.json").stone_pose);
  EXPECT_LT(d.worst_normal_deg, 0.02);
}

TEST(ReconstructCli, BadInputGetsOneLineAndExitTwoAndWritesNothing) {
  const std::string dir = temp_dir("reconstruct_bad");
  const std::string out = dir + "/fitted.json";
  const std::string stone = " --stone " + kDemo + "chaton_8mm_cad.json --out " + out;
  // A photo that does not exist.
  test::CliRun run =
      test::facetlab("reconstruct --photo " + dir + "/missing.png --rig " + kRig + stone);
  EXPECT_EQ(run.exit_code, 2) << run.out;
  EXPECT_NE(run.out.find("missing.png"), std::string::npos) << run.out;
  // Two photos, three rigs.
  run = test::facetlab("reconstruct --photo a.png --photo b.png --rig " + kRig + " --rig " + kRig +
                       " --rig " + kRig + stone);
  EXPECT_EQ(run.exit_code, 2) << run.out;
  EXPECT_NE(run.out.find("one --rig for all photos or one per --photo"), std::string::npos);
  // The demo photo with an option that makes no sense: exit 2 and a line naming it.
  auto refused = [&](const std::string& option, const std::string& message) {
    const test::CliRun r = test::facetlab("reconstruct --photo " + kDemo +
                                          "chaton_photo.png --rig " + kRig + stone + " " + option);
    EXPECT_EQ(r.exit_code, 2) << option << ": " << r.out;
    EXPECT_NE(r.out.find(message), std::string::npos) << option << ": " << r.out;
  };
  // A nonsensical prior.
  refused("--prior-normal-deg -1", "--prior-normal-deg");
  refused("--flux-sigma-decades -0.1", "--flux-sigma-decades");
  refused("--flux-distance-sigma-mm nan", "--flux-distance-sigma-mm: must be a finite number >= 0");
  refused("--prior-laser-deg -0.5", "--prior-laser-deg: must be a number in [0, 90]");
  // A detections JSON with a broken trace names the place.
  write_file_atomically(dir + "/broken.json", R"({"traces": [{"pixel": [3], "sigma_px": 0.1}]})");
  run = test::facetlab("reconstruct --photo " + dir + "/broken.json --rig " + kRig + stone);
  EXPECT_EQ(run.exit_code, 2) << run.out;
  EXPECT_NE(run.out.find("broken.json: /traces/0/pixel"), std::string::npos) << run.out;
  // An unknown parameterisation, and the cut model of a stone that has no cut parameters.
  refused("--model symmetric",
          "--model: must be facets, cut, cut+facets or tiers, not 'symmetric'");
  run = test::facetlab("reconstruct --photo " + kDemo + "chaton_photo.png --rig " + kRig +
                       " --stone " + kSource + "/testdata/trichecker12.asc --out " + out +
                       " --model cut");
  EXPECT_EQ(run.exit_code, 2) << run.out;
  EXPECT_NE(run.out.find("has no cut parameters"), std::string::npos) << run.out;
  EXPECT_EQ(std::count(run.out.begin(), run.out.end(), '\n'), 1) << run.out;
  run = test::facetlab("reconstruct --photo " + kDemo + "chaton_photo.png --rig " + kRig +
                       " --stone " + kSource + "/testdata/trichecker12.asc --out " + out +
                       " --model cut+facets");
  EXPECT_EQ(run.exit_code, 2) << run.out;
  EXPECT_NE(run.out.find("has no cut parameters"), std::string::npos) << run.out;
  EXPECT_FALSE(std::filesystem::exists(out));
}

// Detections that match nothing (one far-off trace): not bad input but a fit that is not to
// be trusted. The complete fitted file and report are written, the status says why, and
// the exit code is 1; no zero rms is printed as if the fit were fine. compare refuses to
// set the fitted stone (rig frame) against a plain CAD (its own frame).
TEST(ReconstructCli, NothingMatchedWritesAnUnreliableFitAndExitsOne) {
  const std::string dir = temp_dir("reconstruct_far");
  write_file_atomically(dir + "/far.json",
                        R"({"traces": [{"pixel": [3, 3], "sigma_px": 0.1, "flux": 10,)"
                        R"( "saturated": false, "protrusions": [{"angle_deg": 30}]}]})");
  const test::CliRun run = test::facetlab("reconstruct --photo " + dir + "/far.json --rig " + kRig +
                                          " --stone " + kDemo + "chaton_8mm_cad.json --out " + dir +
                                          "/fitted.json --report " + dir + "/report.html");
  EXPECT_EQ(run.exit_code, 1) << run.out;
  EXPECT_NE(run.out.find("status: unreliable"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("No predicted trace matched"), std::string::npos) << run.out;
  EXPECT_EQ(run.out.find("0.000 px (fitted)"), std::string::npos) << run.out;
  const nlohmann::json fitted =
      parse_json_text(read_text_file(dir + "/fitted.json"), "fitted.json");
  EXPECT_EQ(fitted.at("fit").at("status"), "unreliable");
  EXPECT_FALSE(fitted.at("fit").at("status_reasons").empty());
  EXPECT_EQ(fitted.at("fit").at("matched"), 0);
  EXPECT_TRUE(fitted.at("fit").at("residuals").empty());
  EXPECT_EQ(forward::read_stone_file(dir + "/fitted.json").facets.size(), 17u);
  const std::string html = read_text_file(dir + "/report.html");
  EXPECT_NE(html.find("status-unreliable"), std::string::npos);
  EXPECT_LT(html.find("id=\"status\""), html.find("id=\"summary\""));  // at the top

  const test::CliRun mixed =
      test::facetlab("compare " + dir + "/fitted.json " + kDemo + "chaton_8mm_cad.json");
  EXPECT_EQ(mixed.exit_code, 2) << mixed.out;
  EXPECT_NE(mixed.out.find("--reference-rig"), std::string::npos) << mixed.out;
  EXPECT_NE(mixed.out.find("own stone frame"), std::string::npos) << mixed.out;
  // Two plain stones are in the same (stone) frame; placed by a rig, the reference joins
  // the fitted stone's rig frame.
  EXPECT_EQ(
      test::facetlab("compare " + kDemo + "chaton_8mm_truth.json " + kDemo + "chaton_8mm_cad.json")
          .exit_code,
      0);
  EXPECT_EQ(test::facetlab("compare " + dir + "/fitted.json " + kDemo + "chaton_8mm_cad.json " +
                           "--reference-rig " + kRig)
                .exit_code,
            0);
}

// The CAD as a GemCad design (gear 360, location 0: index = azimuth + 90 deg; angles from
// the table plane, crown up, pavilion down; distances relative, docs/formats.md "GemCad").
std::string gemcad_of(const forward::Stone& stone) {
  std::string out = "GemCad 5.0\ng 360 0\ny 1 n\nI 1.54\nH converted\n";
  for (const forward::Facet& f : stone.facets) {
    const Eigen::Vector3d n = f.normal_in_stone.normalized();
    const double inclination_deg = std::acos(std::abs(n.z())) * 180.0 / kPi;
    const double angle_deg = n.z() >= 0 ? inclination_deg : -inclination_deg;
    double index = std::atan2(n.y(), n.x()) * 180.0 / kPi + 90.0;
    if (index < 0) index += 360.0;
    char line[160];
    std::snprintf(line, sizeof line, "a %.10f %.10f %.10f n %s\n", angle_deg, f.distance_mm,
                  std::abs(inclination_deg) < 1e-9 ? 0.0 : index, f.name.c_str());
    out += line;
  }
  return out;
}

// The mistakes a user makes, on the demo photo's detections: the wrong rig (the spherical
// screen's), the wrong CAD (a round brilliant), and the right CAD as a GemCad design, which
// has no size of its own (read at a 10 mm girdle instead of 8 mm). Each fit is unreliable,
// says why, writes its file and exits 1. Release only: minutes under the sanitizers, where
// NothingMatchedWritesAnUnreliableFitAndExitsOne runs the same code paths.
TEST(ReconstructCliReleaseOnly, WrongRigCadOrSizeIsUnreliableAndExitsOne) {
  const std::string dir = temp_dir("reconstruct_wrong");
  const std::string detections = dir + "/detections.json";
  ASSERT_EQ(test::facetlab("detect --photo " + kDemo + "chaton_photo.png --rig " + kRig +
                           " --out " + detections)
                .exit_code,
            0);
  ASSERT_EQ(test::facetlab("stone make round_brilliant --set girdle_diameter_mm=8 --out " + dir +
                           "/brilliant.json")
                .exit_code,
            0);
  const forward::Stone cad = forward::read_stone_file(kDemo + "chaton_8mm_cad.json");
  write_file_atomically(dir + "/chaton.asc", gemcad_of(cad));
  // The design itself is the CAD's: read at 8 mm it is the same stone.
  const forward::Stone at_8mm = forward::read_stone_file(dir + "/chaton.asc", {8.0});
  ASSERT_EQ(at_8mm.facets.size(), cad.facets.size());
  for (std::size_t f = 0; f < cad.facets.size(); ++f) {
    EXPECT_LT((at_8mm.facets[f].normal_in_stone - cad.facets[f].normal_in_stone).norm(), 1e-9);
    EXPECT_NEAR(at_8mm.facets[f].distance_mm, cad.facets[f].distance_mm, 1e-6);
  }
  struct Case {
    std::string name, rig, stone;
  };
  const std::vector<Case> cases = {
      {"wrong rig", kSource + "/testdata/rigs/lab_sphere.json", kDemo + "chaton_8mm_cad.json"},
      {"wrong CAD", kRig, dir + "/brilliant.json"},
      {"GemCad of the wrong size", kRig, dir + "/chaton.asc"}};
  for (const Case& c : cases) {
    const std::string out = dir + "/fitted.json";
    std::filesystem::remove(out);
    const test::CliRun run =
        test::facetlab("reconstruct --quiet --photo " + detections + " --rig " + c.rig +
                       " --stone " + c.stone + " --out " + out);
    EXPECT_EQ(run.exit_code, 1) << c.name << "\n" << run.out;
    EXPECT_NE(run.out.find("status: unreliable"), std::string::npos) << c.name << "\n" << run.out;
    EXPECT_EQ(run.out.find("0.000 px (fitted)"), std::string::npos) << c.name << "\n" << run.out;
    ASSERT_TRUE(std::filesystem::exists(out)) << c.name;
    const nlohmann::json fit = parse_json_text(read_text_file(out), out).at("fit");
    EXPECT_EQ(fit.at("status"), "unreliable") << c.name;
    const std::string reasons = fit.at("status_reasons").dump();
    // Each names what is wrong: nothing or too little matched, or residuals far above noise.
    EXPECT_TRUE(reasons.find("matched") != std::string::npos ||
                reasons.find("noise") != std::string::npos)
        << c.name << ": " << reasons;
  }
}

// The cut model as a user runs it: a chaton cut true to its design but not to the CAD's
// numbers is made, photographed (rendered with noise, tilted and off-centre on its seat as
// in the demo) and fitted with --model cut from the demo's CAD. The fitted stone file
// carries the fitted cut parameters, each within 3.5 of its own sigma of the truth, and
// every facet lands within the chaton target's 0.02 deg.
TEST(ReconstructCliReleaseOnly, CutModelFromARenderedPhotoOfATrueCut) {
  const std::string dir = temp_dir("reconstruct_cut");
  const std::map<std::string, double> truth_cut = {{"girdle_diameter_mm", 8.0},
                                                   {"crown_angle_deg", 40.3},
                                                   {"pavilion_angle_deg", 42.75},
                                                   {"table_pct", 51.0}};
  std::string set;
  for (const auto& [name, value] : truth_cut) set += " --set " + name + "=" + std::to_string(value);
  test::CliRun run = test::facetlab("stone make chaton" + set + " --material lead_crystal --out " +
                                    dir + "/truth.json");
  ASSERT_EQ(run.exit_code, 0) << run.out;
  const std::string truth_rig = kDemo + "lab_plane_truth_pose.json";
  run = test::facetlab("render --stone " + dir + "/truth.json --rig " + truth_rig + " --out " +
                       dir + "/photo.png --truth " + dir + "/render_truth.json --seed 3 --bits 8");
  ASSERT_EQ(run.exit_code, 0) << run.out;
  run = test::facetlab("reconstruct --photo " + dir + "/photo.png --rig " + kRig + " --stone " +
                       kDemo + "chaton_8mm_cad.json --out " + dir + "/fitted.json --model cut");
  ASSERT_EQ(run.exit_code, 0) << run.out;

  const nlohmann::json fitted =
      parse_json_text(read_text_file(dir + "/fitted.json"), "fitted.json");
  EXPECT_EQ(fitted.at("fit").at("model"), "cut");
  int values = 0;
  for (const nlohmann::json& p : fitted.at("fit").at("parameters")) {
    const std::string name = p.at("name");
    if (name.rfind("cut.", 0) != 0) continue;
    ++values;
    const double value = p.at("value"), sigma = p.at("sigma");
    EXPECT_EQ(fitted.at("cut").at("parameters").at(name.substr(4)).get<double>(), value) << name;
    EXPECT_LT(std::abs(value - truth_cut.at(name.substr(4))), 3.5 * sigma)
        << name << " = " << value << " +- " << sigma;
  }
  EXPECT_EQ(values, 4);
  const inverse::StoneDifference d = inverse::compare_in_rig(
      forward::read_stone_file(dir + "/fitted.json"), pose_from_fit(fitted),
      forward::read_stone_file(dir + "/truth.json"), rig::read_rig_file(truth_rig).stone_pose);
  EXPECT_LT(d.worst_normal_deg, 0.02);
}

}  // namespace
}  // namespace facetlab
