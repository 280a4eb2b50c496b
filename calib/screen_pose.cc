#include "calib/screen_pose.h"

#include <ceres/rotation.h>

#include <Eigen/Dense>
#include <cmath>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "util/atomic_file.h"
#include "util/error.h"
#include "util/json_access.h"
#include "util/math.h"

namespace facetlab::calib {
namespace {

using Eigen::Matrix3d;
using Eigen::MatrixXd;
using Eigen::Vector2d;
using Eigen::Vector3d;
using Eigen::VectorXd;

constexpr double kAxisTolerance = 1e-4;

IntrinsicsVector intrinsics_of(const rig::Camera& camera) {
  IntrinsicsVector v = {camera.k_matrix(0, 0), camera.k_matrix(1, 1), camera.k_matrix(0, 2),
                        camera.k_matrix(1, 2)};
  v.insert(v.end(), camera.distortion.begin(), camera.distortion.end());
  return v;
}

// Listing k of a cols x rows grid: detected corner (i, j) is object corner map(i, j).
// 0 as found, 1 half turn, 2 and 3 mirrors, 4-7 their transposes (square boards only).
Eigen::Vector2i listed_corner(int listing, int i, int j, int cols, int rows) {
  int a = i, b = j;
  if (listing >= 4) std::swap(a, b);
  if (listing % 4 == 1 || listing % 4 == 2) a = cols - 1 - a;
  if (listing % 4 == 1 || listing % 4 == 3) b = rows - 1 - b;
  return {a, b};
}

struct PnpFit {
  BoardPose pose;
  double rms_px = std::numeric_limits<double>::infinity();
  double worst_px = 0.0;
  bool faces_camera = false;  // the object frame's z points away from the camera
};

PnpFit fit_pose(const std::vector<Vector3d>& object, const std::vector<Vector2d>& pixels,
                const rig::Camera& camera) {
  std::vector<cv::Point3f> o;
  std::vector<cv::Point2f> p;
  for (size_t i = 0; i < object.size(); ++i) {
    o.emplace_back(static_cast<float>(object[i].x()), static_cast<float>(object[i].y()), 0.0f);
    p.emplace_back(static_cast<float>(pixels[i].x()), static_cast<float>(pixels[i].y()));
  }
  cv::Mat k(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) k.at<double>(r, c) = camera.k_matrix(r, c);
  }
  const cv::Mat d =
      cv::Mat(camera.distortion.empty() ? std::vector<double>(5, 0.0) : camera.distortion, true);
  cv::Mat rvec, tvec;
  PnpFit fit;
  if (!cv::solvePnP(o, p, k, d, rvec, tvec, false, cv::SOLVEPNP_IPPE)) return fit;
  cv::solvePnPRefineLM(
      o, p, k, d, rvec, tvec,
      cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 100, 1e-12));
  for (int i = 0; i < 3; ++i) {
    fit.pose.angle_axis[i] = rvec.at<double>(i);
    fit.pose.translation_mm[i] = tvec.at<double>(i);
  }
  const rig::PinholeCamera<double> pinhole = rig::pinhole_camera(camera);
  double sse = 0;
  for (size_t i = 0; i < object.size(); ++i) {
    Vector2d q;
    const double e = project_board_point(pinhole, fit.pose, object[i], &q)
                         ? (q - pixels[i]).norm()
                         : std::numeric_limits<double>::infinity();
    sse += e * e;
    fit.worst_px = std::max(fit.worst_px, e);
  }
  fit.rms_px = std::sqrt(sse / static_cast<double>(object.size()));
  Matrix3d r;
  ceres::AngleAxisToRotationMatrix(fit.pose.angle_axis.data(), r.data());
  fit.faces_camera = r.col(2).dot(fit.pose.translation_mm) > 0;
  return fit;
}

// Mean grey of the image at the projected centres of the squares between inner corners
// that the printed pattern makes black, minus that of the white ones: negative when the
// colours fit the pose.
double colour_misfit(const cv::Mat& grey, const render::BoardSpec& spec, const rig::Camera& camera,
                     const BoardPose& pose) {
  const rig::PinholeCamera<double> pinhole = rig::pinhole_camera(camera);
  double black = 0, white = 0;
  int nb = 0, nw = 0;
  for (int j = 0; j + 1 < spec.rows; ++j) {
    for (int i = 0; i + 1 < spec.cols; ++i) {
      Vector2d q;
      const Vector3d centre((i + 0.5) * spec.square_mm, (j + 0.5) * spec.square_mm, 0.0);
      if (!project_board_point(pinhole, pose, centre, &q)) continue;
      const int u = static_cast<int>(std::lround(q.x()));
      const int v = static_cast<int>(std::lround(q.y()));
      if (u < 0 || v < 0 || u >= grey.cols || v >= grey.rows) continue;
      const double value = grey.at<std::uint8_t>(v, u);
      if ((i + j) % 2 == 0) {
        black += value;
        ++nb;
      } else {
        white += value;
        ++nw;
      }
    }
  }
  if (nb == 0 || nw == 0) return 0.0;
  return black / nb - white / nw;
}

Matrix3d rotation_of(const BoardPose& pose) {
  Matrix3d r;
  ceres::AngleAxisToRotationMatrix(pose.angle_axis.data(), r.data());
  return r;
}

struct RigPose {
  Matrix3d rotation;
  Vector3d translation;
};

RigPose rig_from_camera(const render::BoardPlacement& placement,
                        const BoardPose& camera_from_board) {
  Matrix3d rig_from_board;
  rig_from_board.col(0) = placement.x_axis_in_rig;
  rig_from_board.col(1) = placement.y_axis_in_rig;
  rig_from_board.col(2) = placement.x_axis_in_rig.cross(placement.y_axis_in_rig);
  const Matrix3d r = rig_from_board * rotation_of(camera_from_board).transpose();
  return {r, placement.origin_in_rig - r * camera_from_board.translation_mm};
}

// Parameters (angle axis 3, translation 3, intrinsics n) as one vector.
VectorXd pack(const BoardPose& pose, const IntrinsicsVector& intrinsics) {
  VectorXd x(6 + static_cast<int>(intrinsics.size()));
  x << pose.angle_axis, pose.translation_mm,
      Eigen::Map<const VectorXd>(intrinsics.data(), static_cast<int>(intrinsics.size()));
  return x;
}
void unpack(const VectorXd& x, BoardPose* pose, IntrinsicsVector* intrinsics) {
  pose->angle_axis = x.segment<3>(0);
  pose->translation_mm = x.segment<3>(3);
  intrinsics->assign(x.data() + 6, x.data() + x.size());
}

// Central-difference Jacobian of f at x.
MatrixXd numeric_jacobian(const std::function<VectorXd(const VectorXd&)>& f, const VectorXd& x) {
  const VectorXd f0 = f(x);
  MatrixXd j(f0.size(), x.size());
  for (int i = 0; i < x.size(); ++i) {
    const double h = 1e-6 * std::max(1.0, std::abs(x[i]));
    VectorXd a = x, b = x;
    a[i] += h;
    b[i] -= h;
    j.col(i) = (f(a) - f(b)) / (2 * h);
  }
  return j;
}

}  // namespace

render::BoardPlacement placement_from_json(const nlohmann::json& document,
                                           const std::string& file) {
  const JsonPlace root(file, document);
  root.require_object();
  render::BoardPlacement p;
  p.origin_in_rig = root["origin"].vector3();
  p.x_axis_in_rig = root["x_axis"].vector3();
  p.y_axis_in_rig = root["y_axis"].vector3();
  const double x_norm = p.x_axis_in_rig.norm();
  const double y_norm = p.y_axis_in_rig.norm();
  const double dot = p.x_axis_in_rig.dot(p.y_axis_in_rig);
  if (std::abs(x_norm - 1) > kAxisTolerance || std::abs(y_norm - 1) > kAxisTolerance ||
      std::abs(dot) > kAxisTolerance) {
    char text[200];
    std::snprintf(text, sizeof text,
                  "placement axes are not orthonormal (|x_axis| = %.6g, |y_axis| = %.6g, "
                  "x_axis . y_axis = %.3g; tolerance %.0e)",
                  x_norm, y_norm, dot, kAxisTolerance);
    throw InputError(located(file, "", text));
  }
  // Gram-Schmidt: the stated axes to the rounding of the file.
  p.x_axis_in_rig.normalize();
  p.y_axis_in_rig =
      (p.y_axis_in_rig - p.y_axis_in_rig.dot(p.x_axis_in_rig) * p.x_axis_in_rig).normalized();
  return p;
}

render::BoardPlacement read_placement_file(const std::string& path) {
  return placement_from_json(parse_json_text(read_text_file(path), path), path);
}

ScreenPoseResult calibrate_screen_pose(const cv::Mat& image, const render::BoardSpec& spec,
                                       const rig::Camera& camera,
                                       const MatrixXd& intrinsics_covariance,
                                       const render::BoardPlacement& placement,
                                       const Vector3d& stone_centre_in_rig,
                                       const ScreenPoseOptions& options,
                                       const std::string& image_name) {
  if (image.cols != camera.width_px || image.rows != camera.height_px) {
    throw InputError(located(image_name, "",
                             "image size " + std::to_string(image.cols) + "x" +
                                 std::to_string(image.rows) + " differs from the camera's " +
                                 std::to_string(camera.width_px) + "x" +
                                 std::to_string(camera.height_px)));
  }
  BoardDetection d = detect_board(image, spec, options.detection);
  if (!d.found) throw InputError(located(image_name, "", d.reason + " (image 1)"));
  PnpFit best;
  std::string ordering = "corner ids (ChArUco: unambiguous)";
  if (spec.kind == render::BoardSpec::Kind::kCharuco) {
    best = fit_pose(d.object_mm, d.pixels, camera);
  } else {
    const cv::Mat grey = grey_8bit(image);
    std::vector<std::pair<int, PnpFit>> fitting;
    const int listings = spec.cols == spec.rows ? 8 : 4;
    for (int listing = 0; listing < listings; ++listing) {
      std::vector<Vector3d> object;
      for (int j = 0; j < spec.rows; ++j) {
        for (int i = 0; i < spec.cols; ++i) {
          const Eigen::Vector2i c = listed_corner(listing, i, j, spec.cols, spec.rows);
          object.emplace_back(c.x() * spec.square_mm, c.y() * spec.square_mm, 0.0);
        }
      }
      PnpFit fit = fit_pose(object, d.pixels, camera);
      if (fit.faces_camera && fit.rms_px < 5.0 && colour_misfit(grey, spec, camera, fit.pose) < 0) {
        fitting.emplace_back(listing, fit);
      }
    }
    if (fitting.empty()) {
      throw InputError(located(image_name, "",
                               "no listing of the chessboard's corners fits its printed colours"));
    }
    if (fitting.size() == 1) {
      best = fitting[0].second;
      ordering = "printed colours (COLS + ROWS odd: one listing fits)";
    } else if (options.prior_camera_centre_in_rig) {
      double nearest = std::numeric_limits<double>::infinity();
      for (const auto& [listing, fit] : fitting) {
        const double distance =
            (rig_from_camera(placement, fit.pose).translation - *options.prior_camera_centre_in_rig)
                .norm();
        if (distance < nearest) {
          nearest = distance;
          best = fit;
        }
      }
      ordering = "nearest the prior camera centre (symmetric chessboard)";
    } else {
      throw InputError(located(image_name, "",
                               "the chessboard is symmetric under a half turn (COLS + ROWS even): "
                               "use a board with COLS + ROWS odd, a ChArUco board, or --rig with "
                               "the camera's approximate pose"));
    }
  }
  ScreenPoseResult out;
  out.camera_from_board = best.pose;
  out.corners = static_cast<int>(d.pixels.size());
  out.rms_px = best.rms_px;
  out.worst_px = best.worst_px;
  out.ordering = ordering;
  const RigPose pose = rig_from_camera(placement, best.pose);
  out.rig_from_camera_rotation = pose.rotation;
  out.rig_from_camera_translation_mm = pose.translation;
  out.screen_point_in_rig = placement.origin_in_rig;
  Vector3d normal = placement.x_axis_in_rig.cross(placement.y_axis_in_rig);
  if (normal.dot(stone_centre_in_rig - placement.origin_in_rig) < 0) normal = -normal;
  out.screen_normal_in_rig = normal;

  // Uncertainty: the pose's covariance from the corners (noise from the residuals) and
  // from the intrinsics' covariance through the pose's dependence on them.
  const IntrinsicsVector intrinsics = intrinsics_of(camera);
  const int n = static_cast<int>(intrinsics.size());
  std::vector<Vector3d> object = d.object_mm;
  if (spec.kind == render::BoardSpec::Kind::kChessboard) {
    // The object points of the listing chosen: re-derive from the fit's pose by nearest corner.
    const rig::PinholeCamera<double> pinhole = rig::pinhole_camera(camera);
    for (size_t k = 0; k < d.pixels.size(); ++k) {
      double nearest = std::numeric_limits<double>::infinity();
      for (const Eigen::Vector2d& c : render::board_corners_mm(spec)) {
        Vector2d q;
        if (!project_board_point(pinhole, best.pose, Vector3d(c.x(), c.y(), 0), &q)) continue;
        if ((q - d.pixels[k]).norm() < nearest) {
          nearest = (q - d.pixels[k]).norm();
          object[k] = Vector3d(c.x(), c.y(), 0);
        }
      }
    }
  }
  auto residuals = [&](const VectorXd& x) {
    BoardPose p;
    IntrinsicsVector in;
    unpack(x, &p, &in);
    const rig::PinholeCamera<double> pinhole = pinhole_from_intrinsics(in);
    VectorXd r(2 * static_cast<int>(object.size()));
    for (size_t k = 0; k < object.size(); ++k) {
      Vector2d q(0, 0);
      project_board_point(pinhole, p, object[k], &q);
      r.segment<2>(2 * static_cast<int>(k)) = q - d.pixels[k];
    }
    return r;
  };
  const VectorXd x0 = pack(best.pose, intrinsics);
  const MatrixXd j = numeric_jacobian(residuals, x0);
  const MatrixXd jp = j.leftCols(6);
  const MatrixXd ji = j.rightCols(n);
  const MatrixXd normal_inverse = (jp.transpose() * jp).inverse();
  const double dof = std::max(1.0, 2.0 * object.size() - 6.0);
  const double noise2 = residuals(x0).squaredNorm() / dof;
  MatrixXd covariance = MatrixXd::Zero(6 + n, 6 + n);
  covariance.topLeftCorner(6, 6) = noise2 * normal_inverse;
  if (intrinsics_covariance.rows() == n) {
    const MatrixXd a = -normal_inverse * jp.transpose() * ji;  // d pose / d intrinsics
    covariance.topLeftCorner(6, 6) += a * intrinsics_covariance * a.transpose();
    covariance.topRightCorner(6, n) = a * intrinsics_covariance;
    covariance.bottomLeftCorner(n, 6) = (a * intrinsics_covariance).transpose();
    covariance.bottomRightCorner(n, n) = intrinsics_covariance;
  }
  // Camera rotation and centre in the rig frame.
  auto camera_pose = [&](const VectorXd& x) {
    BoardPose p;
    IntrinsicsVector in;
    unpack(x, &p, &in);
    const RigPose rp = rig_from_camera(placement, p);
    const Eigen::AngleAxisd delta(pose.rotation.transpose() * rp.rotation);
    VectorXd v(6);
    v << delta.angle() * delta.axis(), rp.translation;
    return v;
  };
  const MatrixXd jc = numeric_jacobian(camera_pose, x0);
  const MatrixXd pose_covariance = jc * covariance * jc.transpose();
  out.camera_rotation_sigma_deg =
      std::sqrt(pose_covariance.topLeftCorner(3, 3).trace()) * kDegPerRad;
  out.camera_centre_sigma_mm = std::sqrt(pose_covariance.bottomRightCorner(3, 3).trace());
  // Ray directions from the stone centre through a grid of pixels.
  forward::Screen screen;
  screen.kind = forward::Screen::Kind::kPlane;
  screen.point_in_rig = out.screen_point_in_rig;
  screen.normal_in_rig = out.screen_normal_in_rig;
  const int g = std::max(2, options.uncertainty_grid);
  for (int b = 0; b < g; ++b) {
    for (int a = 0; a < g; ++a) {
      const Vector2d pixel((camera.width_px - 1.0) * a / (g - 1),
                           (camera.height_px - 1.0) * b / (g - 1));
      bool ok = true;
      auto direction = [&](const VectorXd& x) {
        BoardPose p;
        IntrinsicsVector in;
        unpack(x, &p, &in);
        const RigPose rp = rig_from_camera(placement, p);
        Vector3d ray;
        VectorXd v = VectorXd::Zero(3);
        if (!rig::camera_ray_from_pixel(pinhole_from_intrinsics(in), pixel, &ray)) {
          ok = false;
          return v;
        }
        Vector3d hit;
        if (!rig::screen_point_from_ray<double>(screen, rp.translation,
                                                rp.rotation * ray.normalized(), &hit)) {
          ok = false;
          return v;
        }
        v = (hit - stone_centre_in_rig).normalized();
        return v;
      };
      const MatrixXd jd = numeric_jacobian(direction, x0);
      if (!ok) continue;
      out.map_pixels.push_back(pixel);
      out.map_direction_sigma_deg.push_back(std::sqrt((jd * covariance * jd.transpose()).trace()) *
                                            kDegPerRad);
    }
  }
  return out;
}

}  // namespace facetlab::calib
