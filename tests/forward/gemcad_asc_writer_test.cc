// The GemCad .asc writer against the reader and against a real design: the tiers it writes
// for the trichecker are the designer's, and every stone reads back to the precision the
// writer prints (angles 1e-6 deg, indices 1e-6 of a tooth, distances 1e-8 girdle radius).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "forward/cuts.h"
#include "forward/gemcad_asc.h"
#include "forward/stone_geometry.h"
#include "forward/stone_summary.h"
#include "util/error.h"

namespace facetlab::forward {
namespace {

std::string trichecker_file_bytes() {
  std::ifstream in(std::string(FACETLAB_SOURCE_DIR) + "/testdata/trichecker12.asc",
                   std::ios::binary);
  std::ostringstream out;
  out << in.rdbuf();
  EXPECT_FALSE(out.str().empty()) << "trichecker12.asc not found";
  return out.str();
}

Stone read_asc(const std::string& text, double girdle_diameter_mm) {
  AscOptions options;
  options.girdle_diameter_mm = girdle_diameter_mm;
  return parse_gemcad_asc(text, "written.asc", options);
}

std::string write_asc(const Stone& stone, int gear = 96) {
  AscWriteOptions options;
  options.gear = gear;
  return format_gemcad_asc(stone, compute_geometry(stone.facets, "test"), "out.asc", options);
}

// A tier record as the test reads it, independently of the product's reader.
struct TierRecord {
  double angle_deg = 0.0, distance = 0.0;
  std::vector<double> indices;
  std::vector<std::string> names;  // "" where an index has no name
};

std::vector<TierRecord> tier_records(const std::string& text) {
  std::vector<TierRecord> tiers;
  std::istringstream lines(text);
  std::string line;
  while (std::getline(lines, line)) {
    std::istringstream tokens(line);
    std::string record;
    if (!(tokens >> record) || record != "a") continue;
    TierRecord tier;
    tokens >> tier.angle_deg >> tier.distance;
    std::string item;
    while (tokens >> item) {
      if (item == "n") {
        tokens >> tier.names.back();
      } else {
        tier.indices.push_back(std::stod(item));
        tier.names.emplace_back();
      }
    }
    tiers.push_back(tier);
  }
  return tiers;
}

// Every facet of `a` is in `b` under its name (a written file lists facets by tier, so the
// order may differ), its normal within normal_rad and its distance within distance_mm.
void expect_same_planes(const Stone& a, const Stone& b, double normal_rad, double distance_mm) {
  ASSERT_EQ(a.facets.size(), b.facets.size());
  for (const Facet& fa : a.facets) {
    const int found = b.facet_index(fa.name);
    ASSERT_GE(found, 0) << fa.name;
    const Facet& fb = b.facets[found];
    const double angle = std::atan2(fa.normal_in_stone.cross(fb.normal_in_stone).norm(),
                                    fa.normal_in_stone.dot(fb.normal_in_stone));
    EXPECT_LE(angle, normal_rad) << fa.name;
    EXPECT_NEAR(fa.distance_mm, fb.distance_mm, distance_mm) << fa.name;
  }
}

TEST(GemcadAscWriter, TricheckerTiersAreTheDesignersOwn) {
  const std::string original = trichecker_file_bytes();
  const std::string written = write_asc(read_asc(original, 10.0));
  const std::vector<TierRecord> want = tier_records(original);
  const std::vector<TierRecord> got = tier_records(written);
  ASSERT_EQ(got.size(), want.size());
  // GemCad distances are relative: one common factor between the two files.
  const double factor = got[0].distance / want[0].distance;
  for (size_t t = 0; t < want.size(); ++t) {
    EXPECT_NEAR(got[t].angle_deg, want[t].angle_deg, 1e-6) << "tier " << t;
    EXPECT_NEAR(got[t].distance, want[t].distance * factor, 2e-8) << "tier " << t;
    ASSERT_EQ(got[t].indices.size(), want[t].indices.size()) << "tier " << t;
    for (size_t k = 0; k < want[t].indices.size(); ++k) {
      EXPECT_NEAR(got[t].indices[k], want[t].indices[k], 1e-6) << "tier " << t << " #" << k;
    }
  }
  // Named indices keep their names; the others stay unnamed, as the designer left them.
  for (size_t t = 0; t < want.size(); ++t) EXPECT_EQ(got[t].names, want[t].names) << "tier " << t;
  EXPECT_NE(written.find("g 96 0.0\r\n"), std::string::npos);
  EXPECT_NE(written.find("I 1.72\r\n"), std::string::npos);
  EXPECT_NE(written.find("H PC 45.149  Round Trichecker-12\r\n"), std::string::npos);
}

TEST(GemcadAscWriter, TricheckerReadsBackWithinThePrintedPrecision) {
  const Stone stone = read_asc(trichecker_file_bytes(), 7.5);
  const Stone back = read_asc(write_asc(stone), 7.5);
  // Normals: angle 5e-7 deg and index 5e-7 tooth (1.9e-6 deg) rounding; distances 5e-9 of
  // the radius, plus the same again through the girdle scale the reader recomputes.
  expect_same_planes(stone, back, 4e-8, 2e-8 * 3.75);
  for (size_t i = 0; i < stone.facets.size(); ++i) {
    EXPECT_EQ(stone.facets[i].group, back.facets[i].group);
  }
  EXPECT_EQ(back.name, stone.name);
  EXPECT_DOUBLE_EQ(back.material.index_at(kSodiumDWavelengthNm), 1.72);
}

// A "fitted" brilliant: every facet turned and shifted off its CAD plane, so no azimuth is
// on the gear; fractional indices carry it.
Stone perturbed_brilliant() {
  Stone stone = make_cut("round_brilliant", {{"culet_pct", 2.0}, {"girdle_thickness_pct", 2.0}},
                         *named_material("crown_glass"));
  std::mt19937 random(7);
  std::normal_distribution<double> tilt_rad(0.0, 0.003), shift_mm(0.0, 0.005);
  for (Facet& facet : stone.facets) {
    const Eigen::Vector3d axis = Eigen::Vector3d::Random().normalized();
    facet.normal_in_stone =
        (Eigen::AngleAxisd(tilt_rad(random), axis) * facet.normal_in_stone).normalized();
    facet.distance_mm += shift_mm(random);
  }
  return stone;
}

TEST(GemcadAscWriter, OffGearFacetsRoundTripThroughFractionalIndices) {
  const Stone stone = perturbed_brilliant();
  const double diameter = girdle_diameter_mm(compute_geometry(stone.facets, "test"));
  const std::string written = write_asc(stone);
  int fractional = 0;
  for (const TierRecord& tier : tier_records(written)) {
    for (double index : tier.indices) fractional += index != std::round(index);
  }
  EXPECT_GE(fractional, static_cast<int>(stone.facets.size()) - 2);  // table, culet on +z/-z
  const Stone back = read_asc(written, diameter);
  expect_same_planes(stone, back, 4e-8, 2e-8 * diameter);
}

TEST(GemcadAscWriter, ChosenGearRoundTripsAndCuletIsNegative) {
  const Stone stone =
      make_cut("round_brilliant", {{"culet_pct", 3.0}}, *named_material("crown_glass"));
  const std::string written = write_asc(stone, 64);
  EXPECT_NE(written.find("g 64 0.0\r\n"), std::string::npos);
  const std::vector<TierRecord> tiers = tier_records(written);
  ASSERT_FALSE(tiers.empty());
  EXPECT_EQ(tiers.front().angle_deg, 0.0);  // the culet comes first, below the origin
  EXPECT_LT(tiers.front().distance, 0.0);
  const double diameter = girdle_diameter_mm(compute_geometry(stone.facets, "test"));
  const Stone back = read_asc(written, diameter);
  expect_same_planes(stone, back, 4e-8, 2e-8 * diameter);
  EXPECT_EQ(back.facets[back.facet_index("culet")].group, "culet");
  EXPECT_EQ(back.facets[back.facet_index("table")].group, "table");
}

TEST(GemcadAscWriter, TableBelowTheOriginIsRefused) {
  Stone stone = make_cut("chaton", {}, *named_material("crown_glass"));
  // Move the stone down until the table plane passes below the origin.
  const double table = stone.facets[stone.facet_index("table")].distance_mm;
  for (Facet& facet : stone.facets) facet.distance_mm -= facet.normal_in_stone.z() * (table + 0.1);
  try {
    write_asc(stone);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("out.asc: facet table: the table plane"),
              std::string::npos)
        << e.what();
  }
}

TEST(GemcadAscWriter, NamesBecomeSingleTokens) {
  Stone stone = make_cut("chaton", {}, *named_material("crown_glass"));
  stone.facets[0].name = "my table";
  const Stone back = read_asc(write_asc(stone), 5.0);
  EXPECT_GE(back.facet_index("my_table"), 0);
}

}  // namespace
}  // namespace facetlab::forward
