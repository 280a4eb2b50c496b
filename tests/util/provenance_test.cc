// The provenance object: every key, each input's hash of its bytes, the options as given.
#include "util/provenance.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>

#include "util/error.h"
#include "util/sha256.h"

namespace facetlab {
namespace {

namespace fs = std::filesystem;

TEST(Provenance, RecordsVersionCommitCommandInputsOptionsAndDate) {
  const fs::path input = fs::temp_directory_path() / "facetlab_provenance_input.txt";
  std::ofstream(input, std::ios::binary) << "abc";
  Provenance p;
  p.command = "facetlab trace --stone s.json";
  p.input_paths = {input.string()};
  p.options = {{"--max-depth", 8}};
  const nlohmann::json j = provenance_json(p);
  fs::remove(input);
  EXPECT_EQ(j["facetlab_version"], facetlab_version());
  EXPECT_EQ(j["git"], facetlab_git_commit());
  // A checkout's 40 hex digits, or "unknown" for a source tree without git.
  EXPECT_TRUE(std::regex_match(j["git"].get<std::string>(), std::regex("[0-9a-f]{40}|unknown")));
  EXPECT_EQ(j["command"], p.command);
  ASSERT_EQ(j["inputs"].size(), 1u);
  EXPECT_EQ(j["inputs"][0]["path"], input.string());
  // The file holds "abc": NIST's example vector.
  EXPECT_EQ(j["inputs"][0]["sha256"],
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(j["options"]["--max-depth"], 8);
  EXPECT_TRUE(std::regex_match(j["created"].get<std::string>(),
                               std::regex(R"(\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ)")));
  EXPECT_EQ(with_provenance({{"format", "x"}}, j)["provenance"], j);
}

TEST(Provenance, MissingInputIsBadInput) {
  Provenance p;
  p.input_paths = {"/nonexistent/facetlab/input.json"};
  EXPECT_THROW(provenance_json(p), InputError);
}

}  // namespace
}  // namespace facetlab
