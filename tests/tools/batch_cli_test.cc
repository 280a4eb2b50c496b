// Runs `facetlab batch` as a user would, on detections JSON "photos" made from perturbed
// chatons (tests/inverse/fit_fixtures.h), so that no image has to be rendered or detected:
// summary rows and columns, per-sample outputs, -j, failed samples and bad manifests.
#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "tests/inverse/fit_fixtures.h"
#include "tests/tools/run_cli.h"
#include "tools/manifest_csv.h"
#include "util/math.h"

namespace {

namespace fs = std::filesystem;
namespace testing_fit = facetlab::inverse::testing;

using facetlab::test::CliRun;
using facetlab::test::facetlab;

const std::string kCad = std::string(FACETLAB_SOURCE_DIR) + "/testdata/demo/chaton_8mm_cad.json";
const std::string kRig = std::string(FACETLAB_SOURCE_DIR) + "/testdata/rigs/lab_plane.json";

std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

// Detections of a chaton perturbed like a real cut (up to 0.5 deg, 20 um), turned by
// turn_deg on its seat, with 0.1 px centroid noise, as `facetlab detect` writes them.
std::string detections_json(unsigned seed, double turn_deg) {
  const facetlab::rig::Rig rig = testing_fit::lab_rig();
  const facetlab::forward::Stone truth =
      testing_fit::perturbed(testing_fit::chaton_8mm(), 0.5, 0.02, seed);
  // As inverse/fit_parameters.cc seats a turned stone: the turn about the stone's axis
  // comes before the rig's nominal rotation.
  facetlab::forward::StonePose pose = rig.stone_pose;
  pose.rig_from_stone_rotation =
      pose.rig_from_stone_rotation *
      Eigen::AngleAxisd(turn_deg * facetlab::kPi / 180.0, Eigen::Vector3d::UnitZ())
          .toRotationMatrix();
  const testing_fit::SyntheticPhoto photo =
      testing_fit::synthetic_photo(truth, pose, rig, 0.1, 0.0, 0.0, seed);
  nlohmann::json traces = nlohmann::json::array();
  for (const facetlab::inverse::DetectedTrace& d : photo.observation.detected) {
    traces.push_back({{"pixel", {d.pixel.x(), d.pixel.y()}},
                      {"sigma_px", d.sigma_px},
                      {"flux", d.flux},
                      {"saturated", d.saturated}});
  }
  return nlohmann::json{{"traces", traces}}.dump();
}

struct Summary {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
};

// Read with the manifest's RFC 4180 reader (its own tests in manifest_csv_test.cc).
Summary read_summary(const std::string& path) {
  const std::vector<facetlab::cli::CsvRow> rows = facetlab::cli::parse_csv(read_bytes(path), path);
  Summary summary;
  if (rows.empty()) return summary;
  summary.header = rows[0].fields;
  for (std::size_t r = 1; r < rows.size(); ++r) summary.rows.push_back(rows[r].fields);
  return summary;
}

double cell_number(const std::string& cell) {
  char* end = nullptr;
  const double value = std::strtod(cell.c_str(), &end);
  EXPECT_TRUE(!cell.empty() && *end == '\0') << "not a number: '" << cell << "'";
  return value;
}

class Batch : public ::testing::Test {
 protected:
  void SetUp() override {
    // The pid too: the same test may run at once from another build folder.
    dir_ = fs::temp_directory_path() /
           ("facetlab_batch_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "_" +
            std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "in" / "photos");
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  void write(const std::string& name, const std::string& text) const {
    std::ofstream(path(name), std::ios::binary) << text;
  }
  CliRun batch(const std::string& manifest, const std::string& out,
               const std::string& extra = "") const {
    return facetlab("batch --manifest " + path(manifest) + " --rig " + kRig + " --stone " + kCad +
                    " --out " + path(out) + " " + extra);
  }
  fs::path dir_;
};

// Three samples, ids not in sorted order, photos and rigs relative to the manifest's folder
// (no --rig: every row names its own), one turned on its seat (turn_deg) and one with its
// own CAD (stone: the chaton with its table renamed "top", so its parameters are other
// columns): every row ok, in manifest order, its numbers those of its fitted.json.
// Batches of whole fits cost minutes under ASan; the failed-row and bad-input tests below
// sanitize the batch code, so these two run in the Release pass only (scripts/test).
class BatchReleaseOnly : public Batch {};

TEST_F(BatchReleaseOnly, SummaryRowsFollowTheManifestAndMatchTheFittedFiles) {
  write("in/photos/a.json", detections_json(21, 0.0));
  write("in/photos/b.json", detections_json(22, 20.0));
  write("in/photos/c.json", detections_json(23, 0.0));
  write("rig.json", read_bytes(kRig));
  nlohmann::json renamed = nlohmann::json::parse(read_bytes(kCad));
  ASSERT_EQ(renamed["facets"][0]["name"], "table");
  renamed["facets"][0]["name"] = "top";
  write("in/cad_top.json", renamed.dump());
  write("in/M.csv",
        "id,photo,turn_deg,stone,rig\n"
        "zeta,photos/a.json,,,../rig.json\n"
        "alpha,photos/b.json,20,,../rig.json\n"
        "mid,photos/c.json,0,cad_top.json,../rig.json\n");
  const CliRun run = facetlab("batch --manifest " + path("in/M.csv") + " --stone " + kCad +
                              " --out " + path("out") + " -j 1");
  ASSERT_EQ(run.exit_code, 0) << run.out;

  const Summary summary = read_summary(path("out/summary.csv"));
  ASSERT_GE(summary.header.size(), 5u);
  EXPECT_EQ(summary.header[0], "id");
  EXPECT_EQ(summary.header[1], "status");
  EXPECT_EQ(summary.header[2], "rms_px");
  EXPECT_EQ(summary.header.back(), "error");
  const std::vector<std::string> ids = {"zeta", "alpha", "mid"};
  ASSERT_EQ(summary.rows.size(), ids.size());
  std::vector<std::vector<std::string>> names(ids.size());
  for (std::size_t i = 0; i < ids.size(); ++i) {
    const std::vector<std::string>& row = summary.rows[i];
    ASSERT_EQ(row.size(), summary.header.size()) << ids[i];
    EXPECT_EQ(row[0], ids[i]);
    EXPECT_EQ(row[1], "ok");
    EXPECT_EQ(row.back(), "");
    const std::string sample_dir = path("out/" + ids[i]);
    const nlohmann::json fitted = nlohmann::json::parse(read_bytes(sample_dir + "/fitted.json"));
    // 0.1 px noise per axis is 0.14 px in the image plane (reconstruct_test.cc's bound).
    EXPECT_LT(cell_number(row[2]), 0.5) << ids[i];
    // Cells print the shortest text that reads back as the same double: equal exactly.
    EXPECT_EQ(cell_number(row[2]), fitted["fit"]["rms_px"].get<double>());
    // Every parameter column holds the sample's value of that name, or nothing if the
    // sample has no such parameter.
    std::map<std::string, double> value_of;
    for (const nlohmann::json& p : fitted["fit"]["parameters"]) {
      names[i].push_back(p["name"]);
      value_of[p["name"]] = p["value"];
    }
    for (std::size_t k = 3; k + 1 < summary.header.size(); ++k) {
      const auto it = value_of.find(summary.header[k]);
      if (it == value_of.end())
        EXPECT_EQ(row[k], "") << ids[i] << " " << summary.header[k];
      else
        EXPECT_EQ(cell_number(row[k]), it->second) << ids[i] << " " << summary.header[k];
    }
    EXPECT_EQ(read_bytes(sample_dir + "/report.html").rfind("<!DOCTYPE html>", 0), 0u) << ids[i];
    // The turned sample's fitted pose is the nominal one turned by 20 deg about the stone's
    // axis, give or take the seat tilt (prior 1 deg); without the turn it would be 20 deg off.
    if (ids[i] == "alpha") {
      Eigen::Matrix3d fitted_r;
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) fitted_r(r, c) = fitted["fit"]["poses"][0]["R"][r][c];
      const facetlab::rig::Rig rig = testing_fit::lab_rig();
      const Eigen::Matrix3d turned =
          rig.stone_pose.rig_from_stone_rotation *
          Eigen::AngleAxisd(20.0 * facetlab::kPi / 180.0, Eigen::Vector3d::UnitZ())
              .toRotationMatrix();
      const double off_deg =
          Eigen::AngleAxisd(fitted_r * turned.transpose()).angle() * 180 / facetlab::kPi;
      EXPECT_LT(off_deg, 1.0);
    }
  }
  // One CAD, one list of parameters; the columns are the first sample's, then those of the
  // renamed CAD that it lacks (the "top." ones), in their order.
  EXPECT_EQ(names[1], names[0]);
  std::vector<std::string> expected = names[0];
  for (const std::string& name : names[2])
    if (std::find(names[0].begin(), names[0].end(), name) == names[0].end())
      expected.push_back(name);
  EXPECT_EQ(std::vector<std::string>(summary.header.begin() + 3, summary.header.end() - 1),
            expected);
  EXPECT_EQ(std::count_if(expected.begin(), expected.end(),
                          [](const std::string& n) { return n.rfind("top.", 0) == 0; }),
            std::count_if(names[0].begin(), names[0].end(),
                          [](const std::string& n) { return n.rfind("table.", 0) == 0; }));
  EXPECT_GT(expected.size(), names[0].size());
  // No temporary file is left beside the outputs.
  for (const fs::directory_entry& entry : fs::recursive_directory_iterator(path("out")))
    EXPECT_NE(entry.path().filename().string().front(), '.') << entry.path();
}

// -j 2 runs the two samples at once: the summary is byte for byte that of -j 1 (manifest
// order, no times in it), and the progress lines come out whole, one per sample. (More
// samples than workers run under -j 2 in FailedSamplesGetARowAndExitCodeOne.)
TEST_F(BatchReleaseOnly, TwoWorkersWriteTheSameSummaryAsOne) {
  write("in/photos/a.json", detections_json(31, 0.0));
  write("in/photos/b.json", detections_json(32, 0.0));
  write("in/M.csv", "id,photo\ns2,photos/a.json\ns1,photos/b.json\n");
  const CliRun one = batch("in/M.csv", "one", "-j 1");
  const CliRun two = batch("in/M.csv", "two", "-j 2");
  ASSERT_EQ(one.exit_code, 0) << one.out;
  ASSERT_EQ(two.exit_code, 0) << two.out;
  const std::string summary = read_bytes(path("one/summary.csv"));
  EXPECT_EQ(std::count(summary.begin(), summary.end(), '\n'), 3) << summary;
  EXPECT_EQ(summary.find("\ns2,ok,"), summary.find('\n')) << summary;  // first row: s2
  EXPECT_EQ(read_bytes(path("two/summary.csv")), summary);
  for (const char* id : {"s1", "s2"})
    EXPECT_FALSE(read_bytes(path(std::string("two/") + id + "/fitted.json")).empty()) << id;

  const std::regex progress(
      R"(\[([1-2])/2\] (s[1-2]): ok, rms [0-9]+\.[0-9]{2} px, [0-9]+\.[0-9] s)");
  std::set<std::string> counters, ids;
  std::istringstream lines(two.out);
  int progress_lines = 0;
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("[", 0) != 0) continue;
    std::smatch match;
    EXPECT_TRUE(std::regex_match(line, match, progress)) << line;
    if (match.empty()) continue;
    ++progress_lines;
    counters.insert(match[1].str());
    ids.insert(match[2].str());
  }
  EXPECT_EQ(progress_lines, 2);
  EXPECT_EQ(counters, (std::set<std::string>{"1", "2"}));
  EXPECT_EQ(ids, (std::set<std::string>{"s1", "s2"}));
}

// A missing photo and an unreadable detections file fail their own rows, with the reason
// (commas quoted per CSV); the good sample is still fitted; the exit code is 1. Release
// only: 52 s under the sanitizers, where Batch.BadInputExitsTwoAndWritesNothing runs the
// same rows and files.
TEST_F(BatchReleaseOnly, FailedSamplesGetARowAndExitCodeOne) {
  write("in/photos/good.json", detections_json(41, 0.0));
  write("in/photos/bad.json", R"({"traces": [{"pixel": [1], "sigma_px": 0.1, "flux": 1,
                                              "saturated": false}]})");
  write("in/M.csv",
        "id,photo\n"
        "\"lost, one\",photos/nowhere.json\n"
        "good,photos/good.json\n"
        "bad,photos/bad.json\n");
  // A stale output of an earlier run must not stay beside a failed row.
  fs::create_directories(path("out/bad"));
  write("out/bad/fitted.json", "{}");
  const CliRun run = batch("in/M.csv", "out", "-j 2");
  EXPECT_EQ(run.exit_code, 1) << run.out;

  const Summary summary = read_summary(path("out/summary.csv"));
  ASSERT_EQ(summary.rows.size(), 3u);
  const std::vector<std::string>& lost = summary.rows[0];
  const std::vector<std::string>& good = summary.rows[1];
  const std::vector<std::string>& bad = summary.rows[2];
  ASSERT_EQ(lost.size(), summary.header.size());
  ASSERT_EQ(bad.size(), summary.header.size());
  EXPECT_EQ(lost[0], "lost, one");
  EXPECT_EQ(lost[1], "failed");
  EXPECT_EQ(lost.back(), path("in/photos/nowhere.json") + ": no such file");
  for (std::size_t k = 2; k + 1 < lost.size(); ++k) EXPECT_EQ(lost[k], "") << k;
  EXPECT_EQ(good[1], "ok");
  EXPECT_LT(cell_number(good[2]), 0.5);
  EXPECT_EQ(bad[1], "failed");
  EXPECT_NE(bad.back().find(path("in/photos/bad.json")), std::string::npos) << bad.back();
  EXPECT_NE(bad.back().find("/traces/0/pixel"), std::string::npos) << bad.back();
  EXPECT_FALSE(fs::exists(path("out/bad/fitted.json")));
  EXPECT_FALSE(fs::exists(path("out/lost, one")));
  EXPECT_TRUE(fs::exists(path("out/good/fitted.json")));
  EXPECT_NE(run.out.find("2 of 3 samples not ok (0 unreliable, 2 failed"), std::string::npos)
      << run.out;
}

// A sample whose fit matches nothing is fitted, not failed: its row says "unreliable" with
// the reason in the error column, its fitted file and report are written, and the batch
// exits 1 as reconstruct does.
TEST_F(Batch, UnreliableSampleGetsItsRowAndFilesAndExitCodeOne) {
  write("in/photos/far.json", R"({"traces": [{"pixel": [3, 3], "sigma_px": 0.1, "flux": 10,
                                               "saturated": false}]})");
  write("in/M.csv", "id,photo\nfar,photos/far.json\n");
  const CliRun run = batch("in/M.csv", "out");
  EXPECT_EQ(run.exit_code, 1) << run.out;
  const Summary summary = read_summary(path("out/summary.csv"));
  ASSERT_EQ(summary.rows.size(), 1u);
  const std::vector<std::string>& far = summary.rows[0];
  ASSERT_EQ(far.size(), summary.header.size());
  EXPECT_EQ(far[1], "unreliable");
  EXPECT_EQ(far[2], "");  // no rms: nothing matched
  EXPECT_NE(far.back().find("No predicted trace matched"), std::string::npos) << far.back();
  EXPECT_TRUE(fs::exists(path("out/far/fitted.json")));
  EXPECT_TRUE(fs::exists(path("out/far/report.html")));
  EXPECT_NE(run.out.find("0 ok, 1 unreliable, 0 failed"), std::string::npos) << run.out;
}

// Bad input is found before any sample runs: exit 2, one line naming the file and the
// place, and nothing written (not even the output folder).
TEST_F(Batch, BadInputExitsTwoAndWritesNothing) {
  // Never read: every input below is refused before the first sample runs (if one ran, it
  // would fail on this and the exit code would be 1).
  write("in/photos/a.json", "{}");
  const std::vector<std::pair<std::string, std::string>> manifests = {
      {"id,image\ns1,photos/a.json\n", "line 1: the header has no 'photo' column"},
      {"id,photo\ns1,photos/a.json\nS1,photos/a.json\n", "line 3: duplicate id 'S1'"},
      {"id,photo\na/b,photos/a.json\n", "line 2: id 'a/b' contains '/'"},
      {"id,photo\ns1,photos/a.json,x\n", "line 2: 3 fields, the header has 2"},
      {"id,photo\ns1,\"photos/a.json\n", "line 2: unterminated quote"},
      {"id,photo,rig\ns1,photos/a.json,no_rig.json\n", "no_rig.json: no such file"},
  };
  for (const auto& [text, problem] : manifests) {
    write("in/M.csv", text);
    const CliRun run = batch("in/M.csv", "out");
    EXPECT_EQ(run.exit_code, 2) << text << run.out;
    EXPECT_NE(run.out.find(problem), std::string::npos) << run.out;
    EXPECT_EQ(std::count(run.out.begin(), run.out.end(), '\n'), 1) << run.out;
    EXPECT_FALSE(fs::exists(path("out"))) << text;
  }
  write("in/M.csv", "id,photo\ns1,photos/a.json\n");
  const std::string manifest = path("in/M.csv"), out = path("out");
  for (const std::string& arguments :
       {"--manifest " + manifest + " --rig missing_rig.json --stone " + kCad + " --out " + out,
        "--manifest " + manifest + " --rig " + kRig + " --stone " + manifest + " --out " + out,
        "--manifest " + manifest + " --stone " + kCad + " --out " + out,  // no rig at all
        "--manifest " + manifest + " --rig " + kRig + " --stone " + kCad + " --out " + out +
            " -j 0",
        "--manifest " + manifest + " --rig " + kRig + " --stone " + kCad + " --out " + out +
            " --prior-normal-deg -1",
        "--manifest " + path("none.csv") + " --rig " + kRig + " --stone " + kCad + " --out " +
            out}) {
    const CliRun run = facetlab("batch " + arguments);
    EXPECT_EQ(run.exit_code, 2) << arguments << "\n" << run.out;
    EXPECT_EQ(std::count(run.out.begin(), run.out.end(), '\n'), 1) << run.out;
    EXPECT_FALSE(fs::exists(path("out"))) << arguments;
  }
  // --out naming a file: refused, the file untouched.
  write("out", "mine");
  const CliRun run = batch("in/M.csv", "out");
  EXPECT_EQ(run.exit_code, 2) << run.out;
  EXPECT_NE(run.out.find(path("out") + ": exists and is not a directory"), std::string::npos)
      << run.out;
  EXPECT_EQ(read_bytes(path("out")), "mine");
}

TEST_F(Batch, Help) {
  const CliRun help = facetlab("batch --help");
  EXPECT_EQ(help.exit_code, 0);
  for (const char* option : {"--manifest", "--rig", "--stone", "--out", "-j", "--prior-normal-deg"})
    EXPECT_NE(help.out.find(option), std::string::npos) << option;
  EXPECT_NE(facetlab("--help").out.find("batch"), std::string::npos);
}

}  // namespace
