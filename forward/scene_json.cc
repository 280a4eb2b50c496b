#include "forward/scene_json.h"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <cmath>

#include "util/atomic_file.h"
#include "util/error.h"
#include "util/json_access.h"
#include "util/math.h"

namespace facetlab::forward {
namespace {

using nlohmann::json;

// Geometric checks (polygon in the cross-section plane, s-axis perpendicular, rotation
// orthonormal) allow 1e-9: far above double rounding of hand-typed 17-digit values, far
// below anything a user means.
constexpr double kGeometryTolerance = 1e-9;
// Degree of polarisation may exceed 1 by rounding only: |S1..S3| <= S0 (1 + 1e-12).
constexpr double kStokesTolerance = 1e-12;
constexpr double kMinWavelengthNm = 200.0;
constexpr double kMaxWavelengthNm = 2000.0;
constexpr int kMaxDepth = 1000;
constexpr double kMaxBeams = 1e12;
constexpr int kMinCircleSides = 3;
constexpr int kMaxCircleSides = 100000;

// Two unit vectors spanning the plane perpendicular to `direction` (unit).
void cross_section_basis(const Eigen::Vector3d& direction, Eigen::Vector3d& u, Eigen::Vector3d& v) {
  const Eigen::Vector3d seed =
      std::abs(direction.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  u = (seed - seed.dot(direction) * direction).normalized();
  v = direction.cross(u);
}

Eigen::Vector4d stokes_from_json(const JsonPlace& place) {
  place.require_array();
  if (place.size() != 4) place.fail("expected 4 numbers [S0, S1, S2, S3]");
  const Eigen::Vector4d s(place[0].number(), place[1].number(), place[2].number(),
                          place[3].number());
  if (!(s[0] > 0.0)) place[0].fail("S0 (irradiance, W/mm^2) must be positive");
  const double polarised = s.tail<3>().norm();
  if (polarised > s[0] * (1.0 + kStokesTolerance)) {
    place.fail("degree of polarisation sqrt(S1^2+S2^2+S3^2)/S0 = " +
               std::to_string(polarised / s[0]) + " exceeds 1");
  }
  return s;
}

// The polygon's points, checked: >= 3 distinct points, in one plane perpendicular to the
// direction (through `center` when given), convex, of non-zero area. Returns the area
// centroid, for a beam whose centre is not given.
Eigen::Vector3d check_polygon(const JsonPlace& place, const std::vector<Eigen::Vector3d>& points,
                              const Eigen::Vector3d& direction,
                              const std::optional<Eigen::Vector3d>& center) {
  const size_t n = points.size();
  if (n < 3) place.fail("a polygon needs at least 3 points");
  Eigen::Vector3d u;
  Eigen::Vector3d v;
  cross_section_basis(direction, u, v);
  std::vector<Eigen::Vector2d> flat(n);
  double extent = 0.0;
  for (size_t i = 0; i < n; ++i) {
    flat[i] = Eigen::Vector2d((points[i] - points[0]).dot(u), (points[i] - points[0]).dot(v));
    extent = std::max(extent, (points[i] - points[0]).norm());
  }
  const Eigen::Vector3d reference = center ? *center : points[0];
  double scale = extent;
  for (const auto& p : points) scale = std::max(scale, (p - reference).norm());
  for (size_t i = 0; i < n; ++i) {
    if (std::abs((points[i] - reference).dot(direction)) > kGeometryTolerance * scale) {
      place[i].fail(
          center ? "point is not in the plane through the centre perpendicular to the direction"
                 : "polygon is not in a plane perpendicular to the direction");
    }
  }
  // Convex: every turn has the same sign (straight within tolerance) and the turns add up
  // to one full turn (a pentagram turns the same way at every vertex but twice around).
  int turn_sign = 0;
  double total_turn_rad = 0.0;
  double twice_area = 0.0;
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d a = flat[(i + 1) % n] - flat[i];
    const Eigen::Vector2d b = flat[(i + 2) % n] - flat[(i + 1) % n];
    if (a.norm() <= kGeometryTolerance * extent) place[(i + 1) % n].fail("polygon repeats a point");
    const double cross = a.x() * b.y() - a.y() * b.x();
    total_turn_rad += std::atan2(cross, a.dot(b));
    twice_area += flat[i].x() * flat[(i + 1) % n].y() - flat[(i + 1) % n].x() * flat[i].y();
    if (std::abs(cross) <= kGeometryTolerance * a.norm() * b.norm()) {
      if (a.dot(b) < 0.0) place[(i + 1) % n].fail("polygon folds back on itself");
      continue;
    }
    const int sign = cross > 0 ? 1 : -1;
    if (turn_sign != 0 && sign != turn_sign) place.fail("polygon is not convex");
    turn_sign = sign;
  }
  if (std::abs(std::abs(total_turn_rad) - 2.0 * kPi) > 1e-6) place.fail("polygon is not convex");
  if (!(std::abs(twice_area) > kGeometryTolerance * extent * extent))
    place.fail("polygon has no area");
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d& p = flat[i];
    const Eigen::Vector2d& q = flat[(i + 1) % n];
    sum += (p + q) * (p.x() * q.y() - q.x() * p.y());
  }
  const Eigen::Vector2d centroid = sum / (3.0 * twice_area);
  return points[0] + centroid.x() * u + centroid.y() * v;
}

SceneBeam beam_from_json(const JsonPlace& place) {
  place.require_object();
  SceneBeam beam;
  beam.direction_in_rig = place["direction"].unit_vector3();
  const bool has_radius = place.has("radius_mm");
  const bool has_polygon = place.has("polygon");
  if (has_radius == has_polygon) place.fail("needs exactly one of radius_mm (a disc) and polygon");
  std::optional<Eigen::Vector3d> center;
  if (place.has("center")) center = place["center"].vector3();
  if (has_radius) {
    beam.radius_mm = place["radius_mm"].positive_number();
    if (!center) place.fail("missing key 'center' (the centre of the disc)");
    beam.center_in_rig = *center;
  } else {
    const JsonPlace polygon = place["polygon"];
    for (size_t i = 0; i < polygon.size(); ++i) beam.polygon_in_rig.push_back(polygon[i].vector3());
    const Eigen::Vector3d centroid =
        check_polygon(polygon, beam.polygon_in_rig, beam.direction_in_rig, center);
    beam.center_in_rig = center ? *center : centroid;
  }
  beam.stokes_w_per_mm2 = stokes_from_json(place["stokes"]);
  if (place.has("wavelength_nm")) {
    beam.wavelength_nm = place["wavelength_nm"].number();
    if (beam.wavelength_nm < kMinWavelengthNm || beam.wavelength_nm > kMaxWavelengthNm) {
      place["wavelength_nm"].fail("must be in [200, 2000] nm");
    }
  }
  if (place.has("s_axis")) {
    const Eigen::Vector3d s_axis = place["s_axis"].unit_vector3();
    if (std::abs(s_axis.dot(beam.direction_in_rig)) > kGeometryTolerance) {
      place["s_axis"].fail("must be perpendicular to the direction");
    }
    beam.s_axis_in_rig = s_axis;
  }
  return beam;
}

Screen screen_from_json(const JsonPlace& place) {
  place.require_object();
  Screen screen;
  const std::string type = place["type"].string();
  if (type == "plane") {
    screen.kind = Screen::Kind::kPlane;
    screen.point_in_rig = place["point"].vector3();
    screen.normal_in_rig = place["normal"].unit_vector3();
  } else if (type == "sphere") {
    screen.kind = Screen::Kind::kSphere;
    screen.center_in_rig = place["center"].vector3();
    screen.radius_mm = place["radius_mm"].positive_number();
  } else if (type == "far") {
    screen.kind = Screen::Kind::kFar;
  } else {
    place["type"].fail("unknown screen type '" + type + "' (plane, sphere or far)");
  }
  if (place.has("hole_radius_mm")) {
    screen.hole_radius_mm = place["hole_radius_mm"].number();
    if (screen.hole_radius_mm < 0.0) place["hole_radius_mm"].fail("must be >= 0");
    if (screen.kind == Screen::Kind::kSphere && screen.hole_radius_mm >= screen.radius_mm) {
      place["hole_radius_mm"].fail("must be smaller than the sphere's radius_mm");
    }
  }
  return screen;
}

TraceLimits limits_from_json(const JsonPlace& place) {
  place.require_object();
  TraceLimits limits;
  limits.max_depth = place["max_depth"].integer();
  if (limits.max_depth < 1 || limits.max_depth > kMaxDepth)
    place["max_depth"].fail("must be in 1..1000");
  limits.min_flux_rel = place["min_flux_rel"].number();
  if (limits.min_flux_rel < 0.0 || limits.min_flux_rel >= 1.0)
    place["min_flux_rel"].fail("must be in [0, 1)");
  if (place.has("min_flux_w")) {
    limits.min_flux_w = place["min_flux_w"].number();
    if (limits.min_flux_w < 0.0) place["min_flux_w"].fail("must be >= 0");
  }
  if (place.has("max_beams")) {
    const JsonPlace max_beams = place["max_beams"];
    const double value = max_beams.number();
    if (value != std::floor(value) || value < 1.0 || value > kMaxBeams) {
      max_beams.fail("must be a whole number in 1..1e12");
    }
    limits.max_beams = static_cast<long>(value);
  }
  return limits;
}

StonePose pose_from_json(const JsonPlace& place) {
  place.require_object();
  StonePose pose;
  const JsonPlace rows = place["R"];
  if (rows.size() != 3) rows.fail("expected 3 rows of 3 numbers");
  for (size_t i = 0; i < 3; ++i)
    pose.rig_from_stone_rotation.row(i) = rows[i].vector3().transpose();
  const Eigen::Matrix3d& r = pose.rig_from_stone_rotation;
  const double off_orthonormal =
      (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (off_orthonormal > kGeometryTolerance)
    rows.fail("R is not orthonormal (R^T R differs from I)");
  if (r.determinant() < 0.0) rows.fail("R is a reflection (determinant -1), not a rotation");
  pose.rig_from_stone_translation_mm = place["t"].vector3();
  return pose;
}

EdgeModel edge_model_from_json(const JsonPlace& place) {
  const std::string name = place.string();
  for (EdgeModel model :
       {EdgeModel::kOff, EdgeModel::kAnalytic, EdgeModel::kSampled, EdgeModel::kNarrowFacets}) {
    if (name == edge_model_name(model)) return model;
  }
  place.fail("unknown edges model '" + name + "' (off, analytic, sampled or narrow_facets)");
}

ModelOptions model_from_json(const JsonPlace& place) {
  place.require_object();
  ModelOptions model;
  if (place.has("polarisation")) model.polarisation = place["polarisation"].boolean();
  if (place.has("edges")) model.edges = edge_model_from_json(place["edges"]);
  if (place.has("circle_sides")) {
    model.circle_sides = place["circle_sides"].integer();
    if (model.circle_sides < kMinCircleSides || model.circle_sides > kMaxCircleSides) {
      place["circle_sides"].fail("must be in 3..100000");
    }
  }
  if (place.has("edge_samples")) {
    model.edge_samples = place["edge_samples"].integer();
    if (model.edge_samples < 2 || model.edge_samples > 100000)
      place["edge_samples"].fail("must be in 2..100000");
  }
  if (place.has("narrow_facets")) {
    model.narrow_facets = place["narrow_facets"].integer();
    if (model.narrow_facets < 1 || model.narrow_facets > 1000)
      place["narrow_facets"].fail("must be in 1..1000");
  }
  return model;
}

json beam_to_json(const SceneBeam& beam) {
  json out = {{"direction", to_json(beam.direction_in_rig)},
              {"center", to_json(beam.center_in_rig)}};
  if (beam.polygon_in_rig.empty()) {
    out["radius_mm"] = beam.radius_mm;
  } else {
    json polygon = json::array();
    for (const auto& p : beam.polygon_in_rig) polygon.push_back(to_json(p));
    out["polygon"] = polygon;
  }
  const Eigen::Vector4d& s = beam.stokes_w_per_mm2;
  out["stokes"] = {s[0], s[1], s[2], s[3]};
  out["wavelength_nm"] = beam.wavelength_nm;
  if (beam.s_axis_in_rig) out["s_axis"] = to_json(*beam.s_axis_in_rig);
  return out;
}

json screen_to_json(const Screen& screen) {
  json out;
  switch (screen.kind) {
    case Screen::Kind::kPlane:
      out = {{"type", "plane"},
             {"point", to_json(screen.point_in_rig)},
             {"normal", to_json(screen.normal_in_rig)}};
      break;
    case Screen::Kind::kSphere:
      out = {{"type", "sphere"},
             {"center", to_json(screen.center_in_rig)},
             {"radius_mm", screen.radius_mm}};
      break;
    case Screen::Kind::kFar:
      out = {{"type", "far"}};
      break;
  }
  out["hole_radius_mm"] = screen.hole_radius_mm;
  return out;
}

}  // namespace

const char* edge_model_name(EdgeModel model) {
  switch (model) {
    case EdgeModel::kOff:
      return "off";
    case EdgeModel::kAnalytic:
      return "analytic";
    case EdgeModel::kSampled:
      return "sampled";
    case EdgeModel::kNarrowFacets:
      return "narrow_facets";
  }
  return "off";
}

Scene scene_from_json(const json& document, const std::string& file) {
  const JsonPlace root(file, document);
  root.require_object();
  const std::string format = root["format"].string();
  if (format != kSceneFormat) {
    root["format"].fail("expected \"" + std::string(kSceneFormat) + "\", found \"" + format + "\"");
  }
  Scene scene;
  const JsonPlace beams = root["beams"];
  if (beams.size() == 0) beams.fail("no beams");
  for (size_t i = 0; i < beams.size(); ++i) scene.beams.push_back(beam_from_json(beams[i]));
  scene.screen = screen_from_json(root["screen"]);
  scene.limits = limits_from_json(root["limits"]);
  if (root.has("stone_pose")) scene.stone_pose = pose_from_json(root["stone_pose"]);
  if (root.has("model")) scene.model = model_from_json(root["model"]);
  return scene;
}

Scene parse_scene_json(const std::string& text, const std::string& file) {
  return scene_from_json(parse_json_text(text, file), file);
}

Scene read_scene_file(const std::string& path) {
  return parse_scene_json(read_text_file(path), path);
}

json scene_to_json(const Scene& scene) {
  json document;
  document["format"] = kSceneFormat;
  json beams = json::array();
  for (const auto& beam : scene.beams) beams.push_back(beam_to_json(beam));
  document["beams"] = beams;
  document["screen"] = screen_to_json(scene.screen);
  document["limits"] = {{"max_depth", scene.limits.max_depth},
                        {"min_flux_rel", scene.limits.min_flux_rel},
                        {"min_flux_w", scene.limits.min_flux_w},
                        {"max_beams", scene.limits.max_beams}};
  json rows = json::array();
  const Eigen::Matrix3d& r = scene.stone_pose.rig_from_stone_rotation;
  for (int i = 0; i < 3; ++i) rows.push_back({r(i, 0), r(i, 1), r(i, 2)});
  document["stone_pose"] = {{"R", rows},
                            {"t", to_json(scene.stone_pose.rig_from_stone_translation_mm)}};
  document["model"] = {{"polarisation", scene.model.polarisation},
                       {"edges", edge_model_name(scene.model.edges)},
                       {"circle_sides", scene.model.circle_sides}};
  if (scene.model.edges == EdgeModel::kSampled)
    document["model"]["edge_samples"] = scene.model.edge_samples;
  if (scene.model.edges == EdgeModel::kNarrowFacets)
    document["model"]["narrow_facets"] = scene.model.narrow_facets;
  return document;
}

}  // namespace facetlab::forward
