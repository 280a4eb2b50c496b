#include "render/board_renderer.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <opencv2/aruco/charuco.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <sstream>

#include "rig/rig_json.h"
#include "util/error.h"
#include "util/math.h"

namespace facetlab::render {

using rig::Camera;
using rig::camera_ray_from_pixel;
using rig::camera_to_json;
using rig::pinhole_camera;
using rig::PinholeCamera;
using rig::project_to_pixel;
using rig::Rig;
using rig::screen_point_from_ray;
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

[[noreturn]] void bad_spec(const std::string& text, const std::string& problem) {
  throw InputError(located("board '" + text + "'", "", problem));
}

std::vector<std::string> split(const std::string& text, char separator) {
  std::vector<std::string> parts;
  std::string part;
  std::istringstream in(text);
  while (std::getline(in, part, separator)) parts.push_back(part);
  if (!text.empty() && text.back() == separator) parts.push_back("");
  return parts;
}

int parse_count(const std::string& text, const std::string& spec, const char* what) {
  char* end = nullptr;
  const long value = std::strtol(text.c_str(), &end, 10);
  if (text.empty() || *end != '\0' || value < 2 || value > 200) {
    bad_spec(spec, std::string(what) + " '" + text + "' must be a whole number in [2, 200]");
  }
  return static_cast<int>(value);
}

double parse_length(const std::string& text, const std::string& spec, const char* what) {
  char* end = nullptr;
  const double value = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || !std::isfinite(value) || !(value > 0) || value > 1e4) {
    bad_spec(spec, std::string(what) + " '" + text + "' must be a positive length in mm");
  }
  return value;
}

const std::map<std::string, int>& dictionaries() {
  static const std::map<std::string, int> names = {
      {"DICT_4X4_50", cv::aruco::DICT_4X4_50},
      {"DICT_4X4_100", cv::aruco::DICT_4X4_100},
      {"DICT_4X4_250", cv::aruco::DICT_4X4_250},
      {"DICT_4X4_1000", cv::aruco::DICT_4X4_1000},
      {"DICT_5X5_50", cv::aruco::DICT_5X5_50},
      {"DICT_5X5_100", cv::aruco::DICT_5X5_100},
      {"DICT_5X5_250", cv::aruco::DICT_5X5_250},
      {"DICT_5X5_1000", cv::aruco::DICT_5X5_1000},
      {"DICT_6X6_50", cv::aruco::DICT_6X6_50},
      {"DICT_6X6_100", cv::aruco::DICT_6X6_100},
      {"DICT_6X6_250", cv::aruco::DICT_6X6_250},
      {"DICT_6X6_1000", cv::aruco::DICT_6X6_1000},
      {"DICT_7X7_50", cv::aruco::DICT_7X7_50},
      {"DICT_7X7_100", cv::aruco::DICT_7X7_100},
      {"DICT_7X7_250", cv::aruco::DICT_7X7_250},
      {"DICT_7X7_1000", cv::aruco::DICT_7X7_1000},
      {"DICT_ARUCO_ORIGINAL", cv::aruco::DICT_ARUCO_ORIGINAL},
      {"DICT_APRILTAG_16h5", cv::aruco::DICT_APRILTAG_16h5},
      {"DICT_APRILTAG_25h9", cv::aruco::DICT_APRILTAG_25h9},
      {"DICT_APRILTAG_36h10", cv::aruco::DICT_APRILTAG_36h10},
      {"DICT_APRILTAG_36h11", cv::aruco::DICT_APRILTAG_36h11}};
  return names;
}

std::pair<int, int> parse_size(const std::string& text, const std::string& spec) {
  const auto x = text.find('x');
  if (x == std::string::npos) bad_spec(spec, "size '" + text + "' must be COLSxROWS");
  return {parse_count(text.substr(0, x), spec, "count"),
          parse_count(text.substr(x + 1), spec, "count")};
}

// The printed pattern: reflectance relative to white paper, at board coordinates (mm).
class BoardPattern {
 public:
  BoardPattern(const BoardSpec& spec, const BoardRenderOptions& options)
      : spec_(spec), options_(options) {
    const double s = spec.square_mm;
    if (spec.kind == BoardSpec::Kind::kChessboard) {
      // (cols + 1) x (rows + 1) squares around the inner corners, one white square of margin.
      squares_lo_ = Vector2d(-s, -s);
      squares_hi_ = Vector2d(spec.cols * s, spec.rows * s);
      paper_lo_ = squares_lo_ - Vector2d(s, s);
      paper_hi_ = squares_hi_ + Vector2d(s, s);
    } else {
      squares_lo_ = Vector2d(0, 0);
      squares_hi_ = Vector2d(spec.cols * s, spec.rows * s);
      paper_lo_ = squares_lo_ - Vector2d(s, s);
      paper_hi_ = squares_hi_ + Vector2d(s, s);
      const cv::Ptr<cv::aruco::Dictionary> dictionary =
          cv::aruco::getPredefinedDictionary(spec.dictionary_id);
      const cv::Ptr<cv::aruco::CharucoBoard> board =
          cv::aruco::CharucoBoard::create(spec.cols, spec.rows, static_cast<float>(spec.square_mm),
                                          static_cast<float>(spec.marker_mm), dictionary);
      board->draw(cv::Size(spec.cols * kTexelsPerSquare, spec.rows * kTexelsPerSquare), texture_, 0,
                  1);
    }
  }

  double reflectance(const Vector2d& p) const {
    if (p.x() < paper_lo_.x() || p.y() < paper_lo_.y() || p.x() >= paper_hi_.x() ||
        p.y() >= paper_hi_.y()) {
      return options_.background;
    }
    if (p.x() < squares_lo_.x() || p.y() < squares_lo_.y() || p.x() >= squares_hi_.x() ||
        p.y() >= squares_hi_.y()) {
      return 1.0;
    }
    const double s = spec_.square_mm;
    if (spec_.kind == BoardSpec::Kind::kChessboard) {
      const long ix = static_cast<long>(std::floor(p.x() / s)) + 1;
      const long iy = static_cast<long>(std::floor(p.y() / s)) + 1;
      return (ix + iy) % 2 == 0 ? options_.black : 1.0;
    }
    // Texels of whole squares, so square edges fall on texel edges exactly.
    const int col = std::min(texture_.cols - 1, static_cast<int>(p.x() / s * kTexelsPerSquare));
    const int row = std::min(texture_.rows - 1, static_cast<int>(p.y() / s * kTexelsPerSquare));
    const double t = texture_.at<std::uint8_t>(row, col) / 255.0;
    return options_.black + (1.0 - options_.black) * t;
  }

 private:
  static constexpr int kTexelsPerSquare = 140;
  BoardSpec spec_;
  BoardRenderOptions options_;
  Vector2d squares_lo_, squares_hi_, paper_lo_, paper_hi_;
  cv::Mat texture_;
};

// Normalised camera coordinates of pixel positions, exact (Newton) on a grid of nodes
// kStep px apart and bilinear between them: the map is smooth, so the interpolation
// error is ~ |d2 map| kStep^2 / 8, below 1e-3 px for lenses of a few per cent distortion.
class RayGrid {
 public:
  explicit RayGrid(const Camera& camera) : camera_(pinhole_camera(camera)) {
    nodes_u_ = static_cast<int>(std::ceil(camera.width_px / kStep)) + 2;
    nodes_v_ = static_cast<int>(std::ceil(camera.height_px / kStep)) + 2;
    xy_.resize(static_cast<size_t>(nodes_u_) * nodes_v_, Vector2d(kNan, kNan));
    for (int j = 0; j < nodes_v_; ++j) {
      for (int i = 0; i < nodes_u_; ++i) {
        Vector3d ray;
        if (camera_ray_from_pixel(camera_, Vector2d(-0.5 + i * kStep, -0.5 + j * kStep), &ray)) {
          xy_[static_cast<size_t>(j) * nodes_u_ + i] = Vector2d(ray.x(), ray.y());
        }
      }
    }
  }
  Vector2d normalised(const Vector2d& pixel) const {
    const double fu = (pixel.x() + 0.5) / kStep;
    const double fv = (pixel.y() + 0.5) / kStep;
    const int i = std::clamp(static_cast<int>(std::floor(fu)), 0, nodes_u_ - 2);
    const int j = std::clamp(static_cast<int>(std::floor(fv)), 0, nodes_v_ - 2);
    const double a = fu - i;
    const double b = fv - j;
    auto at = [&](int di, int dj) { return xy_[static_cast<size_t>(j + dj) * nodes_u_ + i + di]; };
    return (1 - a) * (1 - b) * at(0, 0) + a * (1 - b) * at(1, 0) + (1 - a) * b * at(0, 1) +
           a * b * at(1, 1);
  }

 private:
  static constexpr double kStep = 4.0;
  PinholeCamera<double> camera_;
  int nodes_u_ = 0;
  int nodes_v_ = 0;
  std::vector<Vector2d> xy_;
};

struct BoardView {
  const RayGrid& rays;
  const BoardPattern& pattern;
  Eigen::Matrix3d rig_from_camera;
  Vector3d camera_centre;
  BoardPlacement placement;
  Vector3d normal;
  double background;

  double reflectance_at(const Vector2d& pixel) const {
    const Vector2d xy = rays.normalised(pixel);
    if (!std::isfinite(xy.x())) return background;
    const Vector3d direction = rig_from_camera * Vector3d(xy.x(), xy.y(), 1.0);
    const double along = direction.dot(normal);
    if (along == 0.0) return background;
    const double s = (placement.origin_in_rig - camera_centre).dot(normal) / along;
    if (!(s > 0)) return background;
    const Vector3d offset = camera_centre + s * direction - placement.origin_in_rig;
    return pattern.reflectance(
        Vector2d(offset.dot(placement.x_axis_in_rig), offset.dot(placement.y_axis_in_rig)));
  }
};

// A fixed pseudo-random number in [0, 1) for a key (splitmix64): the jitter of stratified
// supersampling. A regular sample grid quantises an edge nearly parallel to it to 1/n of
// a pixel, the same way along the whole edge, which biases corner detectors by ~1/n px;
// jittered strata make that error random and far smaller. No generator state: the image
// depends on nothing but its inputs.
double unit_hash(std::uint64_t key) {
  key += 0x9e3779b97f4a7c15ULL;
  key = (key ^ (key >> 30)) * 0xbf58476d1ce4e5b9ULL;
  key = (key ^ (key >> 27)) * 0x94d049bb133111ebULL;
  key ^= key >> 31;
  return static_cast<double>(key >> 11) * 0x1.0p-53;
}

Vector3d board_point(const BoardPlacement& placement, const Vector2d& p) {
  return placement.origin_in_rig + p.x() * placement.x_axis_in_rig +
         p.y() * placement.y_axis_in_rig;
}

Vector2d pattern_centre_mm(const BoardSpec& spec) {
  if (spec.kind == BoardSpec::Kind::kChessboard) {
    return Vector2d((spec.cols - 1) * spec.square_mm / 2, (spec.rows - 1) * spec.square_mm / 2);
  }
  return Vector2d(spec.cols * spec.square_mm / 2, spec.rows * spec.square_mm / 2);
}

BoardPlacement centred_placement(const BoardSpec& spec, const Vector3d& centre,
                                 const Vector3d& x_axis, const Vector3d& y_axis) {
  BoardPlacement placement;
  placement.x_axis_in_rig = x_axis;
  placement.y_axis_in_rig = y_axis;
  const Vector2d c = pattern_centre_mm(spec);
  placement.origin_in_rig = centre - c.x() * x_axis - c.y() * y_axis;
  return placement;
}

}  // namespace

BoardSpec parse_board_spec(const std::string& text) {
  const std::vector<std::string> parts = split(text, ':');
  BoardSpec spec;
  if (parts.size() == 3 && parts[0] == "chessboard") {
    spec.kind = BoardSpec::Kind::kChessboard;
    std::tie(spec.cols, spec.rows) = parse_size(parts[1], text);
    spec.square_mm = parse_length(parts[2], text, "square");
    return spec;
  }
  if (parts.size() == 5 && parts[0] == "charuco") {
    spec.kind = BoardSpec::Kind::kCharuco;
    std::tie(spec.cols, spec.rows) = parse_size(parts[1], text);
    spec.square_mm = parse_length(parts[2], text, "square");
    spec.marker_mm = parse_length(parts[3], text, "marker");
    if (!(spec.marker_mm < spec.square_mm))
      bad_spec(text, "the marker must be smaller than the square");
    const auto known = dictionaries().find(parts[4]);
    if (known == dictionaries().end()) bad_spec(text, "unknown dictionary '" + parts[4] + "'");
    spec.dictionary = parts[4];
    spec.dictionary_id = known->second;
    const int markers = spec.cols * spec.rows / 2;
    const int codes =
        static_cast<int>(cv::aruco::getPredefinedDictionary(spec.dictionary_id)->bytesList.rows);
    if (markers > codes) {
      bad_spec(text, std::to_string(markers) + " markers but " + parts[4] + " has " +
                         std::to_string(codes));
    }
    return spec;
  }
  bad_spec(text,
           "expected chessboard:COLSxROWS:SQUARE_MM or charuco:SXxSY:SQUARE_MM:MARKER_MM:DICT");
}

std::string board_spec_text(const BoardSpec& spec) {
  std::ostringstream out;
  out.precision(17);
  if (spec.kind == BoardSpec::Kind::kChessboard) {
    out << "chessboard:" << spec.cols << "x" << spec.rows << ":" << spec.square_mm;
  } else {
    out << "charuco:" << spec.cols << "x" << spec.rows << ":" << spec.square_mm << ":"
        << spec.marker_mm << ":" << spec.dictionary;
  }
  return out.str();
}

std::vector<Vector2d> board_corners_mm(const BoardSpec& spec) {
  std::vector<Vector2d> corners;
  const double s = spec.square_mm;
  if (spec.kind == BoardSpec::Kind::kChessboard) {
    for (int j = 0; j < spec.rows; ++j) {
      for (int i = 0; i < spec.cols; ++i) corners.emplace_back(i * s, j * s);
    }
  } else {
    for (int y = 0; y < spec.rows - 1; ++y) {
      for (int x = 0; x < spec.cols - 1; ++x) corners.emplace_back((x + 1) * s, (y + 1) * s);
    }
  }
  return corners;
}

void validate_placement(const BoardPlacement& p) {
  auto bad = [](const std::string& problem) {
    throw InputError(located("board placement", "", problem));
  };
  if (!p.origin_in_rig.allFinite() || !p.x_axis_in_rig.allFinite() ||
      !p.y_axis_in_rig.allFinite()) {
    bad("values must be finite");
  }
  if (std::abs(p.x_axis_in_rig.norm() - 1) > 1e-9 || std::abs(p.y_axis_in_rig.norm() - 1) > 1e-9) {
    bad("x_axis and y_axis must be unit vectors");
  }
  if (std::abs(p.x_axis_in_rig.dot(p.y_axis_in_rig)) > 1e-9)
    bad("x_axis and y_axis must be perpendicular");
}

nlohmann::json placement_to_json(const BoardPlacement& p) {
  auto v = [](const Vector3d& x) { return nlohmann::json::array({x.x(), x.y(), x.z()}); };
  return {{"origin", v(p.origin_in_rig)},
          {"x_axis", v(p.x_axis_in_rig)},
          {"y_axis", v(p.y_axis_in_rig)}};
}

BoardPlacement board_on_screen(const Rig& rig, const BoardSpec& spec) {
  if (rig.screen.kind != forward::Screen::Kind::kPlane) {
    throw InputError(located("board on screen", "", "needs a plane screen"));
  }
  const Vector3d axis = rig.camera.rig_from_camera_rotation.col(2);
  Vector3d centre;
  if (!screen_point_from_ray<double>(rig.screen, rig.camera.rig_from_camera_translation_mm, axis,
                                     &centre)) {
    throw InputError(located("board on screen", "", "the camera's axis misses the screen"));
  }
  const Vector3d n = rig.screen.normal_in_rig.normalized();
  Vector3d x = Vector3d::UnitX() - Vector3d::UnitX().dot(n) * n;
  if (x.norm() < 1e-6) x = Vector3d::UnitY() - Vector3d::UnitY().dot(n) * n;
  x.normalize();
  // y = x cross n makes the object frame's z = x cross y = -n point away from the camera
  // (into the screen), as for a board seen from its printed side.
  return centred_placement(spec, centre, x, x.cross(n));
}

BoardPlacement board_facing_camera(const Rig& rig, const BoardSpec& spec,
                                   const Vector3d& centre_in_rig, double tilt_deg,
                                   double turn_deg) {
  const Vector3d toward_camera =
      (rig.camera.rig_from_camera_translation_mm - centre_in_rig).normalized();
  // Start with the camera's own x and y (the board squarely seen), then turn and tilt.
  Vector3d x = rig.camera.rig_from_camera_rotation.col(0);
  x = (x - x.dot(toward_camera) * toward_camera).normalized();
  Vector3d y = (-toward_camera).cross(x);  // so that x, y, z = x cross y point away from the camera
  const Eigen::AngleAxisd turn(turn_deg * kPi / 180, toward_camera);
  x = turn * x;
  y = turn * y;
  const Eigen::AngleAxisd tilt(tilt_deg * kPi / 180, x);
  y = tilt * y;
  return centred_placement(spec, centre_in_rig, x, y.normalized());
}

BoardImage render_board(const Camera& camera, const BoardSpec& spec,
                        const BoardPlacement& placement, const BoardRenderOptions& options,
                        const SensorSettings& sensor, std::uint64_t seed) {
  validate_placement(placement);
  validate_sensor(sensor);
  if (options.supersample < 1 || options.supersample > 64 || !(options.blur_sigma_px >= 0) ||
      !(options.white_e >= 0)) {
    throw InputError(located("board render", "", "supersample in [1, 64], blur and white_e >= 0"));
  }
  const RayGrid rays(camera);
  const BoardPattern pattern(spec, options);
  const BoardView view{rays,
                       pattern,
                       camera.rig_from_camera_rotation,
                       camera.rig_from_camera_translation_mm,
                       placement,
                       placement.x_axis_in_rig.cross(placement.y_axis_in_rig),
                       options.background};
  const int w = camera.width_px;
  const int h = camera.height_px;
  // Reflectance at the pixel corners (u - 0.5, v - 0.5), shared by neighbours.
  cv::Mat corner(h + 1, w + 1, CV_64F);
  for (int v = 0; v <= h; ++v) {
    for (int u = 0; u <= w; ++u)
      corner.at<double>(v, u) = view.reflectance_at(Vector2d(u - 0.5, v - 0.5));
  }
  cv::Mat electrons(h, w, CV_64F);
  const int n = options.supersample;
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const double c = corner.at<double>(v, u);
      double value = c;
      if (c != corner.at<double>(v, u + 1) || c != corner.at<double>(v + 1, u) ||
          c != corner.at<double>(v + 1, u + 1)) {
        double sum = 0;
        for (int a = 0; a < n; ++a) {
          for (int b = 0; b < n; ++b) {
            const std::uint64_t key = (static_cast<std::uint64_t>(v) * w + u) * 4096 + a * 64 + b;
            sum += view.reflectance_at(
                Vector2d(u - 0.5 + (a + unit_hash(key)) / n, v - 0.5 + (b + unit_hash(~key)) / n));
          }
        }
        value = sum / (n * n);
      }
      electrons.at<double>(v, u) = value * options.white_e;
    }
  }
  if (options.blur_sigma_px > 0) {
    cv::GaussianBlur(electrons, electrons, cv::Size(0, 0), options.blur_sigma_px,
                     options.blur_sigma_px, cv::BORDER_REPLICATE);
  }
  BoardImage out;
  std::mt19937_64 rng(seed);
  out.image = electrons_to_image(electrons, sensor, rng);
  const PinholeCamera<double> pinhole = pinhole_camera(camera);
  const Eigen::Matrix3d camera_from_rig = camera.rig_from_camera_rotation.transpose();
  for (const Vector2d& corner_mm : board_corners_mm(spec)) {
    const Vector3d in_camera = camera_from_rig * (board_point(placement, corner_mm) -
                                                  camera.rig_from_camera_translation_mm);
    Vector2d pixel;
    if (project_to_pixel(pinhole, in_camera, &pixel)) {
      out.corner_pixels.emplace_back(pixel);
    } else {
      out.corner_pixels.emplace_back(std::nullopt);
    }
  }
  return out;
}

nlohmann::json board_truth_to_json(const Camera& camera, const BoardSpec& spec,
                                   const BoardPlacement& placement, const BoardImage& image,
                                   std::uint64_t seed) {
  nlohmann::json corners = nlohmann::json::array();
  const std::vector<Vector2d> object = board_corners_mm(spec);
  for (size_t id = 0; id < object.size(); ++id) {
    const auto& pixel = image.corner_pixels.at(id);
    corners.push_back({{"id", id},
                       {"object_mm", {object[id].x(), object[id].y(), 0.0}},
                       {"pixel", pixel ? nlohmann::json::array({pixel->x(), pixel->y()})
                                       : nlohmann::json(nullptr)}});
  }
  return {{"format", "facetlab.board_truth/1"},        {"board", board_spec_text(spec)},
          {"placement", placement_to_json(placement)}, {"seed", seed},
          {"camera", camera_to_json(camera)},          {"corners", corners}};
}

}  // namespace facetlab::render
