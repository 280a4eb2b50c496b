// `stone show`'s facet table and proportions, and `stone convert` to GemCad .asc, run as a
// user would.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "tests/tools/run_cli.h"
#include "tests/tools/scratch_dir.h"
#include "tests/tools/testdata_paths.h"

namespace {

using facetlab::test::CliRun;
using facetlab::test::facetlab;

using facetlab::test::kDesign;
constexpr double kRadPerDeg = 3.14159265358979323846 / 180.0;

class StoneShow : public facetlab::test::ScratchDirTest {
 protected:
  StoneShow() : ScratchDirTest("facetlab_stone_show_") {}

  nlohmann::json show_json(const std::string& arguments) const {
    const CliRun run = facetlab("stone show " + arguments + " --json");
    EXPECT_EQ(run.exit_code, 0) << run.out;
    return nlohmann::json::parse(run.out, nullptr, false);
  }
};

// The facet table's row of the facet named `name`.
nlohmann::json facet_row(const nlohmann::json& shown, const std::string& name) {
  for (const auto& row : shown["facet_table"]["facets"]) {
    if (row["name"] == name) return row;
  }
  ADD_FAILURE() << "no facet " << name;
  return {};
}

// The design's own records (testdata/trichecker12.asc): tier "a -41 ... 92 n 1", "a 29.73 ...
// 4 n A", "a 25 ... 96 n B", "a 10 ... 96 n C", girdle "a -90 ... 92 n 2" on gear 96.
TEST_F(StoneShow, FacetTableGivesTheDesignsAnglesAndIndices) {
  const nlohmann::json shown = show_json(kDesign);
  EXPECT_EQ(shown["facet_table"]["gear"], 96);
  const struct {
    const char* name;
    double angle_deg, index;
    int tier;
  } kRows[] = {{"1", -41.0, 92, 1},
               {"2", -90.0, 92, 2},
               {"A", 29.73, 4, 3},
               {"B", 25.0, 96, 4},
               {"C", 10.0, 96, 5}};
  for (const auto& want : kRows) {
    const nlohmann::json row = facet_row(shown, want.name);
    EXPECT_NEAR(row["angle_deg"].get<double>(), want.angle_deg, 1e-6) << want.name;
    EXPECT_NEAR(row["index"].get<double>(), want.index, 1e-6) << want.name;
    EXPECT_EQ(row["tier"], want.tier) << want.name;
  }
  EXPECT_EQ(shown["facet_table"]["facets"].size(), 48u);
  const CliRun text = facetlab("stone show " + kDesign);
  EXPECT_NE(text.out.find("facet table (gear 96"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("pavilion 1"), std::string::npos) << text.out;
}

TEST_F(StoneShow, ChosenGearMovesTheIndices) {
  const nlohmann::json shown = show_json(kDesign + " --gear 64");
  // Index 92 of 96 is 92 * 64 / 96 on a 64 gear, off its teeth.
  EXPECT_NEAR(facet_row(shown, "1")["index"].get<double>(), 92.0 * 64.0 / 96.0, 1e-6);
  EXPECT_NEAR(facet_row(shown, "B")["index"].get<double>(), 64.0, 1e-6);
  EXPECT_NE(facetlab("stone show " + kDesign + " --gear 64").out.find("61.33"), std::string::npos);
  EXPECT_EQ(facetlab("stone show " + kDesign + " --gear 0").exit_code, 2);
}

TEST_F(StoneShow, ConvertToAscReadsBackToTheSameTable) {
  const CliRun converted = facetlab("stone convert " + kDesign + " " + path("t.asc"));
  ASSERT_EQ(converted.exit_code, 0) << converted.out;
  const nlohmann::json a = show_json(kDesign);
  const nlohmann::json b = show_json(path("t.asc"));
  ASSERT_EQ(a["facet_table"]["facets"].size(), b["facet_table"]["facets"].size());
  for (size_t i = 0; i < a["facet_table"]["facets"].size(); ++i) {
    const auto& ra = a["facet_table"]["facets"][i];
    const auto& rb = b["facet_table"]["facets"][i];
    EXPECT_EQ(ra["name"], rb["name"]);
    EXPECT_NEAR(ra["angle_deg"].get<double>(), rb["angle_deg"].get<double>(), 1e-6);
    EXPECT_NEAR(ra["index"].get<double>(), rb["index"].get<double>(), 1e-6);
    EXPECT_NEAR(ra["distance_mm"].get<double>(), rb["distance_mm"].get<double>(), 1e-7);
  }
}

// A brilliant made by the CLI, given a `fit` whose only uncertain parameters are named here:
// the proportions' sigmas then follow in closed form.
class FittedShow : public StoneShow {
 protected:
  void SetUp() override {
    StoneShow::SetUp();
    const CliRun made = facetlab(
        "stone make round_brilliant --set girdle_diameter_mm=6 --set crown_angle_deg=34 --out " +
        path("b.json"));
    ASSERT_EQ(made.exit_code, 0) << made.out;
    std::ifstream in(path("b.json"));
    stone_ = nlohmann::json::parse(in);
  }
  void write_fit(const std::map<std::string, double>& sigmas) {
    nlohmann::json parameters = nlohmann::json::array();
    for (const auto& facet : stone_["facets"]) {
      for (const char* suffix : {".slope_dev_deg", ".azimuth_dev_deg", ".distance_mm"}) {
        const std::string name = facet["name"].get<std::string>() + suffix;
        const auto found = sigmas.find(name);
        parameters.push_back({{"name", name},
                              {"value", 0.0},
                              {"sigma", found == sigmas.end() ? 0.0 : found->second}});
      }
    }
    nlohmann::json fitted = stone_;
    fitted["fit"] = {{"status", "ok"}, {"parameters", parameters}};
    std::ofstream(path("fit.json")) << fitted.dump();
  }
  double sigma_of(const nlohmann::json& shown, const char* proportion) {
    return shown["proportions"][proportion]["sigma"].get<double>();
  }
  nlohmann::json stone_;
};

// The crown angle is the mean of the 8 bezel tilts; independent slope sigmas s give s/sqrt 8.
TEST_F(FittedShow, CrownAngleSigmaIsTheMeanOfEightBezels) {
  std::map<std::string, double> sigmas;
  for (int k = 1; k <= 8; ++k) sigmas["bezel_" + std::to_string(k) + ".slope_dev_deg"] = 0.1;
  write_fit(sigmas);
  const nlohmann::json shown = show_json(path("fit.json"));
  EXPECT_NEAR(sigma_of(shown, "crown_angle_deg"), 0.1 / std::sqrt(8.0), 1e-6);
  EXPECT_NEAR(sigma_of(shown, "pavilion_angle_deg"), 0.0, 1e-9);
}

// Raising the table by t raises the top of the stone by t and leaves the girdle: crown height
// and total depth move by 100 t / D per cent, the pavilion not at all.
TEST_F(FittedShow, TableDistanceSigmaMovesCrownHeightOnly) {
  write_fit({{"table.distance_mm", 0.01}});
  const nlohmann::json shown = show_json(path("fit.json"));
  EXPECT_NEAR(sigma_of(shown, "crown_height_pct"), 100.0 * 0.01 / 6.0, 1e-6);
  EXPECT_NEAR(sigma_of(shown, "total_depth_pct"), 100.0 * 0.01 / 6.0, 1e-6);
  EXPECT_NEAR(sigma_of(shown, "pavilion_depth_pct"), 0.0, 1e-9);
  EXPECT_NEAR(sigma_of(shown, "crown_angle_deg"), 0.0, 1e-9);
}

TEST_F(FittedShow, TolerancesGivePassAndFail) {
  write_fit({{"table.distance_mm", 0.01}});
  std::ofstream(path("tol.json")) << R"({"format": "facetlab.tolerances/1", "name": "house",
    "proportions": {"crown_angle_deg": {"min": 33.5, "max": 34.5},
                    "table_pct": {"max": 55}, "crown_height_pct": {"min": 0}}})";
  const nlohmann::json shown = show_json(path("fit.json") + " --tolerances " + path("tol.json"));
  EXPECT_EQ(shown["proportions"]["crown_angle_deg"]["pass"], true);
  EXPECT_EQ(shown["proportions"]["table_pct"]["pass"], false);  // the default table is 57 %
  EXPECT_EQ(shown["proportions"]["tolerances"]["pass"], false);
  // Crown height 50 (1 - 0.57) tan 34 deg = 14.50 %, sigma 0.1667 %: 87 sigma above 0.
  const double crown_pct = 50.0 * 0.43 * std::tan(34.0 * kRadPerDeg);
  EXPECT_NEAR(shown["proportions"]["crown_height_pct"]["margin_sigma"].get<double>(),
              crown_pct / (100.0 * 0.01 / 6.0), 1e-3);
  const CliRun text =
      facetlab("stone show " + path("fit.json") + " --tolerances " + path("tol.json"));
  EXPECT_NE(text.out.find("tolerances 'house': 1 fail"), std::string::npos) << text.out;
}

TEST_F(StoneShow, BadToleranceFileIsOneLineAndExit2) {
  std::ofstream(path("tol.json")) << R"({"format": "facetlab.tolerances/1",
    "proportions": {"crown_angel_deg": {"min": 33}}})";
  const CliRun run = facetlab("stone show " + kDesign + " --tolerances " + path("tol.json"));
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_NE(run.out.find("tol.json: /proportions/crown_angel_deg: unknown proportion"),
            std::string::npos)
      << run.out;
}

}  // namespace
