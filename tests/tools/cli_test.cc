// Runs the facetlab binary as a user would and checks exit codes, stdout and files.
#include <gtest/gtest.h>

#include "tests/tools/run_cli.h"
#include "tests/tools/scratch_dir.h"
#include "tests/tools/testdata_paths.h"

#include <sys/wait.h>
#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace {

namespace fs = std::filesystem;

using facetlab::test::CliRun;
using facetlab::test::facetlab;

class Cli : public facetlab::test::ScratchDirTest {
 protected:
  Cli() : ScratchDirTest("facetlab_cli_") {}
  void write(const std::string& name, const std::string& text) const {
    std::ofstream(path(name)) << text;
  }
};

using facetlab::test::kDesign;

TEST_F(Cli, HelpAndVersion) {
  const CliRun help = facetlab("--help");
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.out.find("stone"), std::string::npos);
  for (const char* sub : {"stone --help", "stone make --help", "stone show --help",
                          "stone convert --help", "stone draw --help"}) {
    EXPECT_EQ(facetlab(sub).exit_code, 0) << sub;
  }
  const CliRun version = facetlab("--version");
  EXPECT_EQ(version.exit_code, 0);
  EXPECT_NE(version.out.find("facetlab 0."), std::string::npos);
}

TEST_F(Cli, UsageErrorsExitTwo) {
  EXPECT_EQ(facetlab("").exit_code, 2);
  EXPECT_EQ(facetlab("no-such-command").exit_code, 2);
  EXPECT_EQ(facetlab("stone show").exit_code, 2);
  EXPECT_EQ(facetlab("stone make chaton").exit_code, 2);  // no --out
}

TEST_F(Cli, ShowPrintsFacetCountFirst) {
  const CliRun run = facetlab("stone show " + kDesign + " --girdle-diameter-mm 8");
  ASSERT_EQ(run.exit_code, 0) << run.out;
  EXPECT_EQ(run.out.rfind("facets: 48\n", 0), 0u) << run.out;
  EXPECT_NE(run.out.find("girdle_diameter_mm: 8.000000"), std::string::npos) << run.out;
  const CliRun json = facetlab("stone show " + kDesign + " --json");
  ASSERT_EQ(json.exit_code, 0);
  EXPECT_NE(json.out.find("\"facet_count\": 48"), std::string::npos);
}

TEST_F(Cli, MakeConvertDrawEveryFormat) {
  const CliRun made = facetlab("stone make chaton --material lead_crystal --out " + path("c.json"));
  ASSERT_EQ(made.exit_code, 0) << made.out;
  EXPECT_EQ(facetlab("stone show " + path("c.json")).out.rfind("facets: 17\n", 0), 0u);
  for (const char* ext : {".json", ".obj", ".ply", ".svg"}) {
    const CliRun run = facetlab("stone convert " + kDesign + " " + path(std::string("t") + ext));
    EXPECT_EQ(run.exit_code, 0) << ext << run.out;
    EXPECT_GT(fs::file_size(path(std::string("t") + ext)), 100u) << ext;
  }
  // The converted JSON reads back to the same facet count.
  EXPECT_EQ(facetlab("stone show " + path("t.json")).out.rfind("facets: 48\n", 0), 0u);
  EXPECT_EQ(facetlab("stone draw " + path("c.json") + " --out " + path("c.svg")).exit_code, 0);
  EXPECT_EQ(facetlab("stone make --list").exit_code, 0);
}

// Every bad input: exit code 2, one line that names the file, and no output file.
TEST_F(Cli, BadInputFailsCleanlyWithoutWriting) {
  write("empty.json", "");
  write("broken.json", "{\"format\": \"facetlab.stone/1\",\n \"facets\": [\n");
  write("open.json",
        R"({"format": "facetlab.stone/1", "material": {"refractive_index": 1.5}, "facets": [
    {"name": "a", "normal": [1, 0, 0], "distance": 1}, {"name": "b", "normal": [-1, 0, 0], "distance": 1},
    {"name": "c", "normal": [0, 1, 0], "distance": 1}, {"name": "d", "normal": [0, 0, 1], "distance": 1}]})");
  write("garbage.asc", "\x01\x02\xff\xfe binary");
  fs::create_directories(path("folder.json"));
  for (const std::string name :
       {"empty.json", "broken.json", "open.json", "garbage.asc", "folder.json", "missing.json"}) {
    const CliRun run = facetlab("stone convert " + path(name) + " " + path("out.obj"));
    EXPECT_EQ(run.exit_code, 2) << name << ": " << run.out;
    EXPECT_NE(run.out.find(name), std::string::npos) << run.out;
    EXPECT_EQ(std::count(run.out.begin(), run.out.end(), '\n'), 1) << run.out;
    EXPECT_FALSE(fs::exists(path("out.obj"))) << name;
  }
  const CliRun bad_ext = facetlab("stone convert " + kDesign + " " + path("out.xyz"));
  EXPECT_EQ(bad_ext.exit_code, 2);
  EXPECT_FALSE(fs::exists(path("out.xyz")));
  EXPECT_EQ(
      facetlab("stone make chaton --set crown_angle_deg=abc --out " + path("x.json")).exit_code, 2);
  EXPECT_EQ(facetlab("stone make nonsense --out " + path("x.json")).exit_code, 2);
  EXPECT_EQ(facetlab("stone make chaton --material unobtainium --out " + path("x.json")).exit_code,
            2);
  EXPECT_FALSE(fs::exists(path("x.json")));
}

}  // namespace
