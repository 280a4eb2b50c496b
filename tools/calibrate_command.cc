#include "tools/calibrate_command.h"

#include <glob.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <string>
#include <vector>

#include "calib/calib_json.h"
#include "calib/camera_io.h"
#include "calib/intrinsics.h"
#include "calib/screen_pose.h"
#include "calib/split_check.h"
#include "rig/rig_json.h"
#include "tools/file_names.h"
#include "tools/report_format.h"
#include "util/atomic_file.h"
#include "util/error.h"
#include "util/json_access.h"

namespace facetlab::cli {
namespace {

using inverse::report::fixed;
using nlohmann::json;

std::vector<std::string> expand_glob(const std::string& pattern) {
  glob_t found{};
  const int status = ::glob(pattern.c_str(), 0, nullptr, &found);
  std::vector<std::string> paths;
  if (status == 0) {
    for (size_t i = 0; i < found.gl_pathc; ++i) paths.emplace_back(found.gl_pathv[i]);
  }
  globfree(&found);
  if (paths.empty()) throw InputError(located(pattern, "", "no file matches --images"));
  std::sort(paths.begin(), paths.end());
  return paths;
}

cv::Mat read_image(const std::string& path) {
  read_text_file(path);  // a clear error for a missing or unreadable file
  cv::Mat image = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (image.empty()) throw InputError(located(path, "", "not an image OpenCV can read"));
  return image;
}

std::vector<calib::NamedImage> read_images(const std::string& pattern) {
  std::vector<calib::NamedImage> images;
  for (const std::string& path : expand_glob(pattern)) images.push_back({path, read_image(path)});
  return images;
}

calib::DistortionModel parse_model(const std::string& text) {
  if (text == "auto") return calib::DistortionModel::kAuto;
  if (text == "5") return calib::DistortionModel::kFive;
  if (text == "8") return calib::DistortionModel::kEight;
  throw InputError(located("--model", "", "'" + text + "' must be auto, 5 or 8"));
}

struct IntrinsicsArguments {
  std::string images, board, out, yaml, model = "auto";
  bool as_json = false;
};

void run_intrinsics(const IntrinsicsArguments& a) {
  const render::BoardSpec spec = render::parse_board_spec(a.board);
  calib::IntrinsicsOptions options;
  options.model = parse_model(a.model);
  const std::vector<calib::NamedImage> images = read_images(a.images);
  const calib::IntrinsicsResult result = calib::calibrate_intrinsics(images, spec, options);
  const json document = calib::intrinsics_to_json(result, spec);
  write_file_atomically(a.out, dump_json(document));
  if (!a.yaml.empty()) write_file_atomically(a.yaml, rig::intrinsics_to_opencv_yaml(result.camera));
  if (a.as_json) {
    std::cout << document["calibration"].dump(2) << "\n";
    return;
  }
  std::cout << result.views.size() << " views used, " << result.rejected.size() << " rejected; "
            << result.intrinsics.size() - 4 << " distortion coefficients; RMS "
            << fixed(result.rms_px, 3) << " px\n";
  const auto sigma = [&](int i) { return std::sqrt(result.covariance(i, i)); };
  if (result.covariance.rows() >= 4) {
    std::cout << "fx " << fixed(result.intrinsics[0], 3) << " +- " << fixed(sigma(0), 3) << "  fy "
              << fixed(result.intrinsics[1], 3) << " +- " << fixed(sigma(1), 3) << "  cx "
              << fixed(result.intrinsics[2], 3) << " +- " << fixed(sigma(2), 3) << "  cy "
              << fixed(result.intrinsics[3], 3) << " +- " << fixed(sigma(3), 3) << " px\n";
  }
  for (const calib::RejectedView& r : result.rejected)
    std::cout << "rejected " << r.name << ": " << r.reason << "\n";
  for (const std::string& note : result.notes) std::cout << "note: " << note << "\n";
}

void add_intrinsics(CLI::App& calibrate) {
  auto a = std::make_shared<IntrinsicsArguments>();
  auto* c = calibrate.add_subcommand(
      "intrinsics", "K and lens distortion, with their standard deviations, from board images");
  c->add_option("--images", a->images, "Board photos, a glob such as 'DIR/*.png' (quote it)")
      ->required();
  c->add_option("--board", a->board,
                "chessboard:COLSxROWS:SQUARE_MM or charuco:SXxSY:SQUARE_MM:MARKER_MM:DICT")
      ->required();
  c->add_option("--out,-o", a->out, "Camera-only rig JSON to write (facetlab.rig/1)")->required();
  c->add_option("--model", a->model, "Distortion coefficients: 5, 8, or auto (cross-validated)")
      ->capture_default_str();
  c->add_option("--yaml", a->yaml, "Also write the intrinsics as OpenCV FileStorage YAML");
  c->add_flag("--json", a->as_json, "Print the summary as JSON");
  c->callback([a] { run_intrinsics(*a); });
}

struct ScreenArguments {
  std::string image, board, camera, placement, out, rig;
  std::optional<double> hole_radius_mm, laser_radius_mm, wavelength_nm;
  std::vector<double> laser_direction, laser_through;
  bool as_json = false;
};

Eigen::Vector3d vector3_option(const std::vector<double>& v, const char* name) {
  const Eigen::Vector3d out(v.at(0), v.at(1), v.at(2));
  if (!out.allFinite()) throw InputError(located(name, "", "values must be finite"));
  return out;
}

double positive_option(double value, const char* name) {
  if (!(value > 0) || !std::isfinite(value))
    throw InputError(located(name, "", "must be a positive number"));
  return value;
}

// The intrinsics' covariance of a camera file written by `calibrate intrinsics` (empty for
// YAML or a hand-written rig).
Eigen::MatrixXd camera_covariance(const std::string& path, const rig::Camera& camera) {
  if (!ends_with_ignoring_case(path, ".json")) return {};
  const json document = parse_json_text(read_text_file(path), path);
  const auto c = document.find("calibration");
  if (c == document.end() || !c->contains("covariance")) return {};
  const json& rows = (*c)["covariance"];
  const int n = 4 + static_cast<int>(camera.distortion.size());
  if (!rows.is_array() || static_cast<int>(rows.size()) != n) return {};
  Eigen::MatrixXd out(n, n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      const json& v = rows[static_cast<size_t>(i)][static_cast<size_t>(j)];
      if (!v.is_number()) return {};
      out(i, j) = v.get<double>();
    }
  }
  return out;
}

void run_screen(const ScreenArguments& a) {
  const render::BoardSpec spec = render::parse_board_spec(a.board);
  const rig::Camera intrinsics = calib::read_camera_any(a.camera);
  const Eigen::MatrixXd covariance = camera_covariance(a.camera, intrinsics);
  const render::BoardPlacement placement = calib::read_placement_file(a.placement);
  std::optional<rig::Rig> old;
  if (!a.rig.empty()) old = rig::read_rig_file(a.rig);
  rig::Rig rig;
  if (old) rig = *old;
  if (!old && (!a.hole_radius_mm || !a.laser_radius_mm)) {
    throw InputError(located("calibrate screen", "",
                             "without --rig, give --hole-radius-mm and --laser-radius-mm"));
  }
  if (a.hole_radius_mm)
    rig.screen.hole_radius_mm = positive_option(*a.hole_radius_mm, "--hole-radius-mm");
  if (a.laser_radius_mm)
    rig.laser.radius_mm = positive_option(*a.laser_radius_mm, "--laser-radius-mm");
  if (a.wavelength_nm)
    rig.laser.wavelength_nm = positive_option(*a.wavelength_nm, "--wavelength-nm");
  if (!a.laser_direction.empty()) {
    const Eigen::Vector3d d = vector3_option(a.laser_direction, "--laser-direction");
    if (!(d.norm() > 0)) throw InputError(located("--laser-direction", "", "must not be zero"));
    rig.laser.direction_in_rig = d.normalized();
  }
  if (!a.laser_through.empty())
    rig.laser.through_in_rig = vector3_option(a.laser_through, "--laser-through");

  calib::ScreenPoseOptions options;
  if (old) options.prior_camera_centre_in_rig = old->camera.rig_from_camera_translation_mm;
  const cv::Mat image = read_image(a.image);
  const calib::ScreenPoseResult pose =
      calib::calibrate_screen_pose(image, spec, intrinsics, covariance, placement,
                                   rig::stone_center_in_rig(rig), options, a.image);
  rig.camera = intrinsics;
  rig.camera.rig_from_camera_rotation = pose.rig_from_camera_rotation;
  rig.camera.rig_from_camera_translation_mm = pose.rig_from_camera_translation_mm;
  rig.screen.kind = forward::Screen::Kind::kPlane;
  rig.screen.point_in_rig = pose.screen_point_in_rig;
  rig.screen.normal_in_rig = pose.screen_normal_in_rig;
  json document = rig::rig_to_json(rig);
  rig::rig_from_json(document, a.out);  // the rig reader's geometry checks, before writing
  document["calibration"] = {{"screen", calib::screen_pose_to_json(pose, spec, placement)}};
  write_file_atomically(a.out, dump_json(document));
  if (a.as_json) {
    std::cout << document["calibration"].dump(2) << "\n";
    return;
  }
  std::cout << pose.corners << " corners, RMS " << fixed(pose.rms_px, 3) << " px; camera centre ("
            << fixed(pose.rig_from_camera_translation_mm.x(), 3) << ", "
            << fixed(pose.rig_from_camera_translation_mm.y(), 3) << ", "
            << fixed(pose.rig_from_camera_translation_mm.z(), 3) << ") mm +- "
            << fixed(pose.camera_centre_sigma_mm, 4) << " mm, rotation +- "
            << fixed(pose.camera_rotation_sigma_deg, 5) << " deg; corner listing: " << pose.ordering
            << "\n";
}

void add_screen(CLI::App& calibrate) {
  auto a = std::make_shared<ScreenArguments>();
  auto* c = calibrate.add_subcommand(
      "screen", "The screen's and the camera's pose in the rig frame from a board on the screen");
  c->add_option("--image", a->image, "Photo of the board on the screen")->required();
  c->add_option("--board", a->board,
                "chessboard:COLSxROWS:SQUARE_MM or charuco:SXxSY:SQUARE_MM:MARKER_MM:DICT")
      ->required();
  c->add_option("--camera", a->camera,
                "Intrinsics: rig JSON (calibrate intrinsics) or OpenCV YAML (.yaml/.yml)")
      ->required();
  c->add_option("--board-in-rig", a->placement,
                "PLACEMENT.json: {origin, x_axis, y_axis} of the board in the rig frame")
      ->required();
  c->add_option("--out,-o", a->out, "Rig JSON to write (facetlab.rig/1)")->required();
  c->add_option("--rig", a->rig,
                "Existing rig: keeps its laser, hole and stone pose; its camera resolves a "
                "symmetric chessboard");
  c->add_option("--hole-radius-mm", a->hole_radius_mm,
                "Radius of the laser's hole in the screen (mm)");
  c->add_option("--laser-radius-mm", a->laser_radius_mm, "Laser beam radius (mm)");
  c->add_option("--wavelength-nm", a->wavelength_nm, "Laser wavelength (nm; default 632.8)");
  c->add_option("--laser-direction", a->laser_direction,
                "Laser travel direction X Y Z (rig frame; default 0 0 -1)")
      ->expected(3);
  c->add_option("--laser-through", a->laser_through,
                "A point on the laser axis X Y Z (mm; default 0 0 0)")
      ->expected(3);
  c->add_flag("--json", a->as_json, "Print the summary as JSON");
  c->callback([a] { run_screen(*a); });
}

struct CheckArguments {
  std::string images, board, out, model = "auto";
  bool as_json = false;
};

void run_check(const CheckArguments& a) {
  const render::BoardSpec spec = render::parse_board_spec(a.board);
  calib::CheckOptions options;
  options.intrinsics.model = parse_model(a.model);
  const calib::CheckResult result = calib::check_calibration(read_images(a.images), spec, options);
  const json document = calib::check_to_json(result, spec);
  write_file_atomically(a.out, dump_json(document));
  if (a.as_json) {
    json summary = document;
    summary.erase("full");
    summary.erase("halves");
    summary["agreement"].erase("grid");
    std::cout << summary.dump(2) << "\n";
  } else {
    std::cout << (result.pass ? "pass" : "FAIL") << ": halves agree to "
              << fixed(result.max_agreement_ratio, 2)
              << "x their summed sigmas (limit 1.5); outliers "
              << fixed(100 * result.outlier_fraction, 2) << " % (limit 3 %); residual sigma "
              << fixed(result.residual_sigma_px, 3) << " px vs corner noise "
              << fixed(result.corner_noise_px, 3) << " px\n";
    for (const std::string& f : result.failures) std::cout << "  " << f << "\n";
  }
}

void add_check(CLI::App& calibrate) {
  auto a = std::make_shared<CheckArguments>();
  auto* c = calibrate.add_subcommand(
      "check", "Split-half cross-validation: is the calibration good enough?");
  c->add_option("--images", a->images, "Board photos, a glob such as 'DIR/*.png' (quote it)")
      ->required();
  c->add_option("--board", a->board,
                "chessboard:COLSxROWS:SQUARE_MM or charuco:SXxSY:SQUARE_MM:MARKER_MM:DICT")
      ->required();
  c->add_option("--out,-o", a->out, "Check JSON to write (facetlab.calibration_check/1)")
      ->required();
  c->add_option("--model", a->model, "Distortion coefficients: 5, 8, or auto (cross-validated)")
      ->capture_default_str();
  c->add_flag("--json", a->as_json, "Print the summary as JSON");
  c->callback([a] { run_check(*a); });
}

}  // namespace

void add_calibrate_command(CLI::App& app) {
  auto* calibrate = app.add_subcommand("calibrate", "Calibrate the rig from board images");
  calibrate->require_subcommand(1);
  add_intrinsics(*calibrate);
  add_screen(*calibrate);
  add_check(*calibrate);
}

}  // namespace facetlab::cli
