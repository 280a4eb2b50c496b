// The conventions every command follows (docs/cli.md, "Conventions"): the same common
// options, help without internal names and matching docs/cli.md, commands named in usage
// errors, summaries on stdout (JSON with --json, nothing with --quiet), output folders
// checked before the work, and one clean line for a truncated PNG.
#include <gtest/gtest.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "forward/cuts.h"
#include "forward/material.h"
#include "tests/tools/run_cli.h"
#include "tests/tools/run_in_process.h"
#include "tests/tools/scratch_dir.h"
#include "tests/tools/testdata_paths.h"
#include "tools/cli.h"

namespace {

namespace fs = std::filesystem;

using facetlab::test::InProcessRun;
using facetlab::test::run_in_process;
using facetlab::test::words_of;

const std::string kPrismScene =
    std::string(FACETLAB_SOURCE_DIR) + "/testdata/scenes/prism_example.json";
using facetlab::test::kDesign;
using facetlab::test::kPlaneRig;

struct Command {
  std::string path;  // "stone make"
  const CLI::App* app;
};

// Every command and subcommand, walked from the same tree cli::run builds.
class CommandTree {
 public:
  CommandTree() {
    facetlab::cli::add_commands(app_);
    walk(app_, "");
  }
  const std::vector<Command>& all() const { return all_; }
  std::vector<Command> leaves() const {
    std::vector<Command> out;
    for (const Command& c : all_)
      if (c.app->get_subcommands({}).empty()) out.push_back(c);
    return out;
  }

 private:
  void walk(const CLI::App& app, const std::string& path) {
    for (const CLI::App* sub : app.get_subcommands({})) {
      const std::string sub_path = (path.empty() ? "" : path + " ") + sub->get_name();
      all_.push_back({sub_path, sub});
      walk(*sub, sub_path);
    }
  }
  CLI::App app_{"facetlab"};
  std::vector<Command> all_;
};

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

class CliConventions : public facetlab::test::ScratchDirTest {
 protected:
  CliConventions() : ScratchDirTest("facetlab_conventions_") {}
};

// Words a user never meets: CLI11's rendering of negated flags, a program's identifiers
// (snake_case, except the file columns and keys users write themselves), and references to
// where the code came from.
std::set<std::string> user_facing_names() {
  // Keys and columns users write in their own files (docs/formats.md), the cut types and
  // the materials (values of stone make's TYPE and --material).
  std::set<std::string> names = {"turn_deg", "stone_pose"};
  for (const auto& cut : facetlab::forward::cut_catalogue()) names.insert(cut.type);
  for (const std::string& m : facetlab::forward::named_material_names()) names.insert(m);
  return names;
}

std::vector<std::string> internal_names_in(const std::string& text) {
  static const std::set<std::string> kUserFacing = user_facing_names();
  std::vector<std::string> found;
  for (const char* literal : {"{false}", "{true}", "seed ch", "TODO"})
    if (text.find(literal) != std::string::npos) found.push_back(literal);
  // Format names ("facetlab.render_truth/1") are what the files say of themselves.
  const std::string words = std::regex_replace(text, std::regex(R"(facetlab\.[a-z_]+/\d+)"), "");
  const std::regex snake(R"(\b[a-z]+(_[a-z0-9]+)+\b)");
  for (auto it = std::sregex_iterator(words.begin(), words.end(), snake);
       it != std::sregex_iterator(); ++it)
    if (!kUserFacing.count(it->str())) found.push_back(it->str());
  return found;
}

TEST_F(CliConventions, EveryHelpIsItsOwnAndFreeOfInternalNames) {
  const CommandTree tree;
  const InProcessRun top = run_in_process({"--help"});
  EXPECT_EQ(top.exit_code, 0);
  EXPECT_TRUE(internal_names_in(top.out).empty()) << top.out;
  for (const Command& c : tree.all()) {
    std::vector<std::string> words = words_of(c.path);
    words.push_back("--help");
    const InProcessRun run = run_in_process(words);
    EXPECT_EQ(run.exit_code, 0) << c.path << ": " << run.err;
    // The command's own usage, not the top-level help.
    EXPECT_NE(run.out.find("facetlab " + c.path), std::string::npos) << c.path << ": " << run.out;
    for (const std::string& name : internal_names_in(run.out))
      ADD_FAILURE() << "facetlab " << c.path << " --help names '" << name << "'";
  }
}

// docs/cli.md is the CLI reference, checked against the help: every option of every command
// is in a section whose heading names the command (or in the one for every command).
TEST_F(CliConventions, DocsNameEveryOptionOfEveryCommand) {
  const CommandTree tree;
  const std::string docs = read_file(std::string(FACETLAB_SOURCE_DIR) + "/docs/cli.md");
  struct Section {
    std::set<std::string> names;
    bool every_command = false;
    std::string text;
  };
  std::vector<Section> sections;
  std::istringstream lines(docs);
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("## ", 0) == 0) {
      Section s;
      std::string words = line.substr(3);
      s.every_command = words.find("every command") != std::string::npos;
      std::replace_if(
          words.begin(), words.end(), [](char ch) { return ch == ',' || ch == '(' || ch == ')'; },
          ' ');
      for (const std::string& w : words_of(words)) s.names.insert(w);
      sections.push_back(s);
    } else if (!sections.empty()) {
      sections.back().text += line + "\n";
    }
  }
  for (const Command& c : tree.leaves()) {
    const std::string last = c.path.substr(c.path.rfind(' ') + 1);
    std::string text;
    for (const Section& s : sections)
      if (s.every_command || s.names.count(last)) text += s.text;
    EXPECT_FALSE(text.empty()) << c.path << " has no section in docs/cli.md";
    for (const CLI::Option* option : c.app->get_options()) {
      if (!option->nonpositional()) continue;
      const std::string name = option->get_name();
      const std::regex mention("(^|[^a-z-])" + name + "(?![a-z-])");
      EXPECT_TRUE(std::regex_search(text, mention))
          << "docs/cli.md does not name " << name << " of facetlab " << c.path;
    }
  }
}

TEST_F(CliConventions, EveryCommandTakesTheCommonOptions) {
  const CommandTree tree;
  const std::set<std::string> prints_only = {"stone show", "compare"};
  for (const Command& c : tree.leaves()) {
    for (const char* flag : {"--quiet", "--verbose", "--json"})
      EXPECT_NE(c.app->get_option_no_throw(flag), nullptr) << c.path << " lacks " << flag;
    if (!prints_only.count(c.path)) {
      const CLI::Option* out = c.app->get_option_no_throw("--out");
      ASSERT_NE(out, nullptr) << c.path << " lacks --out";
      EXPECT_TRUE(out->check_sname("o")) << c.path << ": --out has no -o";
    }
  }
}

TEST_F(CliConventions, CommandsAreNamedInUsageErrors) {
  const CommandTree tree;
  const InProcessRun bogus = run_in_process({"bogus"});
  EXPECT_EQ(bogus.exit_code, 2);
  EXPECT_NE(bogus.err.find("unknown command 'bogus'"), std::string::npos) << bogus.err;
  // A command that does not exist has no help of its own, and is not the top-level help.
  const InProcessRun help = run_in_process({"bogus", "--help"});
  EXPECT_EQ(help.exit_code, 2) << help.out;
  EXPECT_EQ(help.out, "");
  const InProcessRun sub = run_in_process({"stone", "bogus"});
  EXPECT_EQ(sub.exit_code, 2);
  EXPECT_NE(sub.err.find("unknown command 'stone bogus'"), std::string::npos) << sub.err;
  const InProcessRun missing = run_in_process({"stone"});
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.err.find("missing command after 'stone'"), std::string::npos) << missing.err;
  const InProcessRun none = run_in_process({});
  EXPECT_EQ(none.exit_code, 2);
  EXPECT_NE(none.err.find("missing command"), std::string::npos) << none.err;
  // Every command group refuses a missing or unknown subcommand the same way.
  for (const Command& c : tree.all()) {
    if (c.app->get_subcommands({}).empty()) continue;
    for (const std::string tail : {"", " nonsense", " nonsense --help"}) {
      const InProcessRun run = run_in_process(words_of(c.path + tail));
      EXPECT_EQ(run.exit_code, 2) << c.path << tail << ": " << run.out << run.err;
      EXPECT_EQ(std::count(run.err.begin(), run.err.end(), '\n'), 1) << run.err;
    }
  }
}

TEST_F(CliConventions, SummariesGoToStdoutAsTextOrJson) {
  const std::string make_prism = "stone make prism --quiet -o " + path("prism.json");
  ASSERT_EQ(run_in_process(words_of(make_prism)).exit_code, 0);
  const std::string trace =
      "trace --stone " + path("prism.json") + " --scene " + kPrismScene + " -o " + path("t.json");
  const InProcessRun text = run_in_process(words_of(trace));
  ASSERT_EQ(text.exit_code, 0) << text.err;
  EXPECT_EQ(text.err, "");
  EXPECT_NE(text.out.find("exit beams"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("wrote " + path("t.json")), std::string::npos) << text.out;

  const InProcessRun json = run_in_process(words_of(trace + " --json"));
  ASSERT_EQ(json.exit_code, 0) << json.err;
  const nlohmann::json summary = nlohmann::json::parse(json.out);
  // The JSON summary says what the text does: the written file's exit beams.
  const nlohmann::json traces = nlohmann::json::parse(read_file(path("t.json")));
  EXPECT_EQ(summary["exit_beams"], traces["exit_beams"].size());
  EXPECT_EQ(summary["outputs"][0], path("t.json"));

  // --quiet silences stderr; the summary is the command's answer and stays.
  const InProcessRun quiet = run_in_process(words_of(trace + " --quiet"));
  EXPECT_EQ(quiet.exit_code, 0);
  EXPECT_EQ(quiet.err, "");
  EXPECT_EQ(quiet.out, text.out);

  const InProcessRun verbose = run_in_process(words_of(trace + " --verbose"));
  EXPECT_NE(verbose.err.find("traced in"), std::string::npos) << verbose.err;
  EXPECT_NE(verbose.err.find("input " + kPrismScene + " sha256 "), std::string::npos)
      << verbose.err;

  const InProcessRun made =
      run_in_process(words_of("stone make chaton --json -o " + path("c.json")));
  ASSERT_EQ(made.exit_code, 0) << made.err;
  EXPECT_EQ(nlohmann::json::parse(made.out)["facet_count"], 17);
}

// An output whose folder does not exist is refused before any input is read: these runs
// name missing inputs too, and the folder is what they report.
TEST_F(CliConventions, MissingOutputFolderIsReportedFirst) {
  const std::string gone = path("no_such_folder");
  const std::string missing = path("missing");
  const std::vector<std::string> lines = {
      "stone make chaton -o " + gone + "/s.json",
      "stone convert " + missing + ".asc " + gone + "/s.json",
      "stone draw " + missing + ".asc -o " + gone + "/s.svg",
      "trace --stone " + missing + ".json --scene " + missing + ".json -o " + gone + "/t.json",
      "trace --stone " + missing + ".json --scene " + missing + ".json -o " + path("t.json") +
          " --tree " + gone + "/tree.json",
      "render --stone " + missing + ".json --rig " + missing + ".json -o " + gone +
          "/p.png --truth " + path("t.json"),
      "render --stone " + missing + ".json --rig " + missing + ".json -o " + path("p.png") +
          " --truth " + gone + "/t.json",
      "render-board --rig " + missing + ".json --board chessboard:9x6:5 -o " + gone +
          "/b.png --truth " + path("b.json"),
      "detect --photo " + missing + ".png --rig " + missing + ".json -o " + gone + "/d.json",
      "detect --photo " + missing + ".png --rig " + missing + ".json -o " + path("d.json") +
          " --overlay " + gone + "/o.png",
      "reconstruct --photo " + missing + ".png --rig " + missing + ".json --stone " + missing +
          ".json -o " + gone + "/f.json",
      "reconstruct --photo " + missing + ".png --rig " + missing + ".json --stone " + missing +
          ".json -o " + path("f.json") + " --report " + gone + "/r.html",
  };
  for (const std::string& line : lines) {
    const InProcessRun run = run_in_process(words_of(line));
    EXPECT_EQ(run.exit_code, 2) << line;
    EXPECT_NE(run.err.find("the folder " + gone + " does not exist"), std::string::npos)
        << line << ": " << run.err;
  }
}

// libpng, left alone, prints its own "libpng error:" line before OpenCV gives up: a
// truncated photo or mask must give exactly one line, facetlab's. Runs the binary, since
// libpng writes to the C stderr.
TEST_F(CliConventions, TruncatedPngGivesOneCleanLine) {
  cv::Mat photo(48, 64, CV_16U, cv::Scalar(1000));
  std::vector<unsigned char> png;
  ASSERT_TRUE(cv::imencode(".png", photo, png));
  for (const std::size_t keep : {png.size() / 2, png.size() - 4, std::size_t{20}}) {
    std::ofstream(path("cut.png"), std::ios::binary)
        .write(reinterpret_cast<const char*>(png.data()), static_cast<std::streamsize>(keep));
    const facetlab::test::CliRun run = facetlab::test::facetlab(
        "detect --photo " + path("cut.png") + " --rig " + kPlaneRig + " -o " + path("d.json"));
    EXPECT_EQ(run.exit_code, 2) << run.out;
    EXPECT_EQ(std::count(run.out.begin(), run.out.end(), '\n'), 1) << run.out;
    EXPECT_EQ(run.out.find("libpng"), std::string::npos) << run.out;
    EXPECT_EQ(run.out.rfind(path("cut.png") + ": ", 0), 0u) << run.out;
    EXPECT_NE(run.out.find("truncated PNG"), std::string::npos) << run.out;
    EXPECT_FALSE(fs::exists(path("d.json")));
  }
  // A flipped byte inside a chunk: its CRC no longer matches.
  std::string damaged(png.begin(), png.end());
  damaged[damaged.size() / 2] ^= 0x55;
  std::ofstream(path("bad.png"), std::ios::binary) << damaged;
  const facetlab::test::CliRun run = facetlab::test::facetlab(
      "detect --photo " + path("bad.png") + " --rig " + kPlaneRig + " -o " + path("d.json"));
  EXPECT_EQ(run.exit_code, 2) << run.out;
  EXPECT_EQ(std::count(run.out.begin(), run.out.end(), '\n'), 1) << run.out;
  EXPECT_NE(run.out.find("fails its CRC"), std::string::npos) << run.out;
}

}  // namespace
