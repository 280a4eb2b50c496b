#include "forward/cuts.h"

#include <gtest/gtest.h>

#include <set>
#include <string>
#include <vector>

#include "tests/forward/cut_test_support.h"

namespace facetlab::forward {
namespace {

using test::cut;
using test::error_of;
using test::expect_closed_solid;
using test::facet_named;
using test::glass;

// ---------------------------------------------------------------------------------------
// Catalogue and make_cut bookkeeping

TEST(CutsCatalogue, ListsEveryCutWithWellFormedParameters) {
  std::set<std::string> types;
  for (const CutInfo& info : cut_catalogue()) {
    types.insert(info.type);
    EXPECT_FALSE(info.description.empty()) << info.type;
    std::set<std::string> names;
    for (const CutParameterInfo& p : info.parameters) {
      EXPECT_TRUE(names.insert(p.name).second) << info.type << " repeats " << p.name;
      const auto ends_with = [&](const std::string& suffix) {
        return p.name.size() > suffix.size() &&
               p.name.compare(p.name.size() - suffix.size(), suffix.size(), suffix) == 0;
      };
      const bool unit_named =
          (ends_with("_deg") && p.unit == "deg") || (ends_with("_pct") && p.unit == "%") ||
          (ends_with("_mm") && p.unit == "mm") || (p.unit == "count" && p.range.whole_number);
      EXPECT_TRUE(unit_named) << info.type << "." << p.name << " [" << p.unit << "]";
      EXPECT_TRUE(p.range.contains(p.default_value)) << info.type << "." << p.name;
      EXPECT_FALSE(p.meaning.empty());
    }
  }
  EXPECT_EQ(types, (std::set<std::string>{"chaton", "round_brilliant", "square", "flat_square",
                                          "flat_circle", "prism"}));
  EXPECT_NE(find_cut("chaton"), nullptr);
  EXPECT_EQ(find_cut("emerald"), nullptr);
}

TEST(CutsCatalogue, MakeCutRecordsTheCompleteParameterMap) {
  for (const CutInfo& info : cut_catalogue()) {
    const Stone stone = cut(info.type);
    EXPECT_EQ(stone.name, info.type);
    ASSERT_TRUE(stone.cut.has_value());
    EXPECT_EQ(stone.cut->type, info.type);
    ASSERT_EQ(stone.cut->parameters.size(), info.parameters.size());
    for (const CutParameterInfo& p : info.parameters) {
      EXPECT_EQ(stone.cut->parameters.at(p.name), p.default_value) << p.name;
    }
    EXPECT_EQ(stone.material.name, "crown_glass");
    std::set<std::string> names;
    for (const Facet& f : stone.facets) {
      EXPECT_TRUE(names.insert(f.name).second) << info.type << " repeats facet " << f.name;
      EXPECT_FALSE(f.group.empty());
    }
  }
  // A given value replaces its default, the others stay.
  const Stone chaton = cut("chaton", {{"crown_angle_deg", 30.0}});
  EXPECT_EQ(chaton.cut->parameters.at("crown_angle_deg"), 30.0);
  EXPECT_EQ(chaton.cut->parameters.at("pavilion_angle_deg"), 43.0);
}

// Remaking a stone from its recorded parameters gives the same facets (stable names and
// numbers), which is what a file round trip and a fit rely on.
TEST(CutsCatalogue, RecordedParametersReproduceTheStone) {
  const Stone a = cut("round_brilliant", {{"culet_pct", 2.0}, {"girdle_thickness_pct", 3.0}});
  const Stone b = make_cut(a.cut->type, a.cut->parameters, a.material);
  ASSERT_EQ(a.facets.size(), b.facets.size());
  for (size_t i = 0; i < a.facets.size(); ++i) {
    EXPECT_EQ(a.facets[i].name, b.facets[i].name);
    EXPECT_TRUE(a.facets[i].normal_in_stone == b.facets[i].normal_in_stone);
    EXPECT_EQ(a.facets[i].distance_mm, b.facets[i].distance_mm);
  }
}

// The templated parameter formulas read the values by their catalogue index
// (forward/cuts/cut_values.h): every index names the parameter it stands for.
TEST(CutsCatalogue, ValueIndicesFollowTheCatalogueOrder) {
  const auto expect_names = [](const std::string& type, const std::vector<std::string>& names) {
    const CutInfo* info = find_cut(type);
    ASSERT_NE(info, nullptr) << type;
    ASSERT_EQ(info->parameters.size(), names.size()) << type;
    for (size_t i = 0; i < names.size(); ++i) EXPECT_EQ(info->parameters[i].name, names[i]);
  };
  using B = RoundBrilliantValue;
  std::vector<std::string> brilliant(B::kCount);
  brilliant[B::kGirdleDiameterMm] = "girdle_diameter_mm";
  brilliant[B::kCrownAngleDeg] = "crown_angle_deg";
  brilliant[B::kPavilionAngleDeg] = "pavilion_angle_deg";
  brilliant[B::kTablePct] = "table_pct";
  brilliant[B::kStarLengthPct] = "star_length_pct";
  brilliant[B::kLowerGirdlePct] = "lower_girdle_pct";
  brilliant[B::kGirdleThicknessPct] = "girdle_thickness_pct";
  brilliant[B::kGirdleFacets] = "girdle_facets";
  brilliant[B::kCuletPct] = "culet_pct";
  expect_names("round_brilliant", brilliant);
  using S = StepCutValue;
  std::vector<std::string> step(S::kCount);
  step[S::kCrownAngleDeg] = "crown_angle_deg";
  step[S::kPavilionAngleDeg] = "pavilion_angle_deg";
  step[S::kTablePct] = "table_pct";
  step[S::kGirdleThicknessPct] = "girdle_thickness_pct";
  step[S::kCuletPct] = "culet_pct";
  step[S::kSizeMm] = "girdle_diameter_mm";
  expect_names("chaton", step);
  step[S::kSizeMm] = "side_mm";
  expect_names("square", step);
  using F = FlatPlateValue;
  std::vector<std::string> plate(F::kCount);
  plate[F::kSizeMm] = "diameter_mm";
  plate[F::kThicknessMm] = "thickness_mm";
  plate[F::kSides] = "sides";
  expect_names("flat_circle", plate);
  plate.resize(F::kSides);
  plate[F::kSizeMm] = "side_mm";
  expect_names("flat_square", plate);
  std::vector<std::string> prism(PrismValue::kCount);
  prism[PrismValue::kLegMm] = "leg_mm";
  prism[PrismValue::kLengthMm] = "length_mm";
  expect_names("prism", prism);
  // A complete map in that order.
  const Stone chaton = cut("chaton", {{"table_pct", 47.0}});
  const std::vector<double> values =
      catalogue_order_values(*find_cut("chaton"), chaton.cut->parameters);
  EXPECT_EQ(values[S::kTablePct], 47.0);
  EXPECT_EQ(values[S::kCrownAngleDeg], 40.0);
}

// ---------------------------------------------------------------------------------------
// Facet counts, names and groups

TEST(CutsFacetCounts, EveryVariantHasTheDocumentedFacets) {
  // chaton: 1 table + 8 crown + 8 pavilion; +8 girdle; +1 culet.
  expect_closed_solid(cut("chaton"), 17, "chaton");
  expect_closed_solid(cut("chaton", {{"girdle_thickness_pct", 2.0}}), 25, "chaton girdle");
  expect_closed_solid(cut("chaton", {{"culet_pct", 5.0}}), 18, "chaton culet");
  expect_closed_solid(cut("chaton", {{"culet_pct", 5.0}, {"girdle_thickness_pct", 2.0}}), 26,
                      "chaton girdle culet");
  // brilliant: 1 + 8 + 8 + 16 + 8 + 16 = 57; +1 culet; +16 or +32 girdle facets.
  expect_closed_solid(cut("round_brilliant"), 57, "brilliant");
  expect_closed_solid(cut("round_brilliant", {{"culet_pct", 2.0}}), 58, "brilliant culet");
  expect_closed_solid(cut("round_brilliant", {{"girdle_thickness_pct", 3.0}}), 73,
                      "brilliant girdle 16");
  expect_closed_solid(
      cut("round_brilliant", {{"girdle_thickness_pct", 3.0}, {"girdle_facets", 32.0}}), 89,
      "brilliant girdle 32");
  expect_closed_solid(
      cut("round_brilliant",
          {{"girdle_thickness_pct", 3.0}, {"girdle_facets", 32.0}, {"culet_pct", 2.0}}),
      90, "brilliant girdle 32 culet");
  // square: 1 + 4 + 4; +4 girdle; +1 culet.
  expect_closed_solid(cut("square"), 9, "square");
  expect_closed_solid(cut("square", {{"girdle_thickness_pct", 5.0}}), 13, "square girdle");
  expect_closed_solid(cut("square", {{"culet_pct", 5.0}}), 10, "square culet");
  expect_closed_solid(cut("flat_square"), 6, "flat_square");
  expect_closed_solid(cut("flat_circle"), 66, "flat_circle 64");  // 2 + 64 sides
  expect_closed_solid(cut("flat_circle", {{"sides", 3.0}}), 5, "flat_circle 3");
  expect_closed_solid(cut("prism"), 5, "prism");
}

TEST(CutsFacetCounts, NamesAndGroupsAreStable) {
  const Stone chaton = cut("chaton", {{"girdle_thickness_pct", 2.0}, {"culet_pct", 3.0}});
  std::vector<std::string> expected = {"table"};
  for (const char* stem : {"crown", "girdle", "pavilion"}) {
    for (int k = 1; k <= 8; ++k) expected.push_back(std::string(stem) + "_" + std::to_string(k));
  }
  expected.push_back("culet");
  ASSERT_EQ(chaton.facets.size(), expected.size());
  for (size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(chaton.facets[i].name, expected[i]);
    const std::string stem = expected[i].substr(0, expected[i].find('_'));
    EXPECT_EQ(chaton.facets[i].group, stem);
  }
  const Stone brilliant = cut("round_brilliant");
  EXPECT_EQ(facet_named(brilliant, "bezel_8").group, "crown");
  EXPECT_EQ(facet_named(brilliant, "star_1").group, "crown");
  EXPECT_EQ(facet_named(brilliant, "upper_girdle_16").group, "crown");
  EXPECT_EQ(facet_named(brilliant, "pavilion_1").group, "pavilion");
  EXPECT_EQ(facet_named(brilliant, "lower_girdle_16").group, "pavilion");
  const Stone prism = cut("prism");
  for (const char* name : {"hypotenuse", "leg_a", "leg_b", "end_a", "end_b"}) {
    EXPECT_GE(prism.facet_index(name), 0) << name;
  }
}

// ---------------------------------------------------------------------------------------
// Bad parameters

TEST(CutsErrors, BadParametersThrowOneLineInputErrors) {
  EXPECT_EQ(error_of("chaton", {{"crown_angle_deg", 95.0}}),
            "cut chaton: parameter 'crown_angle_deg' = 95: must be in (0, 90)");
  EXPECT_EQ(error_of("chaton", {{"crown_angle_deg", 0.0}}),
            "cut chaton: parameter 'crown_angle_deg' = 0: must be in (0, 90)");
  EXPECT_EQ(error_of("chaton", {{"table_pct", 100.0}}),
            "cut chaton: parameter 'table_pct' = 100: must be in (0, 100)");
  EXPECT_EQ(error_of("chaton", {{"girdle_thickness_pct", -1.0}}),
            "cut chaton: parameter 'girdle_thickness_pct' = -1: must be in [0, 100]");
  EXPECT_EQ(error_of("chaton", {{"girdle_diameter_mm", std::nan("")}}),
            "cut chaton: parameter 'girdle_diameter_mm' = nan: must be in (0, 1000]");
  EXPECT_EQ(error_of("square", {{"side_mm", HUGE_VAL}}),
            "cut square: parameter 'side_mm' = inf: must be in (0, 1000]");
  EXPECT_EQ(error_of("flat_circle", {{"sides", 6.5}}),
            "cut flat_circle: parameter 'sides' = 6.5: must be a whole number in [3, 1024]");
  EXPECT_EQ(error_of("flat_circle", {{"sides", 2.0}}),
            "cut flat_circle: parameter 'sides' = 2: must be a whole number in [3, 1024]");
  EXPECT_EQ(error_of("prism", {{"leg_mm", -3.0}}),
            "cut prism: parameter 'leg_mm' = -3: must be in (0, 1000]");
  EXPECT_EQ(error_of("chaton", {{"crown_deg", 40.0}}),
            "cut chaton: parameter 'crown_deg': unknown; chaton has girdle_diameter_mm, "
            "crown_angle_deg, pavilion_angle_deg, table_pct, girdle_thickness_pct, culet_pct");
  EXPECT_EQ(error_of("emerald", {}),
            "cut: type 'emerald': unknown; known types: chaton, round_brilliant, square, "
            "flat_square, flat_circle, prism");
  Material bad = glass();
  bad.absorption.constant_per_mm = -1.0;
  EXPECT_EQ(error_of("prism", {}, bad),
            "cut prism: material: absorption_per_mm must be a finite number >= 0");
}

}  // namespace
}  // namespace facetlab::forward
