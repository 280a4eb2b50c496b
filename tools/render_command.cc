#include "tools/render_command.h"

#include <CLI/CLI.hpp>
#include <Eigen/Core>
#include <algorithm>
#include <cctype>
#include <iostream>
#include <limits>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <utility>
#include <vector>

#include "forward/scene_json.h"
#include "forward/stone_file.h"
#include "forward/tracer.h"
#include "render/board_renderer.h"
#include "render/photo_renderer.h"
#include "render/render_truth.h"
#include "rig/rig_json.h"
#include "tools/command_options.h"
#include "tools/command_provenance.h"
#include "tools/file_names.h"
#include "util/atomic_file.h"
#include "util/error.h"
#include "util/json_access.h"
#include "util/provenance.h"
#include "vision/detect_photo.h"

namespace facetlab::cli {
namespace {

// Seeds of std::mt19937_64: whole numbers from 0 (a negative one is refused, not wrapped).
const CLI::Validator kSeedRange = whole_number_between(0, std::numeric_limits<long long>::max());

struct RenderArguments {
  std::string stone_path;
  std::string rig_path;
  std::string scene_path;
  std::string out_path;
  std::string truth_path;
  std::string mask_path;
  std::string noise = "on";
  std::uint64_t seed = 1;
  double girdle_diameter_mm = forward::AscOptions{}.girdle_diameter_mm;
  double peak_fraction = 0.0;      // > 0: choose the exposure from the light
  double saturate_fraction = 0.0;  // > 0: expose so that this fraction of the traces clips
  std::string beam_profile = "flat-top";
  render::BeamProfile profile;
  render::RenderOptions render;
  render::SensorSettings sensor;
  OutputStyle style;
  const CLI::App* command = nullptr;  // for the provenance of the truth
};

// The photo options both render commands take: --out, --truth, --bits, --noise and the
// black level the bit depth leaves room for.
void check_photo_arguments(const std::string& out_path, const std::string& truth_path,
                           const render::SensorSettings& sensor, const std::string& noise) {
  if (!ends_with_ignoring_case(out_path, ".png")) {
    throw InputError(located(out_path, "", "--out writes PNG: the file name must end in .png"));
  }
  check_output_file("--out", out_path);
  check_output_file("--truth", truth_path);
  if (sensor.bits != 8 && sensor.bits != 16) {
    throw InputError(located("--bits", std::to_string(sensor.bits), "must be 8 or 16"));
  }
  if (noise != "on" && noise != "off") {
    throw InputError(located("--noise", noise, "must be on or off"));
  }
  const double top_code = sensor.bits == 8 ? 255.0 : 65535.0;
  if (sensor.black_level_dn >= top_code) {
    throw InputError(located("--black-level-dn", std::to_string(sensor.black_level_dn),
                             "must be below the top code " + std::to_string(int(top_code)) +
                                 " of --bits " + std::to_string(sensor.bits)));
  }
}

// The photo of the camera's size that --mask names; one convention with detect's --mask:
// black (0) pixels are occluded, any other value is seen. Returned as 0 / 255.
cv::Mat read_mask(const std::string& path, const rig::Camera& camera) {
  const cv::Mat image = vision::decode_image(read_text_file(path), path);
  std::vector<cv::Mat> planes;
  cv::split(image, planes);
  cv::Mat mask = planes[0] != 0;
  for (std::size_t i = 1; i < planes.size() && i < 3; ++i) mask |= planes[i] != 0;
  if (mask.cols != camera.width_px || mask.rows != camera.height_px) {
    throw InputError(located(
        path, "",
        "mask is " + std::to_string(mask.cols) + "x" + std::to_string(mask.rows) + ", the camera " +
            std::to_string(camera.width_px) + "x" + std::to_string(camera.height_px)));
  }
  return mask;
}

std::string encode_png(const cv::Mat& image, const std::string& path) {
  std::vector<unsigned char> buffer;
  if (!cv::imencode(".png", image, buffer)) {
    throw InputError(located(path, "", "PNG encoding failed"));
  }
  return std::string(buffer.begin(), buffer.end());
}

void run_render(const RenderArguments& arguments) {
  RenderArguments a = arguments;
  // Checked before any file is read (the numeric ranges and the exposure options' conflicts
  // when the options are parsed).
  check_photo_arguments(a.out_path, a.truth_path, a.sensor, a.noise);
  a.profile.kind = render::parse_beam_profile(a.beam_profile, "--beam-profile");
  a.sensor.noise = a.noise == "on";
  render::validate_sensor(a.sensor);
  const rig::Rig rig = rig::read_rig_file(a.rig_path);
  if (!a.mask_path.empty()) a.render.mask = read_mask(a.mask_path, rig.camera);
  render::validate_render_options(a.render, rig.camera);
  forward::AscOptions asc;
  asc.girdle_diameter_mm = a.girdle_diameter_mm;
  const forward::Stone stone = forward::read_stone_file(a.stone_path, asc);
  const forward::Scene scene =
      a.scene_path.empty() ? rig::scene_for_rig(rig) : forward::read_scene_file(a.scene_path);
  forward::TraceOptions trace_options;
  trace_options.record_tree = a.profile.kind != render::BeamProfileKind::kFlatTop;
  const forward::TraceResult result = forward::trace_scene(stone, scene, trace_options);
  a.render.beam_profiles = render::exit_beam_profiles(stone, scene, result, a.profile);
  render::RenderedLight light = render::render_light(rig, result, a.render);
  if (a.peak_fraction > 0) {
    a.sensor.exposure_s = render::exposure_for_peak(light, a.sensor, a.peak_fraction);
  }
  if (a.saturate_fraction > 0) {
    a.sensor.exposure_s =
        render::exposure_for_saturated_fraction(light, a.sensor, a.saturate_fraction);
  }
  const render::Photo photo = render::photograph(std::move(light), a.render, a.sensor, a.seed);

  render::RenderRecord record;
  record.rig = &rig;
  record.scene = &scene;
  record.result = &result;
  record.light = &photo.light;
  record.options = a.render;
  record.sensor = a.sensor;
  record.seed = a.seed;
  record.mask_path = a.mask_path;
  record.beam_profile = a.profile;
  const std::string png = encode_png(photo.image, a.out_path);
  std::vector<std::string> inputs = {a.stone_path, a.rig_path};
  if (!a.scene_path.empty()) inputs.push_back(a.scene_path);
  if (!a.mask_path.empty()) inputs.push_back(a.mask_path);
  const std::string truth = dump_json(with_provenance(render::render_truth_to_json(record),
                                                      command_provenance(*a.command, inputs)));
  write_file_atomically(a.out_path, png);
  write_file_atomically(a.truth_path, truth);
  const auto visible = std::count_if(photo.light.traces.begin(), photo.light.traces.end(),
                                     [](const render::RenderedTrace& t) { return t.visible; });
  print_summary(a.style,
                "rendered " + std::to_string(result.exit_beams.size()) + " exit beams, " +
                    std::to_string(visible) + " visible; wrote " + a.out_path + " and " +
                    a.truth_path + "\n",
                {{"exit_beams", result.exit_beams.size()},
                 {"visible_traces", visible},
                 {"exposure_s", a.sensor.exposure_s},
                 {"outputs", {a.out_path, a.truth_path}}});
}

struct BoardArguments {
  std::string rig_path;
  std::string board;
  std::string out_path;
  std::string truth_path;
  std::vector<double> pose;  // centre x y z (mm), tilt, turn (deg)
  std::string noise = "on";
  std::uint64_t seed = 1;
  render::BoardRenderOptions render;
  render::SensorSettings sensor;
  OutputStyle style;
  const CLI::App* command = nullptr;  // for the provenance of the truth
};

void run_render_board(const BoardArguments& arguments) {
  BoardArguments a = arguments;
  check_photo_arguments(a.out_path, a.truth_path, a.sensor, a.noise);
  if (!a.pose.empty() && a.pose.size() != 5) {
    throw InputError(located("--pose", "", "expected 5 numbers: X Y Z TILT_DEG TURN_DEG"));
  }
  a.sensor.noise = a.noise == "on";
  render::validate_sensor(a.sensor);
  const render::BoardSpec spec = render::parse_board_spec(a.board);
  const rig::Rig rig = rig::read_rig_file(a.rig_path);
  const render::BoardPlacement placement =
      a.pose.empty()
          ? render::board_on_screen(rig, spec)
          : render::board_facing_camera(rig, spec, Eigen::Vector3d(a.pose[0], a.pose[1], a.pose[2]),
                                        a.pose[3], a.pose[4]);
  const render::BoardImage image =
      render::render_board(rig.camera, spec, placement, a.render, a.sensor, a.seed);
  nlohmann::json truth = render::board_truth_to_json(rig.camera, spec, placement, image, a.seed);
  truth["sensor"] = render::sensor_to_json(a.sensor);
  truth = with_provenance(truth, command_provenance(*a.command, {a.rig_path}));
  const std::string png = encode_png(image.image, a.out_path);
  write_file_atomically(a.out_path, png);
  write_file_atomically(a.truth_path, dump_json(truth));
  print_summary(a.style, "wrote " + a.out_path + " and " + a.truth_path + "\n",
                {{"outputs", {a.out_path, a.truth_path}}});
}

void add_render_board(CLI::App& app) {
  auto* board = app.add_subcommand(
      "render-board",
      "Photograph a chessboard or ChArUco board on the screen or hand-held, with true corners");
  auto a = std::make_shared<BoardArguments>();
  a->command = board;
  a->sensor.bits = 8;
  board->add_option("--rig", a->rig_path, "Rig JSON (facetlab.rig/1)")->required();
  board
      ->add_option("--board", a->board,
                   "chessboard:COLSxROWS:SQUARE_MM or charuco:SXxSY:SQUARE_MM:MARKER_MM:DICT")
      ->required();
  board->add_option("--out,-o", a->out_path, "Photo to write (.png)")->required();
  board->add_option("--truth", a->truth_path, "Truth JSON to write (facetlab.board_truth/1)")
      ->required();
  board
      ->add_option("--pose", a->pose,
                   "Hand-held board: centre X Y Z (mm, rig frame), tilt and turn (deg); "
                   "default: printed on the plane screen")
      ->expected(5)
      ->check(finite_number());
  board->add_option("--seed", a->seed, "Start of the random noise: the same number, the same photo")
      ->capture_default_str()
      ->check(kSeedRange);
  board->add_option("--bits", a->sensor.bits, "PNG bit depth: 8 or 16")->capture_default_str();
  board->add_option("--noise", a->noise, "Shot and read noise: on or off")->capture_default_str();
  board->add_option("--blur-px", a->render.blur_sigma_px, "Lens blur, Gaussian sigma in px")
      ->capture_default_str()
      ->check(number_between(0, 200));
  board->add_option("--white-e", a->render.white_e, "Photo-electrons from white paper, e-")
      ->capture_default_str()
      ->check(positive_number());
  add_output_flags(board, &a->style);
  board->callback([a] { run_render_board(*a); });
}

}  // namespace

void add_render_command(CLI::App& app) {
  add_render_board(app);
  auto* render = app.add_subcommand(
      "render",
      "Photograph a traced stone through the rig's camera, with the truth (docs/rendering.md)");
  auto a = std::make_shared<RenderArguments>();
  a->command = render;
  // A lit lab: the screen is faintly visible around the spots, and the hole dark.
  a->render.ambient_e_per_px = 30.0;
  render->add_option("--stone", a->stone_path, "Stone JSON or GemCad .asc")->required();
  render->add_option("--rig", a->rig_path, "Rig JSON (facetlab.rig/1): camera, screen, laser")
      ->required();
  render->add_option("--out,-o", a->out_path, "Photo to write (.png)")->required();
  render->add_option("--truth", a->truth_path, "Truth JSON to write (facetlab.render_truth/1)")
      ->required();
  render->add_option("--scene", a->scene_path,
                     "Scene JSON (facetlab.scene/1); default: the rig's laser, screen and pose");
  render
      ->add_option("--seed", a->seed,
                   "Start of the random speckle and noise: the same number, the same photo")
      ->capture_default_str()
      ->check(kSeedRange);
  add_girdle_diameter_option(render, &a->girdle_diameter_mm);
  auto& s = a->sensor;
  CLI::Option* exposure = render->add_option("--exposure-s", s.exposure_s, "Exposure time, s")
                              ->capture_default_str()
                              ->check(positive_number());
  CLI::Option* auto_exposure =
      render
          ->add_option("--auto-exposure", a->peak_fraction,
                       "Instead of --exposure-s: expose so that the brightest pixel collects this "
                       "fraction of the full well (e.g. 0.8; > 1 saturates), dimensionless")
          ->check(number_above_up_to(0, 100))
          ->excludes(exposure);
  render
      ->add_option("--saturate-fraction", a->saturate_fraction,
                   "Instead of --exposure-s and --auto-exposure: expose so that this fraction of "
                   "the visible traces saturate (e.g. 0.7, as lab photos of faint beams are), "
                   "dimensionless")
      ->check(number_above_up_to(0, 1))
      ->excludes(exposure)
      ->excludes(auto_exposure);
  render
      ->add_option("--gain-e-per-j", s.gain_e_per_j,
                   "Photo-electrons per joule of beam energy on the screen, e-/(W s)")
      ->capture_default_str()
      ->check(positive_number());
  render->add_option("--full-well-e", s.full_well_e, "Full-well capacity (saturation), e-")
      ->capture_default_str()
      ->check(number_between(1, 1e12));
  render->add_option("--read-noise-e", s.read_noise_e, "Read noise, e- (standard deviation)")
      ->capture_default_str()
      ->check(non_negative_number());
  render->add_option("--black-level-dn", s.black_level_dn, "Black level, DN")
      ->capture_default_str()
      ->check(non_negative_number());
  render
      ->add_option("--dn-per-e", s.dn_per_e,
                   "Conversion gain, DN/e- (0: the full well fills the range)")
      ->capture_default_str()
      ->check(non_negative_number());
  render->add_option("--bits", s.bits, "PNG bit depth: 8 or 16")->capture_default_str();
  render->add_option("--gamma", s.gamma, "Gamma of the output (1: linear), dimensionless")
      ->capture_default_str()
      ->check(number_between(0.05, 20));
  render->add_option("--noise", a->noise, "Shot and read noise: on or off")->capture_default_str();
  render
      ->add_option("--speckle-grain-px", s.speckle_grain_px,
                   "Laser speckle grain, px (0: no speckle)")
      ->capture_default_str()
      ->check(number_between(0, 1000));
  render
      ->add_option("--beam-profile", a->beam_profile,
                   "The laser's irradiance over its footprint: flat-top or gaussian")
      ->capture_default_str();
  render
      ->add_option("--beam-radius-mm", a->profile.radius_1e2_mm,
                   "Gaussian profile's 1/e^2 radius, mm (0: the footprint's radius)")
      ->check(non_negative_number());
  auto& r = a->render;
  render->add_option("--blur-px", r.blur_sigma_px, "Screen scatter + defocus, Gaussian sigma in px")
      ->capture_default_str()
      ->check(number_between(0, 200));
  render
      ->add_option("--cell-px", r.max_cell_px,
                   "Largest cross-section cell in the image, px (accuracy vs speed)")
      ->capture_default_str()
      ->check(number_between(0.05, 100));
  render
      ->add_option("--ambient-e", r.ambient_e_per_px,
                   "Room light on the screen, photo-electrons per pixel")
      ->capture_default_str()
      ->check(non_negative_number());
  render->add_option("--mask", a->mask_path,
                     "Mask image of the camera's size: black (0) pixels are occluded, others "
                     "seen (the same convention as detect --mask)");
  add_output_flags(render, &a->style);
  render->callback([a] { run_render(*a); });
}

}  // namespace facetlab::cli
