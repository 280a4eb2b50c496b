#include "forward/gemcad_asc.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <fstream>
#include <limits>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "forward/stone_geometry.h"
#include "util/error.h"

namespace facetlab::forward {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
const char* const kFile = "design.asc";

std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

std::string trichecker_bytes() {
  const std::string bytes =
      read_bytes(std::string(FACETLAB_SOURCE_DIR) + "/testdata/trichecker12.asc");
  EXPECT_FALSE(bytes.empty()) << "trichecker12.asc not found";
  return bytes;
}

Stone parse(const std::string& text, double girdle_diameter_mm = 10.0) {
  AscOptions options;
  options.girdle_diameter_mm = girdle_diameter_mm;
  return parse_gemcad_asc(text, kFile, options);
}

// The InputError message of parsing `text`, or "" if it parsed. Any other exception
// escapes and fails the test.
std::string error_of(const std::string& text) {
  try {
    parse(text);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

double girdle_diameter_mm(const Stone& stone) {
  const StoneGeometry geometry = compute_geometry(stone.facets, "test");
  double radius = 0.0;
  for (const auto& v : geometry.vertices_in_stone)
    radius = std::max(radius, std::hypot(v.x(), v.y()));
  return 2.0 * radius;
}

// Unit vector at `inclination_deg` from the +z axis (or -z for pavilion) and azimuth
// `azimuth_deg` counter-clockwise from +x: the facet normal of the task's formulas.
Eigen::Vector3d expected_normal(double inclination_deg, double azimuth_deg, bool pavilion) {
  const double a = inclination_deg * kDeg, phi = azimuth_deg * kDeg;
  return {std::sin(a) * std::cos(phi), std::sin(a) * std::sin(phi),
          (pavilion ? -1.0 : 1.0) * std::cos(a)};
}

// True if the map sends every facet plane onto some plane of the stone (brute force).
template <typename Map>
bool maps_facets_to_themselves(const Stone& stone, Map map) {
  for (const Facet& f : stone.facets) {
    const Eigen::Vector3d image = map(f.normal_in_stone);
    bool found = false;
    for (const Facet& g : stone.facets) {
      found = found || ((image - g.normal_in_stone).norm() < 1e-12 &&
                        std::abs(f.distance_mm - g.distance_mm) < 1e-12 * f.distance_mm);
    }
    if (!found) return false;
  }
  return true;
}

void expect_same_stone(const Stone& a, const Stone& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.material.refractive_index.constant, b.material.refractive_index.constant);
  ASSERT_EQ(a.facets.size(), b.facets.size());
  for (size_t i = 0; i < a.facets.size(); ++i) {
    EXPECT_EQ(a.facets[i].name, b.facets[i].name);
    EXPECT_EQ(a.facets[i].group, b.facets[i].group);
    EXPECT_EQ(a.facets[i].normal_in_stone, b.facets[i].normal_in_stone) << a.facets[i].name;
    EXPECT_EQ(a.facets[i].distance_mm, b.facets[i].distance_mm) << a.facets[i].name;
  }
}

// ---------------------------------------------------------------------------------------
// The real design. Its tiers, transcribed from trichecker12.asc: angle, indices.

struct ExpectedTier {
  double angle_deg;
  std::vector<int> indices;
  const char* group;
};

const std::vector<ExpectedTier>& trichecker_tiers() {
  static const std::vector<ExpectedTier> tiers = {
      {-41.0, {92, 84, 76, 68, 60, 52, 44, 36, 28, 20, 12, 4}, "pavilion"},
      {-90.0, {92, 84, 76, 68, 60, 52, 44, 36, 28, 20, 12, 4}, "girdle"},
      {29.73, {4, 12, 20, 28, 36, 44, 52, 60, 68, 76, 84, 92}, "crown"},
      {25.0, {96, 16, 32, 48, 64, 80}, "crown"},
      {10.0, {96, 16, 32, 48, 64, 80}, "crown"},
  };
  return tiers;
}

TEST(GemcadAscTrichecker, FacetCountsAndGroupsPerTier) {
  const Stone stone = parse(trichecker_bytes());
  ASSERT_EQ(stone.facets.size(), 48u);  // 12 + 12 + 12 + 6 + 6
  size_t k = 0;
  for (const ExpectedTier& tier : trichecker_tiers()) {
    for (size_t j = 0; j < tier.indices.size(); ++j, ++k) {
      EXPECT_EQ(stone.facets[k].group, tier.group) << stone.facets[k].name;
    }
  }
  // The file names the first index of each tier ("92 n 1", "96 n B", ...).
  EXPECT_EQ(stone.facets[0].name, "1");
  EXPECT_EQ(stone.facets[12].name, "2");
  EXPECT_EQ(stone.facets[24].name, "A");
  EXPECT_EQ(stone.facets[36].name, "B");
  EXPECT_EQ(stone.facets[42].name, "C");
  EXPECT_EQ(stone.facets[1].name, "pavilion_a41.00_i84");
  EXPECT_EQ(stone.facets[47].name, "crown_a10.00_i80");
}

TEST(GemcadAscTrichecker, NormalsLeanByTheTierAngleAtTheGemcadAzimuth) {
  const Stone stone = parse(trichecker_bytes());
  ASSERT_EQ(stone.facets.size(), 48u);
  size_t k = 0;
  for (const ExpectedTier& tier : trichecker_tiers()) {
    for (int index : tier.indices) {
      const Facet& f = stone.facets[k++];
      const Eigen::Vector3d& n = f.normal_in_stone;
      // Angle of the normal from the axis on its side (+z crown, -z pavilion).
      const double from_axis =
          std::atan2(std::hypot(n.x(), n.y()), tier.angle_deg < 0 ? -n.z() : n.z());
      EXPECT_NEAR(from_axis, std::abs(tier.angle_deg) * kDeg, 1e-12) << f.name;
      // g 96 0.0: azimuth = -90 deg + index * 360 / 96 (GemCad manual: location at the
      // bottom of the Top View, positive gear counter-clockwise).
      const double azimuth_deg = -90.0 + index * 360.0 / 96.0;
      const bool girdle = std::abs(tier.angle_deg) == 90.0;
      const Eigen::Vector3d want =
          girdle ? Eigen::Vector3d(std::cos(azimuth_deg * kDeg), std::sin(azimuth_deg * kDeg), 0.0)
                 : expected_normal(std::abs(tier.angle_deg), azimuth_deg, tier.angle_deg < 0);
      EXPECT_LT((n - want).norm(), 1e-14) << f.name;
    }
  }
}

TEST(GemcadAscTrichecker, SixFoldWithMirrorButNotTwelveFold) {
  const Stone stone = parse(trichecker_bytes());
  // "y 6 y": 6-fold rotation about z and a mirror. With index 0 on the -y axis the mirror
  // plane is x = 0 (index i and -i are mirror images).
  const Eigen::AngleAxisd sixth(kPi / 3.0, Eigen::Vector3d::UnitZ());
  EXPECT_TRUE(maps_facets_to_themselves(
      stone, [&](const Eigen::Vector3d& n) -> Eigen::Vector3d { return sixth * n; }));
  EXPECT_TRUE(maps_facets_to_themselves(stone, [](const Eigen::Vector3d& n) -> Eigen::Vector3d {
    return {-n.x(), n.y(), n.z()};
  }));
  // The 6 + 6 crown tiers (every 16 indices) break 12-fold symmetry: a 30 deg turn must
  // fail, so the check above can fail too.
  const Eigen::AngleAxisd twelfth(kPi / 6.0, Eigen::Vector3d::UnitZ());
  EXPECT_FALSE(maps_facets_to_themselves(
      stone, [&](const Eigen::Vector3d& n) -> Eigen::Vector3d { return twelfth * n; }));
}

TEST(GemcadAscTrichecker, GirdleDiameterIsTheRequestedOne) {
  for (double diameter : {10.0, 7.25, 0.5, 250.0}) {
    const Stone stone = parse(trichecker_bytes(), diameter);
    EXPECT_NEAR(girdle_diameter_mm(stone), diameter, 1e-9 * diameter);
  }
}

TEST(GemcadAscTrichecker, UnitNormalsEveryFacetBoundsTheSolid) {
  const Stone stone = parse(trichecker_bytes());
  for (const Facet& f : stone.facets) EXPECT_NEAR(f.normal_in_stone.norm(), 1.0, 1e-15) << f.name;
  const StoneGeometry geometry = compute_geometry(stone.facets, "test");
  EXPECT_TRUE(geometry.redundant_facets.empty());  // a real design: every facet is cut
  EXPECT_GT(geometry.volume_mm3, 0.0);
  EXPECT_EQ(geometry.euler_characteristic(), 2);  // a closed convex polyhedron
  std::set<std::string> names;
  for (const Facet& f : stone.facets) names.insert(f.name);
  EXPECT_EQ(names.size(), stone.facets.size());
}

TEST(GemcadAscTrichecker, HeaderMaterialAndNoCut) {
  const Stone stone = parse(trichecker_bytes());
  EXPECT_EQ(stone.name, "PC 45.149  Round Trichecker-12");  // first H line, as written
  EXPECT_EQ(stone.material.name, "");
  EXPECT_EQ(stone.material.refractive_index.kind, RefractiveIndexModel::Kind::kConstant);
  EXPECT_EQ(stone.material.refractive_index.constant, 1.72);  // "I 1.72"
  EXPECT_TRUE(stone.material.absorption.is_clear());
  EXPECT_EQ(stone.material.absorption.constant_per_mm, 0.0);
  EXPECT_FALSE(stone.cut.has_value());
  EXPECT_FALSE(stone.edges.has_value());
}

TEST(GemcadAscTrichecker, CrlfAndLoneCrLineEndsGiveTheSameStone) {
  const std::string lf = trichecker_bytes();
  ASSERT_EQ(lf.find('\r'), std::string::npos);
  std::string crlf, cr;
  for (char c : lf) {
    crlf += c == '\n' ? std::string("\r\n") : std::string(1, c);
    cr += c == '\n' ? '\r' : c;
  }
  const Stone reference = parse(lf);
  expect_same_stone(parse(crlf), reference);
  expect_same_stone(parse(cr), reference);
}

// ---------------------------------------------------------------------------------------
// Small designs written here.

// A cube [-1,1]^3 in GemCad terms: girdle facets at 4 indices, table, culet.
const char* const kCube =
    "GemCad 5.0\n"
    "g 96 0.0\n"
    "a 90.000000 1.0 0 24 48 72\n"
    "a 0.000000 1.0 96 n T\n"
    "a 0.000000 -1.0 96\n";

TEST(GemcadAscDesign, CubeGroupsNormalsAndScale) {
  const Stone stone = parse(kCube, 10.0);
  ASSERT_EQ(stone.facets.size(), 6u);
  // Cube of half-side 1: corners at radius sqrt(2), girdle diameter 2 sqrt(2); scaled to
  // 10 mm every plane distance becomes 10 / (2 sqrt 2) = 5 / sqrt(2).
  for (const Facet& f : stone.facets)
    EXPECT_NEAR(f.distance_mm, 5.0 / std::sqrt(2.0), 1e-12) << f.name;
  // Index 0 (the location) points to -y, index 24 (a quarter turn of a positive gear)
  // counter-clockwise to +x, then +y, -x.
  const Eigen::Vector3d want[] = {-Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitX(),
                                  Eigen::Vector3d::UnitY(), -Eigen::Vector3d::UnitX()};
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(stone.facets[i].group, "girdle");
    EXPECT_LT((stone.facets[i].normal_in_stone - want[i]).norm(), 1e-14) << i;
  }
  EXPECT_EQ(stone.facets[4].group, "table");
  EXPECT_EQ(stone.facets[4].name, "T");
  EXPECT_EQ(stone.facets[4].normal_in_stone, Eigen::Vector3d::UnitZ());
  EXPECT_EQ(stone.facets[5].group, "culet");
  EXPECT_EQ(stone.facets[5].name, "culet_a0.00_i96");
  EXPECT_EQ(stone.facets[5].normal_in_stone, -Eigen::Vector3d::UnitZ());
  EXPECT_EQ(stone.facets[0].name, "girdle_a90.00_i0");
  // No I record: GemCad's default 1.54. No H record: no name.
  EXPECT_EQ(stone.material.refractive_index.constant, 1.54);
  EXPECT_EQ(stone.name, "");
}

TEST(GemcadAscDesign, GirdleAtMinus90IsTheSameGirdle) {
  std::string minus = kCube;
  minus.replace(minus.find("a 90."), 5, "a -90.");
  expect_same_stone(parse(minus), parse(kCube));
}

TEST(GemcadAscDesign, FractionalIndicesTurnByTheirFraction) {
  const Stone half = parse(
      "g 4 0\n"
      "a -45 1 0.5 1.5 2.5 3.5\n"
      "a 45 1 0.5 1.5 2.5 3.5\n");
  ASSERT_EQ(half.facets.size(), 8u);
  // Index 0.5 of a 4-tooth gear: 1/8 turn, azimuth -90 + 45 = -45 deg.
  EXPECT_LT((half.facets[0].normal_in_stone - expected_normal(45, -45, true)).norm(), 1e-14);
  EXPECT_LT((half.facets[5].normal_in_stone - expected_normal(45, -45 + 90, false)).norm(), 1e-14);
  EXPECT_EQ(half.facets[1].name, "pavilion_a45.00_i1.5");
  // The same facets on an 8-tooth gear at whole indices.
  const Stone whole = parse(
      "g 8 0\n"
      "a -45 1 1 3 5 7\n"
      "a 45 1 1 3 5 7\n");
  ASSERT_EQ(whole.facets.size(), 8u);
  for (size_t i = 0; i < 8; ++i) {
    EXPECT_LT((half.facets[i].normal_in_stone - whole.facets[i].normal_in_stone).norm(), 1e-14)
        << i;
    EXPECT_NEAR(half.facets[i].distance_mm, whole.facets[i].distance_mm, 1e-12) << i;
  }
}

TEST(GemcadAscDesign, NegativeGearGivesMirrorImageAzimuths) {
  const std::string tiers =
      "a -42 1 0 10 30 50 70\n"
      "a 38 1 0 10 30 50 70\n"
      "a 90 1.2 5 20 40 60 85\n";
  const Stone counter_clockwise = parse("g 96 0\n" + tiers);
  const Stone clockwise = parse("g -96 0\n" + tiers);
  ASSERT_EQ(counter_clockwise.facets.size(), 15u);
  ASSERT_EQ(clockwise.facets.size(), 15u);
  // azimuth -90 + t against -90 - t: mirror images in the plane x = 0.
  for (size_t i = 0; i < 15; ++i) {
    const Eigen::Vector3d& a = counter_clockwise.facets[i].normal_in_stone;
    const Eigen::Vector3d mirrored(-a.x(), a.y(), a.z());
    EXPECT_LT((clockwise.facets[i].normal_in_stone - mirrored).norm(), 1e-14) << i;
    EXPECT_NEAR(clockwise.facets[i].distance_mm, counter_clockwise.facets[i].distance_mm, 1e-12);
  }
  // And not the same: index 10 is off the mirror plane.
  EXPECT_GT(
      (clockwise.facets[1].normal_in_stone - counter_clockwise.facets[1].normal_in_stone).norm(),
      0.1);
}

TEST(GemcadAscDesign, LocationShiftsTheIndexOrigin) {
  // g -96 48 (GemCad for Windows' default): index 48 at the bottom (-y), index 96 at the
  // top (+y), index 72 a quarter turn clockwise from the bottom (-x).
  const Stone stone = parse(
      "g -96 48.0\n"
      "a 90 1 48 72 96 24\n"
      "a 0 1 96\n"
      "a 0 -1 96\n");
  const Eigen::Vector3d want[] = {-Eigen::Vector3d::UnitY(), -Eigen::Vector3d::UnitX(),
                                  Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitX()};
  for (int i = 0; i < 4; ++i)
    EXPECT_LT((stone.facets[i].normal_in_stone - want[i]).norm(), 1e-14) << i;
}

TEST(GemcadAscDesign, ContinuationLinesExtendTheTier) {
  const Stone one_line = parse(
      "g 96 0\n"
      "a -45 1 0 24 n P 48 72 G Meet at the culet\n"
      "a 45 1 0 24 48 72 n C\n");
  const Stone continued = parse(
      "g 96 0\n"
      "a -45 1 0\n"
      " 24\n"
      "n P 48\n"
      "72\n"
      "   G Meet at the culet\n"
      "a 45 1 0 24 48\n"
      "\t72\n"
      " n C\n");
  expect_same_stone(continued, one_line);
  ASSERT_EQ(one_line.facets.size(), 8u);
  EXPECT_EQ(one_line.facets[1].name, "P");
  EXPECT_EQ(one_line.facets[7].name, "C");
}

TEST(GemcadAscDesign, NameCalledGAndNegativeIndices) {
  // A real file names a girdle tier "G" ("93 n G 87 ..."); GemCad also writes -96 for 96.
  const Stone stone = parse(
      "g 96 0\n"
      "a -90 1 -96 n G 24 48 72\n"
      "a 0 1 0\n"
      "a 0 -1 0\n");
  ASSERT_EQ(stone.facets.size(), 6u);
  EXPECT_EQ(stone.facets[0].name, "G");
  EXPECT_LT((stone.facets[0].normal_in_stone + Eigen::Vector3d::UnitY()).norm(), 1e-14);
}

TEST(GemcadAscDesign, DuplicateNamesGetSuffixes) {
  const Stone stone = parse(
      "g 96 0\n"
      "a -45 1 0 n A 24 n A 48 72\n"
      "a 45 1 0 24 n A_2 48 72 72\n");
  ASSERT_EQ(stone.facets.size(), 9u);
  EXPECT_EQ(stone.facets[0].name, "A");
  EXPECT_EQ(stone.facets[1].name, "A_2");
  EXPECT_EQ(stone.facets[5].name, "A_2_2");  // the file's own "A_2" came second
  EXPECT_EQ(stone.facets[7].name, "crown_a45.00_i72");
  EXPECT_EQ(stone.facets[8].name, "crown_a45.00_i72_2");
  std::set<std::string> names;
  for (const Facet& f : stone.facets) names.insert(f.name);
  EXPECT_EQ(names.size(), stone.facets.size());
}

TEST(GemcadAscDesign, Windows1252BytesBecomeUtf8) {
  const Stone stone = parse(
      "g 96 0\n"
      "H Caf\xE9 \x80 design\n"
      "H second header\n"
      "a -45 1 0 n \xE9t 24 48 72\n"
      "a 45 1 0 24 48 72\n");
  EXPECT_EQ(stone.name, "Caf\xC3\xA9 \xE2\x82\xAC design");  // U+00E9, U+20AC
  EXPECT_EQ(stone.facets[0].name, "\xC3\xA9t");
}

TEST(GemcadAscDesign, Utf8FileStaysUtf8) {
  const Stone stone = parse(
      "\xEF\xBB\xBFGemCad 5.0\n"
      "g 96 0\n"
      "H Caf\xC3\xA9\n"
      "a -45 1 0 24 48 72\n"
      "a 45 1 0 24 48 72\n");
  EXPECT_EQ(stone.name, "Caf\xC3\xA9");
}

TEST(GemcadAscDesign, UnitNormals) {
  const Stone stone = parse(
      "g 96 0.0\n"
      "a -41.3 0.9 1.5 13 25.25 37 49 61 73 85\n"
      "a -90 1.1 1.5 13 25.25 37 49 61 73 85\n"
      "a 33.7 0.8 7 19 31 43 55 67 79 91\n"
      "a 0 0.5 0\n");
  for (const Facet& f : stone.facets) EXPECT_NEAR(f.normal_in_stone.norm(), 1.0, 1e-15) << f.name;
}

// ---------------------------------------------------------------------------------------
// Bad input: an InputError naming the file and the line, never a crash.

void expect_located_error(const std::string& text, const std::string& line = "line") {
  const std::string message = error_of(text);
  EXPECT_NE(message.find(kFile), std::string::npos)
      << "no error or no file in: '" << message << "'";
  EXPECT_NE(message.find(line), std::string::npos) << "no '" << line << "' in: '" << message << "'";
}

TEST(GemcadAscErrors, MissingGearRecord) {
  expect_located_error("GemCad 5.0\na -45 1 0 24 48 72\na 45 1 0 24 48 72\n", "line 2");
}

TEST(GemcadAscErrors, MalformedNumbers) {
  expect_located_error("g 96 0\nH x\na -45 abc 0 24 48 72\n", "line 3");
  expect_located_error("g 96 0\r\nH x\r\na -45 abc 0 24 48 72\r\n", "line 3");  // CRLF counts once
  expect_located_error("g 96 0\na -45 1 0 24 4x8 72\n", "line 2");
  expect_located_error("g 96 0\na -45 1 0 24 48 72\n 1..2\n", "line 3");
  expect_located_error("g 96 0\na -45 1 0 24 +-48 72\n", "line 2");
  expect_located_error("g 9x6 0\na -45 1 0 24 48 72\n", "line 1");
  expect_located_error("g 96 0\nI 1,54\n", "line 2");
  expect_located_error("g 96\n", "line 1");
  expect_located_error("g 96 0\ny six y\n", "line 2");
  expect_located_error("g 96 0\ny 6 maybe\n", "line 2");
}

TEST(GemcadAscErrors, NanAndInfinity) {
  expect_located_error("g 96 0\na nan 1 0 24 48 72\n", "line 2");
  expect_located_error("g 96 0\na -45 inf 0 24 48 72\n", "line 2");
  expect_located_error("g 96 0\na -45 1 0 24 -infinity 72\n", "line 2");
  expect_located_error("g 96 0\na -45 1 0 24 1e999 72\n", "line 2");
  expect_located_error("g 96 nan\na -45 1 0 24 48 72\n", "line 1");
  expect_located_error("g 96 0\nI inf\na -45 1 0 24 48 72\n", "line 2");
}

TEST(GemcadAscErrors, BadValues) {
  expect_located_error("g 0 0\na -45 1 0 24 48 72\n", "line 1");
  expect_located_error("g 96.5 0\na -45 1 0 24 48 72\n", "line 1");
  expect_located_error("g 96 0\ng 96 0\n", "line 2");
  expect_located_error("g 96 0\na 120 1 0 24 48 72\n", "line 2");
  expect_located_error("g 96 0\nI 0.9\n", "line 2");
  expect_located_error("g 96 0\ny 0 y\n", "line 2");
  expect_located_error("g 96 -1e308\na -45 1 0 24\n 48 1.7e308\n", "line 3");
}

TEST(GemcadAscErrors, TierWithoutIndices) {
  expect_located_error("g 96 0\na -45 1\na 45 1 0 24 48 72\n", "line 2");
  expect_located_error("g 96 0\na -45 1 G Meet the girdle\n", "line 2");
  expect_located_error("g 96 0\na -45\n", "line 2");
}

TEST(GemcadAscErrors, BadNames) {
  expect_located_error("g 96 0\na -45 1 n A 0 24\n", "line 2");   // name before any index
  expect_located_error("g 96 0\na -45 1 0 24 n\n", "line 2");     // name missing
  expect_located_error("g 96 0\na -45 1 0 n A n B\n", "line 2");  // two names
}

TEST(GemcadAscErrors, EmptyFile) {
  expect_located_error("", "line 1");
  expect_located_error("\n\r\n  \t \n", "line 1");
}

TEST(GemcadAscErrors, HeadersButNoTiers) {
  expect_located_error("GemCad 5.0\ng 96 0\nH nothing cut\n", "line 3");
}

TEST(GemcadAscErrors, UnknownRecordAndStrayContinuation) {
  expect_located_error("g 96 0\nQ 1 2 3\n", "line 2");
  expect_located_error("g 96 0\nb -45 1 0 24 48 72\n", "line 2");
  expect_located_error("12 24 36\ng 96 0\n", "line 1");
  expect_located_error("g 96 0\nH header\n n A\n", "line 3");  // not after a tier
  // A long stray token is cut short: the message stays one short line.
  const std::string message = error_of("g 96 0\nQ" + std::string(100000, 'x') + "\n");
  EXPECT_NE(message.find("line 2"), std::string::npos);
  EXPECT_LT(message.size(), 200u);
}

TEST(GemcadAscErrors, BinaryGarbage) {
  using namespace std::string_literals;  // the literals hold NUL bytes
  expect_located_error("\x89PNG\r\n\x1a\n\0\0\0\rIHDR"s, "line 1");
  expect_located_error("GemCad 5.0\ng 96 0\na -45 1 0\0 24\n"s, "line 3");
  std::mt19937 random(12345);
  std::uniform_int_distribution<int> byte(0, 255);
  for (int trial = 0; trial < 200; ++trial) {
    std::string garbage(1 + trial * 3, '\0');
    for (char& c : garbage) c = static_cast<char>(byte(random));
    const std::string message = error_of(garbage);
    EXPECT_NE(message.find(kFile), std::string::npos) << trial;
    EXPECT_NE(message.find("line "), std::string::npos) << trial << ": " << message;
  }
}

TEST(GemcadAscErrors, NotASolidNamesTheFile) {
  // Crown facets only: nothing closes the stone below (compute_geometry's error).
  const std::string message = error_of("g 96 0\na 45 1 0 24 48 72\n");
  EXPECT_NE(message.find(kFile), std::string::npos) << message;
}

TEST(GemcadAscErrors, BadGirdleDiameterOption) {
  for (double diameter : {0.0, -3.0, std::numeric_limits<double>::quiet_NaN(),
                          std::numeric_limits<double>::infinity()}) {
    EXPECT_THROW(parse(kCube, diameter), InputError) << diameter;
  }
}

}  // namespace
}  // namespace facetlab::forward
