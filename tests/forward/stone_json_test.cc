#include "forward/stone_json.h"

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <random>

#include "forward/stone_file.h"
#include "util/atomic_file.h"
#include "util/error.h"

namespace facetlab::forward {
namespace {

const char* kCubeJson = R"({
  "format": "facetlab.stone/1",
  "name": "cube",
  "material": {"refractive_index": 1.5, "absorption_per_mm": 0},
  "facets": [
    {"name": "px", "group": "side", "normal": [1, 0, 0], "distance": 1},
    {"name": "nx", "group": "side", "normal": [-1, 0, 0], "distance": 1},
    {"name": "py", "group": "side", "normal": [0, 1, 0], "distance": 1},
    {"name": "ny", "group": "side", "normal": [0, -1, 0], "distance": 1},
    {"name": "pz", "group": "table", "normal": [0, 0, 1], "distance": 1},
    {"name": "nz", "group": "culet", "normal": [0, 0, -1], "distance": 1}
  ]
})";

std::string error_of(const std::string& text, const std::string& file = "bad.json") {
  try {
    parse_stone_json(text, file);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(StoneJson, ReadsTheDocumentedKeys) {
  const Stone s = parse_stone_json(kCubeJson, "cube.json");
  EXPECT_EQ(s.name, "cube");
  ASSERT_EQ(s.facets.size(), 6u);
  EXPECT_EQ(s.facets[4].group, "table");
  EXPECT_EQ(s.facets[1].normal_in_stone, Eigen::Vector3d(-1, 0, 0));
  EXPECT_EQ(s.material.index_at(589.3), 1.5);
}

// Random values of every kind survive write -> read -> write bit for bit.
TEST(StoneJson, RoundTripIsBitExact) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> gauss;
  Stone s;
  s.name = "random \xC3\xA9 stone";
  s.material.refractive_index.kind = RefractiveIndexModel::Kind::kSellmeier;
  s.material.refractive_index.sellmeier_b = {1.03961212, 0.231792344, 1.01046945};
  s.material.refractive_index.sellmeier_c = {0.00600069867, 0.0200179144, 103.560653};
  s.material.absorption.table_wavelength_nm = {400.0, 550.5, 700.25};
  s.material.absorption.table_per_mm = {0.1 / 3.0, 0.0, 1e-300};
  for (int i = 0; i < 40; ++i) {
    Facet f;
    f.name = "f" + std::to_string(i);
    f.group = i % 2 ? "crown" : "pavilion";
    f.normal_in_stone = Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng)).normalized();
    f.distance_mm = std::exp(gauss(rng));
    s.facets.push_back(f);
  }
  s.edges =
      EdgeRounding{0.0123, {{"f1", "f2", {0.0, {10.0, 20.0 / 3.0}}}, {"f3", "f4", {0.005, {}}}}};
  s.cut = CutSource{"chaton", {{"crown_angle_deg", 40.0 + 1.0 / 3.0}}};

  const std::string first = format_stone_json(s);
  const Stone back = parse_stone_json(first, "round.json");
  EXPECT_EQ(format_stone_json(back), first);
  for (size_t i = 0; i < s.facets.size(); ++i) {
    EXPECT_EQ(std::memcmp(back.facets[i].normal_in_stone.data(), s.facets[i].normal_in_stone.data(),
                          3 * sizeof(double)),
              0);
    EXPECT_EQ(back.facets[i].distance_mm, s.facets[i].distance_mm);
  }
  EXPECT_EQ(back.material.absorption.table_per_mm[0], 0.1 / 3.0);
  EXPECT_EQ(back.edges->overrides[0].profile.curvature_per_mm[1], 20.0 / 3.0);
  EXPECT_EQ(back.cut->parameters.at("crown_angle_deg"), 40.0 + 1.0 / 3.0);
}

TEST(StoneJson, NamedMaterialFromTheTable) {
  std::string text = kCubeJson;
  text.replace(text.find(R"({"refractive_index": 1.5, "absorption_per_mm": 0})"),
               std::strlen(R"({"refractive_index": 1.5, "absorption_per_mm": 0})"),
               R"({"name": "diamond", "absorption_per_mm": 0.5})");
  const Stone s = parse_stone_json(text, "d.json");
  EXPECT_EQ(s.material.name, "diamond");
  EXPECT_EQ(s.material.index_at(589.3), named_material("diamond")->index_at(589.3));
  EXPECT_EQ(s.material.absorption_per_mm_at(589.3), 0.5);
}

struct BadCase {
  const char* what;
  std::string from;
  std::string to;
  const char* expected_place;
};

TEST(StoneJson, BadInputNamesFileAndPlace) {
  const std::vector<BadCase> cases = {
      {"syntax", "\"format\":", "\"format\"", "line 2"},
      {"NaN is not JSON", "\"distance\": 1}", "\"distance\": NaN}", "line"},
      {"missing facets", "\"facets\"", "\"facetz\"", "missing key 'facets'"},
      {"wrong format", "facetlab.stone/1", "facetlab.stone/9", "/format"},
      {"string normal", "[1, 0, 0]", "\"up\"", "/facets/0/normal"},
      {"short normal", "[1, 0, 0]", "[1, 0]", "/facets/0/normal"},
      {"zero normal", "[1, 0, 0]", "[0, 0, 0]", "/facets/0/normal"},
      {"huge number", "\"distance\": 1}", "\"distance\": 1e999}", "number overflow"},
      {"duplicate name", "\"name\": \"nx\"", "\"name\": \"px\"", "used twice"},
      {"negative absorption", "\"absorption_per_mm\": 0", "\"absorption_per_mm\": -1", "/material"},
      {"index below one", "\"refractive_index\": 1.5", "\"refractive_index\": 0.5", "/material"},
      {"unknown model", "\"refractive_index\": 1.5", "\"refractive_index\": {\"model\": \"magic\"}",
       "unknown model"},
      {"sellmeier pole", "\"refractive_index\": 1.5",
       "\"refractive_index\": {\"model\": \"sellmeier\", \"B\": [1], \"C_um2\": [0.3]}",
       "outside 1..10"},
      {"facets not a list", "\"facets\": [", "\"facets\": {\"a\": [", "line"},
  };
  for (const auto& c : cases) {
    std::string text = kCubeJson;
    const auto at = text.find(c.from);
    ASSERT_NE(at, std::string::npos) << c.what;
    text.replace(at, c.from.size(), c.to);
    const std::string message = error_of(text);
    EXPECT_NE(message.find("bad.json"), std::string::npos) << c.what << ": " << message;
    EXPECT_NE(message.find(c.expected_place), std::string::npos) << c.what << ": " << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << c.what;
  }
  EXPECT_NE(error_of("").find("empty"), std::string::npos);
  EXPECT_NE(error_of("  \n").find("empty"), std::string::npos);
  EXPECT_NE(error_of("[]").find("expected an object"), std::string::npos);
}

TEST(StoneFile, RejectsDirectoriesMissingFilesAndOpenStones) {
  const auto dir = std::filesystem::temp_directory_path() / "facetlab_stone_file_test";
  std::filesystem::create_directories(dir);
  EXPECT_THROW(read_stone_file(dir.string()), InputError);
  EXPECT_THROW(read_stone_file((dir / "missing.json").string()), InputError);
  std::string open = kCubeJson;
  open.replace(open.find(",\n    {\"name\": \"nz\""),
               std::string(",\n    {\"name\": \"nz\", \"group\": \"culet\", \"normal\": [0, 0, "
                           "-1], \"distance\": 1}")
                   .size(),
               "");
  write_file_atomically((dir / "open.json").string(), open);
  try {
    read_stone_file((dir / "open.json").string());
    FAIL() << "open stone accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("open.json"), std::string::npos);
  }
  write_file_atomically((dir / "cube.json").string(), kCubeJson);
  EXPECT_EQ(read_stone_file((dir / "cube.json").string()).facets.size(), 6u);
  std::filesystem::remove_all(dir);
}

TEST(AtomicFile, FailedWriteLeavesNoFile) {
  const std::string path = "/nonexistent-folder-facetlab/out.json";
  EXPECT_THROW(write_file_atomically(path, "x"), InputError);
  EXPECT_FALSE(std::filesystem::exists(path));
}

}  // namespace
}  // namespace facetlab::forward
