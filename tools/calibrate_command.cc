#include "tools/calibrate_command.h"

#include <glob.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "calib/calib_json.h"
#include "calib/camera_io.h"
#include "calib/intrinsics.h"
#include "calib/screen_pose.h"
#include "calib/split_check.h"
#include "rig/rig_json.h"
#include "tools/command_options.h"
#include "tools/command_provenance.h"
#include "tools/elapsed.h"
#include "tools/file_names.h"
#include "tools/report_format.h"
#include "util/atomic_file.h"
#include "util/error.h"
#include "util/json_access.h"
#include "util/provenance.h"
#include "vision/png_structure.h"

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

// A damaged PNG is refused with one line before OpenCV (and libpng) see it.
cv::Mat read_image(const std::string& path) {
  const std::string bytes = read_text_file(path);
  if (vision::is_png(bytes)) vision::check_png_structure(bytes, path);
  const std::vector<unsigned char> buffer(bytes.begin(), bytes.end());
  cv::Mat image = cv::imdecode(buffer, cv::IMREAD_UNCHANGED);
  if (image.empty()) throw InputError(located(path, "", "not an image OpenCV can read"));
  return image;
}

std::vector<calib::NamedImage> read_images(const std::vector<std::string>& paths) {
  std::vector<calib::NamedImage> images;
  for (const std::string& path : paths) images.push_back({path, read_image(path)});
  return images;
}

const char* const kBoardHelp =
    "chessboard:COLSxROWS:SQUARE_MM or charuco:SXxSY:SQUARE_MM:MARKER_MM:DICT";
const char* const kImagesHelp = "Board photos, a glob such as 'DIR/*.png' (quote it)";
const char* const kModelHelp = "Distortion coefficients: 5, 8, or auto (cross-validated)";

void add_model_option(CLI::App* command, std::string* model) {
  command->add_option("--model", *model, kModelHelp)
      ->capture_default_str()
      ->check(CLI::IsMember({"auto", "5", "8"}));
}

calib::DistortionModel parse_model(const std::string& text) {
  if (text == "auto") return calib::DistortionModel::kAuto;
  if (text == "5") return calib::DistortionModel::kFive;
  if (text == "8") return calib::DistortionModel::kEight;
  throw InputError(located("--model", "", "'" + text + "' must be auto, 5 or 8"));
}

struct IntrinsicsArguments {
  std::string images, board, out, yaml, model = "auto";
  OutputStyle style;
  const CLI::App* command = nullptr;  // for the provenance of the camera file
};

std::string intrinsics_text(const calib::IntrinsicsResult& result) {
  std::ostringstream out;
  out << result.views.size() << " views used, " << result.rejected.size() << " rejected; "
      << result.intrinsics.size() - 4 << " distortion coefficients; RMS " << fixed(result.rms_px, 3)
      << " px\n";
  const auto sigma = [&](int i) { return std::sqrt(result.covariance(i, i)); };
  if (result.covariance.rows() >= 4) {
    out << "fx " << fixed(result.intrinsics[0], 3) << " +- " << fixed(sigma(0), 3) << "  fy "
        << fixed(result.intrinsics[1], 3) << " +- " << fixed(sigma(1), 3) << "  cx "
        << fixed(result.intrinsics[2], 3) << " +- " << fixed(sigma(2), 3) << "  cy "
        << fixed(result.intrinsics[3], 3) << " +- " << fixed(sigma(3), 3) << " px\n";
  }
  for (const calib::RejectedView& r : result.rejected)
    out << "rejected " << r.name << ": " << r.reason << "\n";
  for (const std::string& note : result.notes) out << "note: " << note << "\n";
  return out.str();
}

void run_intrinsics(const IntrinsicsArguments& a) {
  check_output_file("--out", a.out);
  check_output_file("--yaml", a.yaml);
  const render::BoardSpec spec = render::parse_board_spec(a.board);
  calib::IntrinsicsOptions options;
  options.model = parse_model(a.model);
  const std::vector<std::string> paths = expand_glob(a.images);
  const std::vector<calib::NamedImage> images = read_images(paths);
  progress(a.style, "calibrating from " + std::to_string(images.size()) + " board images");
  const auto start = std::chrono::steady_clock::now();
  const calib::IntrinsicsResult result = calib::calibrate_intrinsics(images, spec, options);
  detail(a.style, "calibrated in " + fixed(seconds_since(start), 1) + " s");
  const json document = with_provenance(calib::intrinsics_to_json(result, spec),
                                        command_provenance(*a.command, paths));
  const std::string yaml = a.yaml.empty() ? "" : rig::intrinsics_to_opencv_yaml(result.camera);
  write_file_atomically(a.out, dump_json(document));
  if (!a.yaml.empty()) write_file_atomically(a.yaml, yaml);
  json summary = document["calibration"];
  summary["outputs"] = {a.out};
  if (!a.yaml.empty()) summary["outputs"].push_back(a.yaml);
  print_summary(
      a.style,
      intrinsics_text(result) + "wrote " + a.out + (a.yaml.empty() ? "" : " and " + a.yaml) + "\n",
      summary);
}

void add_intrinsics(CLI::App& calibrate) {
  auto a = std::make_shared<IntrinsicsArguments>();
  auto* c = calibrate.add_subcommand(
      "intrinsics", "K and lens distortion, with their standard deviations, from board images");
  a->command = c;
  c->add_option("--images", a->images, kImagesHelp)->required();
  c->add_option("--board", a->board, kBoardHelp)->required();
  c->add_option("--out,-o", a->out, "Camera-only rig JSON to write (facetlab.rig/1)")->required();
  add_model_option(c, &a->model);
  c->add_option("--yaml", a->yaml, "Also write the intrinsics as OpenCV FileStorage YAML");
  add_output_flags(c, &a->style);
  c->callback([a] { run_intrinsics(*a); });
}

struct ScreenArguments {
  std::string image, board, camera, placement, out, rig;
  std::optional<double> hole_radius_mm, laser_radius_mm, wavelength_nm;
  std::vector<double> laser_direction, laser_through;
  OutputStyle style;
  const CLI::App* command = nullptr;  // for the provenance of the rig
};

Eigen::Vector3d vector3(const std::vector<double>& v) {
  return Eigen::Vector3d(v.at(0), v.at(1), v.at(2));
}

// What the options say alone, before any file is read.
void check_screen_arguments(const ScreenArguments& a) {
  check_output_file("--out", a.out);
  if (a.rig.empty() && (!a.hole_radius_mm || !a.laser_radius_mm)) {
    throw InputError(located("calibrate screen", "",
                             "without --rig, give --hole-radius-mm and --laser-radius-mm"));
  }
  if (!a.laser_direction.empty() && !(vector3(a.laser_direction).norm() > 0))
    throw InputError(located("--laser-direction", "", "must not be zero"));
}

// The rig's laser and hole from --rig, overridden by the options given.
void apply_laser_options(const ScreenArguments& a, rig::Rig* rig) {
  if (a.hole_radius_mm) rig->screen.hole_radius_mm = *a.hole_radius_mm;
  if (a.laser_radius_mm) rig->laser.radius_mm = *a.laser_radius_mm;
  if (a.wavelength_nm) rig->laser.wavelength_nm = *a.wavelength_nm;
  if (!a.laser_direction.empty())
    rig->laser.direction_in_rig = vector3(a.laser_direction).normalized();
  if (!a.laser_through.empty()) rig->laser.through_in_rig = vector3(a.laser_through);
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

std::string screen_text(const calib::ScreenPoseResult& pose) {
  std::ostringstream out;
  out << pose.corners << " corners, RMS " << fixed(pose.rms_px, 3) << " px; camera centre ("
      << fixed(pose.rig_from_camera_translation_mm.x(), 3) << ", "
      << fixed(pose.rig_from_camera_translation_mm.y(), 3) << ", "
      << fixed(pose.rig_from_camera_translation_mm.z(), 3) << ") mm +- "
      << fixed(pose.camera_centre_sigma_mm, 4) << " mm, rotation +- "
      << fixed(pose.camera_rotation_sigma_deg, 5) << " deg; corner listing: " << pose.ordering
      << "\n";
  return out.str();
}

void run_screen(const ScreenArguments& a) {
  check_screen_arguments(a);
  const render::BoardSpec spec = render::parse_board_spec(a.board);
  const rig::Camera intrinsics = calib::read_camera_any(a.camera);
  const Eigen::MatrixXd covariance = camera_covariance(a.camera, intrinsics);
  const render::BoardPlacement placement = calib::read_placement_file(a.placement);
  std::vector<std::string> inputs = {a.camera, a.placement};
  std::optional<rig::Rig> old;
  if (!a.rig.empty()) {
    old = rig::read_rig_file(a.rig);
    inputs.push_back(a.rig);
  }
  rig::Rig rig;
  if (old) rig = *old;
  apply_laser_options(a, &rig);

  calib::ScreenPoseOptions options;
  if (old) options.prior_camera_centre_in_rig = old->camera.rig_from_camera_translation_mm;
  const cv::Mat image = read_image(a.image);
  inputs.push_back(a.image);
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
  document = with_provenance(document, command_provenance(*a.command, inputs));
  write_file_atomically(a.out, dump_json(document));
  json summary = document["calibration"];
  summary["outputs"] = {a.out};
  print_summary(a.style, screen_text(pose) + "wrote " + a.out + "\n", summary);
}

void add_screen(CLI::App& calibrate) {
  auto a = std::make_shared<ScreenArguments>();
  auto* c = calibrate.add_subcommand(
      "screen", "The screen's and the camera's pose in the rig frame from a board on the screen");
  a->command = c;
  c->add_option("--image", a->image, "Photo of the board on the screen")->required();
  c->add_option("--board", a->board, kBoardHelp)->required();
  c->add_option("--camera", a->camera,
                "Intrinsics: rig JSON (calibrate intrinsics) or OpenCV YAML (.yaml/.yml)")
      ->required();
  c->add_option("--board-in-rig", a->placement,
                "Placement JSON: the board's origin and axes in the rig frame")
      ->required();
  c->add_option("--out,-o", a->out, "Rig JSON to write (facetlab.rig/1)")->required();
  c->add_option("--rig", a->rig,
                "Existing rig: keeps its laser, hole and stone pose; its camera resolves a "
                "symmetric chessboard");
  c->add_option("--hole-radius-mm", a->hole_radius_mm,
                "Radius of the laser's hole in the screen, mm, > 0")
      ->check(positive_number());
  c->add_option("--laser-radius-mm", a->laser_radius_mm, "Laser beam radius, mm, > 0")
      ->check(positive_number());
  c->add_option("--wavelength-nm", a->wavelength_nm,
                "Laser wavelength, nm, 200 to 2000 (default 632.8)")
      ->check(number_between(200, 2000));
  c->add_option("--laser-direction", a->laser_direction,
                "Laser travel direction X Y Z, rig frame, not zero (default 0 0 -1)")
      ->expected(3)
      ->check(finite_number());
  c->add_option("--laser-through", a->laser_through,
                "A point on the laser axis X Y Z, mm (default 0 0 0)")
      ->expected(3)
      ->check(finite_number());
  add_output_flags(c, &a->style);
  c->callback([a] { run_screen(*a); });
}

struct CheckArguments {
  std::string images, board, out, model = "auto";
  OutputStyle style;
  const CLI::App* command = nullptr;  // for the provenance of the check
};

std::string check_text(const calib::CheckResult& result) {
  std::ostringstream out;
  out << (result.pass ? "pass" : "FAIL") << ": halves agree to "
      << fixed(result.max_agreement_ratio, 2) << "x their summed sigmas (limit 1.5); outliers "
      << fixed(100 * result.outlier_fraction, 2) << " % (limit 3 %); residual sigma "
      << fixed(result.residual_sigma_px, 3) << " px vs corner noise "
      << fixed(result.corner_noise_px, 3) << " px\n";
  for (const std::string& f : result.failures) out << "  " << f << "\n";
  return out.str();
}

void run_check(const CheckArguments& a) {
  check_output_file("--out", a.out);
  const render::BoardSpec spec = render::parse_board_spec(a.board);
  calib::CheckOptions options;
  options.intrinsics.model = parse_model(a.model);
  const std::vector<std::string> paths = expand_glob(a.images);
  const std::vector<calib::NamedImage> images = read_images(paths);
  progress(a.style, "checking with " + std::to_string(images.size()) + " board images");
  const auto start = std::chrono::steady_clock::now();
  const calib::CheckResult result = calib::check_calibration(images, spec, options);
  detail(a.style, "checked in " + fixed(seconds_since(start), 1) + " s");
  const json document =
      with_provenance(calib::check_to_json(result, spec), command_provenance(*a.command, paths));
  write_file_atomically(a.out, dump_json(document));
  json summary = document;
  summary.erase("full");
  summary.erase("halves");
  summary.erase("provenance");
  summary["agreement"].erase("grid");
  summary["outputs"] = {a.out};
  print_summary(a.style, check_text(result) + "wrote " + a.out + "\n", summary);
}

void add_check(CLI::App& calibrate) {
  auto a = std::make_shared<CheckArguments>();
  auto* c = calibrate.add_subcommand(
      "check", "Split-half cross-validation: is the calibration good enough?");
  a->command = c;
  c->add_option("--images", a->images, kImagesHelp)->required();
  c->add_option("--board", a->board, kBoardHelp)->required();
  c->add_option("--out,-o", a->out, "Check JSON to write (facetlab.calibration_check/1)")
      ->required();
  add_model_option(c, &a->model);
  add_output_flags(c, &a->style);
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
