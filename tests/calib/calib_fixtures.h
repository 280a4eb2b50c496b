#pragma once

// Calibration images rendered with known truth (render::render_board): a small camera,
// random hand-held board poses that fill its view, and the true corners to compare with.

#include <Eigen/Geometry>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "calib/intrinsics.h"
#include "render/board_renderer.h"
#include "rig/rig.h"

namespace facetlab::calib::testing {

// 640 x 480, f = 600 px, a mild barrel lens (5 coefficients).
inline rig::Camera small_camera() {
  rig::Camera camera;
  camera.width_px = 640;
  camera.height_px = 480;
  camera.k_matrix << 600, 0, 322.5, 0, 602, 237.25, 0, 0, 1;
  camera.distortion = {-0.12, 0.05, 0.0006, -0.0004, 0.0};
  return camera;
}

// The same size with a wide-angle lens (f = 330 px, image corners at r = 1.2) whose
// distortion is rational (8 coefficients).
inline rig::Camera rational_camera() {
  rig::Camera camera = small_camera();
  camera.k_matrix << 330, 0, 321.5, 0, 331, 238.5, 0, 0, 1;
  camera.distortion = {0.1, 0.0, 0.0003, -0.0002, 0.0, 0.5, 0.0, 0.0};
  return camera;
}

inline rig::Rig rig_of(const rig::Camera& camera) {
  rig::Rig rig;
  rig.camera = camera;
  return rig;
}

struct RenderedView {
  calib::NamedImage image;
  render::BoardPlacement placement;
  std::vector<std::optional<Eigen::Vector2d>> true_corners;
};

inline render::SensorSettings board_sensor() {
  render::SensorSettings sensor;
  sensor.bits = 8;
  sensor.noise = true;
  return sensor;
}

// One board pose: centre at (x, y) in the normalised image at distance z_mm, tilted and
// turned. The camera sits at the rig origin looking along +z.
inline RenderedView render_view(const rig::Camera& camera, const render::BoardSpec& spec,
                                const Eigen::Vector3d& centre_mm, double tilt_deg, double turn_deg,
                                std::uint64_t seed, const std::string& name, double blur_px = 0.8) {
  render::BoardRenderOptions options;
  options.blur_sigma_px = blur_px;
  options.supersample = 8;
  RenderedView view;
  view.placement = render::board_facing_camera(rig_of(camera), spec, centre_mm, tilt_deg, turn_deg);
  render::BoardImage image =
      render::render_board(camera, spec, view.placement, options, board_sensor(), seed);
  view.image = {name, image.image};
  view.true_corners = image.corner_pixels;
  return view;
}

// Whether every corner of the board at this placement lands 8 px or more inside the image.
inline bool board_inside_image(const rig::Camera& camera, const render::BoardSpec& spec,
                               const render::BoardPlacement& placement) {
  const rig::PinholeCamera<double> pinhole = rig::pinhole_camera(camera);
  for (const Eigen::Vector2d& c : render::board_corners_mm(spec)) {
    const Eigen::Vector3d point =
        placement.origin_in_rig + c.x() * placement.x_axis_in_rig + c.y() * placement.y_axis_in_rig;
    Eigen::Vector2d pixel;
    if (!rig::project_to_pixel(pinhole, point, &pixel)) return false;
    if (pixel.x() < 8 || pixel.y() < 8 || pixel.x() > camera.width_px - 9 ||
        pixel.y() > camera.height_px - 9) {
      return false;
    }
  }
  return true;
}

// `count` random views of the board at 300-420 mm (scaled by fx / 600 px, so that the
// board's image has the same size for every focal length), spread over the image, tilted
// 15-40 deg about a random direction; poses that put a corner off the image are drawn again.
inline std::vector<RenderedView> random_views(const rig::Camera& camera,
                                              const render::BoardSpec& spec, int count,
                                              std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double scale = camera.k_matrix(0, 0) / 600.0;
  const double half_field_x = camera.width_px / (2 * camera.k_matrix(0, 0));
  const double half_field_y = camera.height_px / (2 * camera.k_matrix(1, 1));
  std::vector<RenderedView> views;
  while (static_cast<int>(views.size()) < count) {
    const double z = (300 + 120 * unit(rng)) * scale;
    const double x = (2 * unit(rng) - 1) * 0.7 * half_field_x * z;
    const double y = (2 * unit(rng) - 1) * 0.7 * half_field_y * z;
    const double tilt = (15 + 25 * unit(rng)) * (unit(rng) < 0.5 ? -1 : 1);
    const double turn = 360 * unit(rng);
    const Eigen::Vector3d centre(x, y, z);
    if (!board_inside_image(
            camera, spec, render::board_facing_camera(rig_of(camera), spec, centre, tilt, turn))) {
      continue;
    }
    const int v = static_cast<int>(views.size());
    views.push_back(render_view(camera, spec, centre, tilt, turn,
                                seed * 1000 + static_cast<std::uint64_t>(v),
                                "view" + std::to_string(v) + ".png"));
  }
  return views;
}

inline std::vector<calib::NamedImage> images_of(const std::vector<RenderedView>& views) {
  std::vector<calib::NamedImage> out;
  for (const RenderedView& v : views) out.push_back(v.image);
  return out;
}

inline std::vector<double> true_intrinsics(const rig::Camera& camera, int coefficients) {
  std::vector<double> v = {camera.k_matrix(0, 0), camera.k_matrix(1, 1), camera.k_matrix(0, 2),
                           camera.k_matrix(1, 2)};
  for (int i = 0; i < coefficients; ++i) {
    v.push_back(i < static_cast<int>(camera.distortion.size())
                    ? camera.distortion[static_cast<size_t>(i)]
                    : 0.0);
  }
  return v;
}

// The 9x6 chessboard of 20 mm squares the intrinsics tests photograph.
inline const render::BoardSpec& chessboard() {
  static const render::BoardSpec spec = render::parse_board_spec("chessboard:9x6:20");
  return spec;
}

}  // namespace facetlab::calib::testing
