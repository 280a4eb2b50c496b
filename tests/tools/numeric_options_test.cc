// Every numeric option of every command, run through values that make no sense for it
// (negative, zero, nan, inf, out of range) and one that does: a bad value is a usage error
// (exit 2) on one line naming the option, before any file is read; a good one is not.
#include <gtest/gtest.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <filesystem>
#include <functional>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "tests/tools/run_in_process.h"
#include "tests/tools/scratch_dir.h"
#include "tools/cli.h"

namespace {

using facetlab::test::InProcessRun;
using facetlab::test::run_in_process;
using facetlab::test::words_of;

struct NumericCase {
  std::string command;  // the command's words, as its base line begins
  std::string option;
  std::vector<std::string> bad;
  std::string good;
};

// Values each kind of option refuses.
const std::vector<std::string> kNotPositive = {"-1", "0", "nan", "inf", "-inf", "abc"};
const std::vector<std::string> kNegative = {"-1", "-0.5", "nan", "inf", "-inf"};
const std::vector<std::string> kNotFinite = {"nan", "inf", "-inf", "abc"};
const std::vector<std::string> kNotCount = {"0", "-1", "1.5", "nan", "inf"};

std::vector<NumericCase> fit_cases(const std::string& command) {
  return {
      {command, "--prior-normal-deg", {"0", "-1", "nan", "inf", "91"}, "2"},
      {command, "--prior-distance-mm", kNotPositive, "0.1"},
      {command, "--prior-tilt-deg", {"0", "-1", "nan", "inf", "91"}, "2"},
      {command, "--prior-offset-mm", kNotPositive, "0.2"},
      {command, "--prior-laser-deg", {"-1", "nan", "inf", "91"}, "0.5"},
      {command, "--flux-sigma-decades", kNegative, "0.3"},
      {command, "--flux-distance-sigma-mm", kNegative, "0.02"},
      {command, "--max-rounds", kNotCount, "3"},
      {command, "--max-depth", {"0", "-1", "1.5", "nan", "101"}, "6"},
      {command, "--min-flux-rel", {"0", "-1e-5", "2", "nan", "inf"}, "1e-4"},
      {command, "--min-predicted-flux-rel", {"0", "-1", "2", "nan"}, "1e-3"},
      {command, "--final-gate-px", kNotPositive, "2"},
      {command, "--max-solver-iterations", kNotCount, "20"},
      {command, "--girdle-diameter-mm", kNotPositive, "8"},
  };
}

std::vector<NumericCase> detection_cases(const std::string& command) {
  return {
      {command, "--gamma", {"0", "-1", "nan", "inf", "100"}, "2.2"},
      {command, "--min-snr", kNotPositive, "5"},
      {command, "--gain", kNotPositive, "2.5"},
      {command, "--saturation-code", {"0", "-1", "nan", "inf", "70000"}, "4000"},
      {command, "--black-level", {"-1", "nan", "inf", "70000"}, "16"},
  };
}

// The table: every numeric option of every command (NumericOptions.TableCoversEveryOption
// keeps it complete).
std::vector<NumericCase> all_cases() {
  std::vector<NumericCase> cases = {
      {"stone make", "--refractive-index", {"-1.5", "0", "0.5", "nan", "inf", "11"}, "1.7"},
      {"stone make", "--absorption-per-mm", kNegative, "0.01"},
      {"stone show", "--girdle-diameter-mm", kNotPositive, "8"},
      {"stone show", "--gear", {"0", "-1", "1.5", "nan", "100001"}, "64"},
      {"stone convert", "--girdle-diameter-mm", kNotPositive, "8"},
      {"stone convert", "--gear", {"0", "-1", "1.5", "nan", "100001"}, "64"},
      {"stone draw", "--girdle-diameter-mm", kNotPositive, "8"},
      {"stone draw", "--width-px", {"0", "-5", "nan", "inf", "1e9"}, "400"},
      {"trace", "--girdle-diameter-mm", kNotPositive, "8"},
      {"render", "--seed", {"-1", "1.5", "nan", "abc"}, "7"},
      {"render", "--girdle-diameter-mm", kNotPositive, "8"},
      {"render", "--exposure-s", kNotPositive, "0.02"},
      {"render", "--auto-exposure", {"0", "-0.5", "101", "nan", "inf"}, "0.8"},
      {"render", "--saturate-fraction", {"0", "-0.5", "1.5", "nan", "inf"}, "0.7"},
      {"render", "--gain-e-per-j", kNotPositive, "1e12"},
      {"render", "--full-well-e", {"0", "0.5", "-1", "nan", "inf"}, "10000"},
      {"render", "--read-noise-e", kNegative, "3"},
      {"render", "--black-level-dn", kNegative, "64"},
      {"render", "--dn-per-e", kNegative, "0.5"},
      {"render", "--bits", {"7", "0", "-8", "nan", "12"}, "8"},
      {"render", "--gamma", {"0", "-1", "nan", "inf", "100"}, "2.2"},
      {"render", "--speckle-grain-px", {"-1", "nan", "inf", "1001"}, "2"},
      {"render", "--beam-radius-mm", kNegative, "0.3"},
      {"render", "--blur-px", {"-1", "nan", "inf", "201"}, "2"},
      {"render", "--cell-px", {"0", "0.01", "101", "nan", "inf"}, "0.5"},
      {"render", "--ambient-e", kNegative, "10"},
      {"render-board", "--seed", {"-1", "1.5", "nan"}, "3"},
      {"render-board", "--bits", {"7", "0", "nan"}, "16"},
      {"render-board", "--blur-px", {"-1", "nan", "201"}, "2"},
      {"render-board", "--white-e", kNotPositive, "8000"},
      {"render-board", "--pose", {"0 0 nan 0 0", "0 inf 0 0 0", "0 0 100 10 -inf"}, "0 0 100 10 0"},
      {"calibrate screen", "--hole-radius-mm", kNotPositive, "3.5"},
      {"calibrate screen", "--laser-radius-mm", kNotPositive, "3"},
      {"calibrate screen", "--wavelength-nm", {"0", "-1", "199", "2001", "nan", "inf"}, "532"},
      {"calibrate screen", "--laser-direction", {"0 0 nan", "inf 0 0", "0 0 0"}, "0 0 -1"},
      {"calibrate screen", "--laser-through", {"0 0 nan", "0 -inf 0", "abc 0 0"}, "0 0 5"},
      {"detect", "--gamma", {"0", "-1", "nan", "inf", "100"}, "2.2"},
      {"reconstruct", "--turn-deg", kNotFinite, "30"},
      {"batch", "--jobs", {"0", "-1", "1.5", "nan", "100000"}, "2"},
      {"compare", "--photo", {"0", "-1", "1.5", "nan"}, "2"},
      {"compare", "--girdle-diameter-mm", kNotPositive, "8"},
  };
  for (const std::string command : {"detect", "reconstruct", "batch"}) {
    for (const NumericCase& c : detection_cases(command))
      if (!(command == std::string("detect") && c.option == "--gamma")) cases.push_back(c);
  }
  for (const std::string command : {"reconstruct", "batch"}) {
    for (const NumericCase& c : fit_cases(command)) cases.push_back(c);
  }
  return cases;
}

class NumericOptions : public facetlab::test::ScratchDirTest {
 protected:
  NumericOptions() : ScratchDirTest("facetlab_numeric_") {}

  // A command line that would run but for its missing inputs (outputs go to the scratch
  // folder): a good value fails on the missing file, never on the option.
  std::string base_line(const std::string& command) const {
    const std::string missing = path("missing");
    const std::map<std::string, std::string> lines = {
        {"stone make", "stone make chaton -o " + path("s.json")},
        {"stone show", "stone show " + missing + ".asc"},
        {"stone convert", "stone convert " + missing + ".asc " + path("c.json")},
        {"stone draw", "stone draw " + missing + ".asc -o " + path("d.svg")},
        {"trace", "trace --stone " + missing + ".json --scene " + missing + "_scene.json -o " +
                      path("t.json")},
        {"render", "render --stone " + missing + ".json --rig " + missing + "_rig.json -o " +
                       path("p.png") + " --truth " + path("p.json")},
        {"render-board", "render-board --rig " + missing +
                             "_rig.json --board chessboard:9x6:5 -o " + path("b.png") +
                             " --truth " + path("b.json")},
        {"calibrate screen",
         "calibrate screen --image " + missing + ".png --board chessboard:9x6:20 --camera " +
             missing + "_camera.json --board-in-rig " + missing + "_placement.json --rig " +
             missing + "_rig.json -o " + path("rig.json")},
        {"detect",
         "detect --photo " + missing + ".png --rig " + missing + "_rig.json -o " + path("d.json")},
        {"reconstruct", "reconstruct --photo " + missing + ".png --rig " + missing +
                            "_rig.json --stone " + missing + ".json -o " + path("f.json")},
        {"batch", "batch --manifest " + missing + ".csv --rig " + missing + "_rig.json --stone " +
                      missing + ".json -o " + path("batch")},
        {"compare", "compare " + missing + ".json " + missing + "_reference.json"},
    };
    return lines.at(command);
  }

  InProcessRun run_with(const NumericCase& c, const std::string& value) const {
    std::vector<std::string> words = words_of(base_line(c.command));
    words.push_back(c.option);
    for (const std::string& w : words_of(value)) words.push_back(w);
    return run_in_process(words);
  }
};

TEST_F(NumericOptions, BadValuesAreUsageErrorsNamingTheOption) {
  for (const NumericCase& c : all_cases()) {
    for (const std::string& value : c.bad) {
      const InProcessRun run = run_with(c, value);
      const std::string what = c.command + " " + c.option + " " + value + ": " + run.err;
      EXPECT_EQ(run.exit_code, 2) << what;
      EXPECT_NE(run.err.find(c.option), std::string::npos) << what;
      EXPECT_EQ(std::count(run.err.begin(), run.err.end(), '\n'), 1) << what;
      EXPECT_EQ(run.out, "") << what;
    }
  }
  // Nothing was written by any of them.
  EXPECT_TRUE(std::filesystem::is_empty(dir_));
}

TEST_F(NumericOptions, GoodValuesPassTheOptionCheck) {
  for (const NumericCase& c : all_cases()) {
    const InProcessRun run = run_with(c, c.good);
    EXPECT_EQ(run.err.find(c.option), std::string::npos)
        << c.command << " " << c.option << " " << c.good << ": " << run.err;
  }
}

// Every option whose value is a number (CLI11's FLOAT, INT, UINT) of every command has its
// row: a numeric option added later without its check fails here.
TEST_F(NumericOptions, TableCoversEveryOption) {
  std::set<std::string> covered;
  for (const NumericCase& c : all_cases()) covered.insert(c.command + " " + c.option);
  CLI::App app{"facetlab"};
  facetlab::cli::add_commands(app);
  std::function<void(const CLI::App&, const std::string&)> walk = [&](const CLI::App& command,
                                                                      const std::string& path) {
    for (const CLI::App* sub : command.get_subcommands({}))
      walk(*sub, (path.empty() ? "" : path + " ") + sub->get_name());
    for (const CLI::Option* option : command.get_options()) {
      const std::string type = option->get_type_name();
      const bool numeric =
          type.find("FLOAT") != std::string::npos || type.find("INT") != std::string::npos;
      if (numeric && option->nonpositional()) {
        EXPECT_TRUE(covered.count(path + " " + option->get_name()))
            << path << " " << option->get_name() << " (" << type << ") has no row";
      }
    }
  };
  walk(app, "");
}

// Pairs of options that contradict each other are refused, not resolved silently.
TEST_F(NumericOptions, ConflictingPairsAreUsageErrors) {
  const std::vector<std::string> conflicts = {
      base_line("render") + " --exposure-s 0.01 --auto-exposure 0.8",
      base_line("render") + " --exposure-s 0.01 --saturate-fraction 0.7",
      base_line("render") + " --auto-exposure 0.8 --saturate-fraction 0.7",
      base_line("stone make") + " --material lead_crystal --refractive-index 1.7",
      base_line("render") + " --bits 8 --black-level-dn 300",
      base_line("trace") + " --quiet --verbose",
      "stone convert " + path("missing.asc") + " " + path("a.json") + " -o " + path("b.json"),
  };
  for (const std::string& line : conflicts) {
    const InProcessRun run = run_in_process(words_of(line));
    EXPECT_EQ(run.exit_code, 2) << line << ": " << run.err;
    EXPECT_EQ(std::count(run.err.begin(), run.err.end(), '\n'), 1) << line << ": " << run.err;
  }
  EXPECT_TRUE(std::filesystem::is_empty(dir_));
}

}  // namespace
