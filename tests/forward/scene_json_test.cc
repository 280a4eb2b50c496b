#include "forward/scene_json.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include "util/error.h"
#include "util/json_access.h"

namespace facetlab::forward {
namespace {

using nlohmann::json;

constexpr double kPi = 3.14159265358979323846;

// Sets every key, with values that differ from the defaults, so that a key that is not
// read shows up as a default.
const char* const kFullScene = R"({
  "format": "facetlab.scene/1",
  "beams": [
    {"direction": [0, 0, -1], "center": [0.5, -0.25, 10], "radius_mm": 3,
     "stokes": [0.001, 0.0002, -0.0003, 0.0004], "wavelength_nm": 632.8, "s_axis": [0, 1, 0]},
    {"direction": [0, 0, -2], "polygon": [[0, 0, 5], [1.5, 0, 5], [0, 1.5, 5]],
     "stokes": [1, 0, 0, 1]}
  ],
  "screen": {"type": "plane", "point": [0, 0, 100], "normal": [0, 0, -1], "hole_radius_mm": 2},
  "limits": {"max_depth": 12, "min_flux_rel": 1e-5, "min_flux_w": 1e-12, "max_beams": 5000},
  "stone_pose": {"R": [[0, -1, 0], [1, 0, 0], [0, 0, 1]], "t": [0.1, 0.2, 0.3]},
  "model": {"polarisation": false, "edges": "narrow_facets", "circle_sides": 17}
})";

json full_scene() {
  return json::parse(kFullScene);
}

// The message of the InputError that reading `document` (as text) throws, or "" if none.
std::string error_of(const json& document) {
  try {
    parse_scene_json(document.dump(), "bad.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

json with(json document, const std::string& pointer, const json& value) {
  document[json::json_pointer(pointer)] = value;
  return document;
}

json without(json document, const std::string& pointer) {
  const json::json_pointer where(pointer);
  document[where.parent_pointer()].erase(where.back());
  return document;
}

void expect_error(const json& document, const std::string& pointer, const std::string& problem) {
  SCOPED_TRACE(pointer + " " + problem);
  const std::string message = error_of(document);
  EXPECT_EQ(message.rfind("bad.json: " + pointer + ": ", 0), 0u) << "message: " << message;
  EXPECT_NE(message.find(problem), std::string::npos) << "message: " << message;
  EXPECT_EQ(message.find('\n'), std::string::npos) << "message: " << message;
}

void expect_ok(const json& document) {
  EXPECT_EQ(error_of(document), "") << document.dump();
}

TEST(SceneJson, ReadsEveryKey) {
  const Scene scene = parse_scene_json(kFullScene, "full.json");
  ASSERT_EQ(scene.beams.size(), 2u);
  const SceneBeam& disc = scene.beams[0];
  EXPECT_EQ(disc.direction_in_rig, Eigen::Vector3d(0, 0, -1));
  EXPECT_EQ(disc.center_in_rig, Eigen::Vector3d(0.5, -0.25, 10));
  EXPECT_EQ(disc.radius_mm, 3.0);
  EXPECT_TRUE(disc.polygon_in_rig.empty());
  EXPECT_EQ(disc.stokes_w_per_mm2, Eigen::Vector4d(0.001, 0.0002, -0.0003, 0.0004));
  EXPECT_EQ(disc.wavelength_nm, 632.8);
  ASSERT_TRUE(disc.s_axis_in_rig.has_value());
  EXPECT_EQ(*disc.s_axis_in_rig, Eigen::Vector3d(0, 1, 0));

  const SceneBeam& triangle = scene.beams[1];
  EXPECT_EQ(triangle.direction_in_rig, Eigen::Vector3d(0, 0, -1));  // [0, 0, -2] normalised
  ASSERT_EQ(triangle.polygon_in_rig.size(), 3u);
  EXPECT_EQ(triangle.polygon_in_rig[1], Eigen::Vector3d(1.5, 0, 5));
  // No centre given: the area centroid of the triangle, the mean of its vertices (0.5, 0.5, 5).
  EXPECT_NEAR((triangle.center_in_rig - Eigen::Vector3d(0.5, 0.5, 5)).norm(), 0.0, 1e-15);
  EXPECT_EQ(triangle.stokes_w_per_mm2, Eigen::Vector4d(1, 0, 0, 1));
  EXPECT_EQ(triangle.wavelength_nm, 589.3);  // the default
  EXPECT_FALSE(triangle.s_axis_in_rig.has_value());

  EXPECT_EQ(scene.screen.kind, Screen::Kind::kPlane);
  EXPECT_EQ(scene.screen.point_in_rig, Eigen::Vector3d(0, 0, 100));
  EXPECT_EQ(scene.screen.normal_in_rig, Eigen::Vector3d(0, 0, -1));
  EXPECT_EQ(scene.screen.hole_radius_mm, 2.0);
  EXPECT_EQ(scene.limits.max_depth, 12);
  EXPECT_EQ(scene.limits.min_flux_rel, 1e-5);
  EXPECT_EQ(scene.limits.min_flux_w, 1e-12);
  EXPECT_EQ(scene.limits.max_beams, 5000);
  Eigen::Matrix3d r;
  r << 0, -1, 0, 1, 0, 0, 0, 0, 1;  // rows as written
  EXPECT_EQ(scene.stone_pose.rig_from_stone_rotation, r);
  EXPECT_EQ(scene.stone_pose.rig_from_stone_translation_mm, Eigen::Vector3d(0.1, 0.2, 0.3));
  EXPECT_FALSE(scene.model.polarisation);
  EXPECT_EQ(scene.model.edges, EdgeModel::kNarrowFacets);
  EXPECT_EQ(scene.model.circle_sides, 17);
}

TEST(SceneJson, SphereAndFarScreensAndOptionalKeys) {
  json document =
      with(full_scene(), "/screen", {{"type", "sphere"}, {"center", {1, 2, 3}}, {"radius_mm", 80}});
  document = without(without(without(document, "/stone_pose"), "/model"), "/limits/max_beams");
  document = without(document, "/limits/min_flux_w");
  const Scene sphere = scene_from_json(document, "sphere.json");
  EXPECT_EQ(sphere.screen.kind, Screen::Kind::kSphere);
  EXPECT_EQ(sphere.screen.center_in_rig, Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(sphere.screen.radius_mm, 80.0);
  EXPECT_EQ(sphere.screen.hole_radius_mm, 0.0);
  // Omitted keys keep the defaults of scene.h.
  const Scene defaults;
  EXPECT_EQ(sphere.stone_pose.rig_from_stone_rotation, Eigen::Matrix3d::Identity());
  EXPECT_EQ(sphere.stone_pose.rig_from_stone_translation_mm, Eigen::Vector3d::Zero());
  EXPECT_EQ(sphere.model.polarisation, defaults.model.polarisation);
  EXPECT_EQ(sphere.model.edges, EdgeModel::kOff);
  EXPECT_EQ(sphere.model.circle_sides, defaults.model.circle_sides);
  EXPECT_EQ(sphere.limits.max_beams, defaults.limits.max_beams);
  EXPECT_EQ(sphere.limits.min_flux_w, 0.0);

  const Scene far = scene_from_json(with(full_scene(), "/screen", {{"type", "far"}}), "far.json");
  EXPECT_EQ(far.screen.kind, Screen::Kind::kFar);
  for (const char* name : {"off", "analytic", "sampled", "narrow_facets"}) {
    const Scene s = scene_from_json(with(full_scene(), "/model/edges", name), "edges.json");
    EXPECT_STREQ(edge_model_name(s.model.edges), name);
  }
}

TEST(SceneJson, MissingOrMalformedStructure) {
  expect_error(without(full_scene(), "/beams"), "/", "missing key 'beams'");
  expect_error(with(full_scene(), "/beams", json::array()), "/beams", "no beams");
  expect_error(with(full_scene(), "/beams", json::object()), "/beams", "expected an array");
  expect_error(without(full_scene(), "/screen"), "/", "missing key 'screen'");
  expect_error(without(full_scene(), "/limits"), "/", "missing key 'limits'");
  expect_error(without(full_scene(), "/limits/max_depth"), "/limits", "missing key 'max_depth'");
  expect_error(with(full_scene(), "/format", "facetlab.stone/1"), "/format",
               "expected \"facetlab.scene/1\"");
  expect_error(without(full_scene(), "/beams/0/center"), "/beams/0", "missing key 'center'");
  expect_error(without(full_scene(), "/beams/0/stokes"), "/beams/0", "missing key 'stokes'");
  expect_error(without(full_scene(), "/beams/0/radius_mm"), "/beams/0",
               "needs exactly one of radius_mm");
  expect_error(with(full_scene(), "/beams/1/radius_mm", 1), "/beams/1",
               "needs exactly one of radius_mm");
}

TEST(SceneJson, BadBeamValues) {
  expect_error(with(full_scene(), "/beams/0/direction", {0, 0, 0}), "/beams/0/direction",
               "zero length");
  expect_error(with(full_scene(), "/beams/0/direction", {0, 0}), "/beams/0/direction", "3 numbers");
  expect_error(with(full_scene(), "/beams/0/radius_mm", -1), "/beams/0/radius_mm",
               "must be positive");
  expect_error(with(full_scene(), "/beams/0/radius_mm", 0), "/beams/0/radius_mm",
               "must be positive");
  expect_error(with(full_scene(), "/beams/0/stokes", {0, 0, 0, 0}), "/beams/0/stokes/0", "S0");
  expect_error(with(full_scene(), "/beams/0/stokes", {-1, 0, 0, 0}), "/beams/0/stokes/0", "S0");
  expect_error(with(full_scene(), "/beams/0/stokes", {1, 0, 0}), "/beams/0/stokes", "4 numbers");
  // |(0.6, 0.6, 0.6)| = 1.039 > S0 = 1.
  expect_error(with(full_scene(), "/beams/0/stokes", {1, 0.6, 0.6, 0.6}), "/beams/0/stokes",
               "degree of polarisation");
  // The tolerance is 1e-12 relative: 1 + 1e-9 is rejected, fully polarised light accepted.
  expect_error(with(full_scene(), "/beams/0/stokes", {1e-3, 1e-3 * (1 + 1e-9), 0, 0}),
               "/beams/0/stokes", "degree of polarisation");
  expect_ok(with(full_scene(), "/beams/0/stokes", {1e-3, 1e-3, 0, 0}));
  expect_ok(
      with(full_scene(), "/beams/0/stokes", {1, 0.6, 0.8, 0}));  // |S1..S3| = 1 up to rounding
  expect_error(with(full_scene(), "/beams/0/wavelength_nm", 199.9), "/beams/0/wavelength_nm",
               "[200, 2000]");
  expect_error(with(full_scene(), "/beams/0/wavelength_nm", 2000.1), "/beams/0/wavelength_nm",
               "[200, 2000]");
  expect_ok(with(full_scene(), "/beams/0/wavelength_nm", 200));
  expect_ok(with(full_scene(), "/beams/0/wavelength_nm", 2000));
  expect_error(with(full_scene(), "/beams/0/s_axis", {0, 0, 1}), "/beams/0/s_axis",
               "perpendicular");
  expect_error(with(full_scene(), "/beams/0/s_axis", {1, 0, 1e-8}), "/beams/0/s_axis",
               "perpendicular");
  expect_ok(with(full_scene(), "/beams/0/s_axis", {1, 0, 1e-12}));
  expect_error(with(full_scene(), "/beams/0/s_axis", {0, 0, 0}), "/beams/0/s_axis", "zero length");
  expect_error(with(full_scene(), "/beams/0/center/2", "ten"), "/beams/0/center/2",
               "expected a number");
}

TEST(SceneJson, BadPolygons) {
  const std::string polygon = "/beams/1/polygon";
  // An arrow head: the vertex (0.5, 0.5) turns the other way.
  expect_error(with(full_scene(), polygon, {{0, 0, 5}, {2, 0, 5}, {0.5, 0.5, 5}, {0, 2, 5}}),
               polygon, "not convex");
  // A pentagram turns left at every vertex but winds around twice.
  json star = json::array();
  for (int k = 0; k < 5; ++k) {
    const double angle = 2.0 * kPi * (2 * k) / 5.0;
    star.push_back({std::cos(angle), std::sin(angle), 5.0});
  }
  expect_error(with(full_scene(), polygon, star), polygon, "not convex");
  expect_error(with(full_scene(), polygon, {{0, 0, 5}, {1, 0, 5}}), polygon, "at least 3 points");
  expect_error(with(full_scene(), polygon, {{0, 0, 5}, {1, 0, 5}, {2, 0, 5}}), polygon + "/2",
               "folds back");
  expect_error(with(full_scene(), polygon, {{0, 0, 5}, {1, 0, 5}, {1, 0, 5}, {0, 1, 5}}),
               polygon + "/2", "repeats a point");
  // Out of the plane perpendicular to the direction (0, 0, -1) by 1e-6 of its 1.5 mm size.
  expect_error(with(full_scene(), polygon, {{0, 0, 5}, {1.5, 0, 5}, {0, 1.5, 5 + 1.5e-6}}),
               polygon + "/2", "perpendicular to the direction");
  expect_ok(with(full_scene(), polygon, {{0, 0, 5}, {1.5, 0, 5}, {0, 1.5, 5 + 1.5e-12}}));
  // A centre that is given must lie in the polygon's plane.
  expect_error(with(full_scene(), "/beams/1/center", {0, 0, 6}), polygon + "/0",
               "through the centre");
  expect_ok(with(full_scene(), "/beams/1/center", {7, 7, 5}));
  // Clockwise is as good as counter-clockwise; a straight vertex is allowed.
  expect_ok(with(full_scene(), polygon, {{0, 0, 5}, {0, 1.5, 5}, {1.5, 0, 5}}));
  expect_ok(with(full_scene(), polygon, {{0, 0, 5}, {1, 0, 5}, {2, 0, 5}, {0, 2, 5}}));
}

TEST(SceneJson, BadScreenLimitsPoseModel) {
  expect_error(with(full_scene(), "/screen/type", "cylinder"), "/screen/type",
               "unknown screen type 'cylinder'");
  expect_error(with(full_scene(), "/screen/normal", {0, 0, 0}), "/screen/normal", "zero length");
  expect_error(with(full_scene(), "/screen/hole_radius_mm", -0.5), "/screen/hole_radius_mm",
               ">= 0");
  expect_error(
      with(full_scene(), "/screen", {{"type", "sphere"}, {"center", {0, 0, 0}}, {"radius_mm", 0}}),
      "/screen/radius_mm", "must be positive");
  expect_error(
      with(full_scene(), "/screen",
           {{"type", "sphere"}, {"center", {0, 0, 0}}, {"radius_mm", 5}, {"hole_radius_mm", 5}}),
      "/screen/hole_radius_mm", "smaller than");
  expect_error(with(full_scene(), "/limits/max_depth", 0), "/limits/max_depth", "1..1000");
  expect_error(with(full_scene(), "/limits/max_depth", 1001), "/limits/max_depth", "1..1000");
  expect_error(with(full_scene(), "/limits/max_depth", 2.5), "/limits/max_depth", "whole number");
  expect_ok(with(full_scene(), "/limits/max_depth", 1));
  expect_ok(with(full_scene(), "/limits/max_depth", 1000));
  expect_error(with(full_scene(), "/limits/min_flux_rel", -1e-9), "/limits/min_flux_rel", "[0, 1)");
  expect_error(with(full_scene(), "/limits/min_flux_rel", 1), "/limits/min_flux_rel", "[0, 1)");
  expect_ok(with(full_scene(), "/limits/min_flux_rel", 0));
  expect_error(with(full_scene(), "/limits/min_flux_w", -1), "/limits/min_flux_w", ">= 0");
  expect_error(with(full_scene(), "/limits/max_beams", 0), "/limits/max_beams", "1..1e12");
  expect_error(with(full_scene(), "/limits/max_beams", 10.5), "/limits/max_beams", "1..1e12");

  expect_error(with(full_scene(), "/stone_pose/R", {{2, 0, 0}, {0, 1, 0}, {0, 0, 1}}),
               "/stone_pose/R", "not orthonormal");
  expect_error(with(full_scene(), "/stone_pose/R", {{1, 0, 0}, {0, 1, 0}, {0, 0, -1}}),
               "/stone_pose/R", "reflection");
  expect_error(with(full_scene(), "/stone_pose/R", {{1, 1e-8, 0}, {0, 1, 0}, {0, 0, 1}}),
               "/stone_pose/R", "not orthonormal");
  expect_ok(with(full_scene(), "/stone_pose/R", {{1, 1e-12, 0}, {0, 1, 0}, {0, 0, 1}}));
  expect_error(with(full_scene(), "/stone_pose/R", {{1, 0, 0}, {0, 1, 0}}), "/stone_pose/R",
               "3 rows");
  expect_error(without(full_scene(), "/stone_pose/t"), "/stone_pose", "missing key 't'");

  expect_error(with(full_scene(), "/model/edges", "rounded"), "/model/edges",
               "unknown edges model 'rounded'");
  expect_error(with(full_scene(), "/model/polarisation", "yes"), "/model/polarisation",
               "true or false");
  expect_error(with(full_scene(), "/model/circle_sides", 2), "/model/circle_sides", "3..100000");
  expect_error(with(full_scene(), "/model/edge_samples", 1), "/model/edge_samples", "2..100000");
  expect_error(with(full_scene(), "/model/narrow_facets", 0), "/model/narrow_facets", "1..1000");
}

TEST(SceneJson, NotANumberIsRejectedWithItsPlace) {
  // JSON text cannot spell NaN: the parser rejects it with the line and column.
  std::string text = kFullScene;
  text.replace(text.find("0.5, -0.25"), 3, "NaN");
  try {
    parse_scene_json(text, "nan.json");
    ADD_FAILURE() << "NaN accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("nan.json: line 4, column ", 0), 0u) << e.what();
  }
  // A document built in memory can hold NaN and infinity: the JSON pointer names it.
  for (const double bad :
       {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    const json document = with(full_scene(), "/beams/0/center/1", bad);
    try {
      scene_from_json(document, "nan.json");
      ADD_FAILURE() << "non-finite accepted";
    } catch (const InputError& e) {
      EXPECT_STREQ(e.what(), "nan.json: /beams/0/center/1: number is not finite");
    }
  }
  const json stokes =
      with(full_scene(), "/beams/0/stokes/3", std::numeric_limits<double>::quiet_NaN());
  EXPECT_THROW(scene_from_json(stokes, "nan.json"), InputError);
}

void expect_same_scene(const Scene& a, const Scene& b) {
  ASSERT_EQ(a.beams.size(), b.beams.size());
  for (size_t i = 0; i < a.beams.size(); ++i) {
    const SceneBeam& x = a.beams[i];
    const SceneBeam& y = b.beams[i];
    EXPECT_EQ(x.direction_in_rig, y.direction_in_rig);
    EXPECT_EQ(x.center_in_rig, y.center_in_rig);
    EXPECT_EQ(x.radius_mm, y.radius_mm);
    EXPECT_EQ(x.polygon_in_rig, y.polygon_in_rig);
    EXPECT_EQ(x.stokes_w_per_mm2, y.stokes_w_per_mm2);
    EXPECT_EQ(x.s_axis_in_rig, y.s_axis_in_rig);
    EXPECT_EQ(x.wavelength_nm, y.wavelength_nm);
  }
  EXPECT_EQ(a.screen.kind, b.screen.kind);
  // Only the fields of the screen's kind are written.
  if (a.screen.kind == Screen::Kind::kPlane) {
    EXPECT_EQ(a.screen.point_in_rig, b.screen.point_in_rig);
    EXPECT_EQ(a.screen.normal_in_rig, b.screen.normal_in_rig);
  }
  if (a.screen.kind == Screen::Kind::kSphere) {
    EXPECT_EQ(a.screen.center_in_rig, b.screen.center_in_rig);
    EXPECT_EQ(a.screen.radius_mm, b.screen.radius_mm);
  }
  EXPECT_EQ(a.screen.hole_radius_mm, b.screen.hole_radius_mm);
  EXPECT_EQ(a.limits.max_depth, b.limits.max_depth);
  EXPECT_EQ(a.limits.min_flux_rel, b.limits.min_flux_rel);
  EXPECT_EQ(a.limits.min_flux_w, b.limits.min_flux_w);
  EXPECT_EQ(a.limits.max_beams, b.limits.max_beams);
  EXPECT_EQ(a.model.polarisation, b.model.polarisation);
  EXPECT_EQ(a.model.edges, b.model.edges);
  EXPECT_EQ(a.model.circle_sides, b.model.circle_sides);
  EXPECT_EQ(a.stone_pose.rig_from_stone_rotation, b.stone_pose.rig_from_stone_rotation);
  EXPECT_EQ(a.stone_pose.rig_from_stone_translation_mm, b.stone_pose.rig_from_stone_translation_mm);
}

TEST(SceneJson, WrittenSceneReadsBackBitForBit) {
  // Values with all 17 digits, and a rotation that is not made of 0s and 1s.
  Scene scene = parse_scene_json(kFullScene, "full.json");
  const double angle = 0.1234567890123;
  scene.stone_pose.rig_from_stone_rotation << std::cos(angle), -std::sin(angle), 0, std::sin(angle),
      std::cos(angle), 0, 0, 0, 1;
  scene.beams[0].direction_in_rig = Eigen::Vector3d(0.1, -0.2, -1.0).normalized();
  scene.beams[0].s_axis_in_rig = Eigen::Vector3d(1, 0, 0.1).normalized();
  scene.beams[0].center_in_rig = Eigen::Vector3d(1.0 / 3.0, kPi, -std::exp(1.0));
  scene.beams[0].s_axis_in_rig = std::nullopt;
  for (const Screen::Kind kind :
       {Screen::Kind::kPlane, Screen::Kind::kSphere, Screen::Kind::kFar}) {
    scene.screen.kind = kind;
    scene.screen.radius_mm = 77.7;
    scene.screen.center_in_rig = Eigen::Vector3d(0.1, 0.2, 1.0 / 7.0);
    const Scene back = parse_scene_json(dump_json(scene_to_json(scene)), "round.json");
    expect_same_scene(scene, back);
    EXPECT_EQ(scene_to_json(back), scene_to_json(scene));
  }
}

TEST(SceneJson, ReadsFilesAndNamesMissingOnes) {
  const std::filesystem::path path =
      std::filesystem::temp_directory_path() / "facetlab_scene_json_test.json";
  std::ofstream(path) << kFullScene;
  EXPECT_EQ(read_scene_file(path.string()).beams.size(), 2u);
  std::filesystem::remove(path);
  try {
    read_scene_file(path.string());
    ADD_FAILURE() << "missing file accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
  }
}

// Area of a planar polygon in 3D: half the norm of the sum of cross products (shoelace).
double polygon_area(const std::vector<Eigen::Vector3d>& points) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < points.size(); ++i)
    sum += points[i].cross(points[(i + 1) % points.size()]);
  return 0.5 * sum.norm();
}

TEST(SceneJson, ShippedScenesRead) {
  const std::string dir = std::string(FACETLAB_SOURCE_DIR) + "/testdata/scenes/";
  const Scene chaton = read_scene_file(dir + "chaton_axis.json");
  ASSERT_EQ(chaton.beams.size(), 1u);
  EXPECT_EQ(chaton.beams[0].direction_in_rig, Eigen::Vector3d(0, 0, -1));
  EXPECT_EQ(chaton.beams[0].radius_mm, 3.0);
  EXPECT_EQ(chaton.beams[0].stokes_w_per_mm2, Eigen::Vector4d(1e-3, 0, 0, 0));
  EXPECT_EQ(chaton.beams[0].wavelength_nm, 632.8);
  EXPECT_EQ(chaton.screen.kind, Screen::Kind::kPlane);
  EXPECT_EQ(chaton.screen.hole_radius_mm, 2.0);
  EXPECT_EQ(chaton.limits.max_depth, 12);
  EXPECT_EQ(chaton.limits.min_flux_rel, 1e-6);

  const Scene prism = read_scene_file(dir + "prism_example.json");
  ASSERT_EQ(prism.beams.size(), 1u);
  // Thesis ch. 7.4: a right-angled triangle with legs sqrt(2) mm, P_S = 1 mm^2.
  EXPECT_NEAR(polygon_area(prism.beams[0].polygon_in_rig), 1.0, 1e-12);
  EXPECT_EQ(prism.beams[0].stokes_w_per_mm2, Eigen::Vector4d(1, 0, 0, 1));
  EXPECT_EQ(prism.beams[0].direction_in_rig,
            Eigen::Vector3d(0, 0, -1));  // normal to the hypotenuse
}

}  // namespace
}  // namespace facetlab::forward
