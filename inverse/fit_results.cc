#include "inverse/fit_results.h"

#include <ceres/rotation.h>

#include <Eigen/Geometry>
#include <cmath>

#include "util/math.h"

namespace facetlab::inverse {
namespace {

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

Eigen::Matrix3d raw_rotation(const FitReportInput& in, int photo) {
  const PhotoObservation& p = (*in.photos)[photo];
  return photo_pose(p.rig, p.turn_deg, in.raw->seats[photo]).rig_from_stone_rotation;
}

// Covariance of facet i's normal in the rig frame of photo 0: n_rig = R(aa) B n, whose
// derivative is R(aa) B along n and -[n_rig]x along aa (first order in the seat rotation).
Eigen::Matrix3d rig_normal_covariance(const FitReportInput& in, std::size_t i) {
  const FitCovariance& c = *in.covariance;
  const Eigen::Matrix3d r = raw_rotation(in, 0);
  const auto& n = in.raw->normals_in_stone[i];
  const Eigen::Vector3d n_rig = r * Eigen::Vector3d(n[0], n[1], n[2]);
  const Eigen::Matrix3d j_a = -skew(n_rig);
  const Eigen::Matrix3d cross = r * c.normal_seat_rotation[i] * j_a.transpose();
  return r * c.normal[i] * r.transpose() + cross + cross.transpose() +
         j_a * c.seat_rotation[0] * j_a.transpose();
}

// Variance of facet i's distance in the rig frame: d_rig = d + n_rig . (t0 + offset).
double rig_distance_variance(const FitReportInput& in, std::size_t i) {
  const FitCovariance& c = *in.covariance;
  const auto& n = in.raw->normals_in_stone[i];
  const Eigen::Vector3d n_rig = raw_rotation(in, 0) * Eigen::Vector3d(n[0], n[1], n[2]);
  return c.distance[i] + 2.0 * c.distance_seat_offset[i].dot(n_rig) +
         n_rig.dot(c.seat_offset[0] * n_rig);
}

struct FacetSigmas {
  double slope_deg = 0, azimuth_deg = 0, distance_mm = 0;
};

FacetSigmas facet_sigmas_from_covariance(const FitReportInput& in, std::size_t i) {
  FacetSigmas s;
  if (!in.covariance->valid) return {INFINITY, INFINITY, INFINITY};
  const Eigen::Matrix3d cov = rig_normal_covariance(in, i);
  const Eigen::Matrix3d r = raw_rotation(in, 0);
  const TangentBasis basis = cad_tangent_basis(in.cad->facets[i].normal_in_stone);
  const Eigen::Vector3d slope = r * basis.slope, azimuth = r * basis.azimuth;
  s.slope_deg = std::sqrt(std::max(0.0, slope.dot(cov * slope))) * kDegPerRad;
  s.azimuth_deg = std::sqrt(std::max(0.0, azimuth.dot(cov * azimuth))) * kDegPerRad;
  s.distance_mm = std::sqrt(std::max(0.0, rig_distance_variance(in, i)));
  return s;
}

// A block held at its CAD value keeps the CAD's uncertainty: the prior sigma (the fit's
// covariance would only say how well the rest of the stone is placed around it).
FacetSigmas facet_sigmas(const FitReportInput& in, std::size_t i) {
  FacetSigmas s = facet_sigmas_from_covariance(in, i);
  const PriorSigmas& prior = in.options->prior;
  if (in.held->normals.count(i)) {
    s.slope_deg = prior.facet_normal_deg;
    s.azimuth_deg = prior.facet_normal_deg;
  }
  if (!in.options->fit_distances || in.held->distances.count(i))
    s.distance_mm = prior.facet_distance_mm;
  return s;
}

FittedParameter make_parameter(const std::string& name, double value, double sigma,
                               double prior_sigma, bool determined) {
  FittedParameter p;
  p.name = name;
  p.value = value;
  p.sigma = sigma;
  p.prior_sigma = prior_sigma;
  p.determined = determined;
  return p;
}

}  // namespace

TangentBasis cad_tangent_basis(const Eigen::Vector3d& cad_normal) {
  const Eigen::Vector3d n = cad_normal.normalized();
  TangentBasis basis;
  const Eigen::Vector3d around = Eigen::Vector3d::UnitZ().cross(n);
  basis.azimuth =
      around.norm() > 1e-9 ? Eigen::Vector3d(around.normalized()) : Eigen::Vector3d::UnitX();
  basis.slope = basis.azimuth.cross(n);
  const Eigen::Vector3d horizontal(n.x(), n.y(), 0.0);
  if (horizontal.norm() > 1e-9 && basis.slope.dot(horizontal) < 0) basis.slope = -basis.slope;
  if (horizontal.norm() <= 1e-9) basis.slope = n.cross(basis.azimuth);  // e.g. y for the table
  return basis;
}

std::vector<FittedParameter> fitted_parameters(const FitReportInput& in) {
  std::vector<FittedParameter> out;
  const PriorSigmas& prior = in.options->prior;
  for (std::size_t i = 0; i < in.cad->facets.size(); ++i) {
    const forward::Facet& cad = in.cad->facets[i];
    const forward::Facet& fit = in.fitted->facets[i];
    const TangentBasis basis = cad_tangent_basis(cad.normal_in_stone);
    const FacetSigmas s = facet_sigmas(in, i);
    const bool normal_free = !in.held->normals.count(i);
    const bool distance_free = in.options->fit_distances && !in.held->distances.count(i);
    out.push_back(make_parameter(cad.name + ".slope_dev_deg",
                                 std::asin(fit.normal_in_stone.dot(basis.slope)) * kDegPerRad,
                                 s.slope_deg, prior.facet_normal_deg, normal_free));
    out.push_back(make_parameter(cad.name + ".azimuth_dev_deg",
                                 std::asin(fit.normal_in_stone.dot(basis.azimuth)) * kDegPerRad,
                                 s.azimuth_deg, prior.facet_normal_deg, normal_free));
    out.push_back(make_parameter(cad.name + ".distance_mm", fit.distance_mm, s.distance_mm,
                                 prior.facet_distance_mm, distance_free));
  }
  const double ratio = in.options->determined_ratio;
  for (std::size_t p = 0; p < in.photos->size(); ++p) {
    const PhotoObservation& photo = (*in.photos)[p];
    const forward::StonePose& pose = (*in.fitted_pose)[p];
    const Eigen::Matrix3d seat =
        pose.rig_from_stone_rotation * seat_base_rotation(photo.rig, photo.turn_deg).transpose();
    double aa[3];
    ceres::RotationMatrixToAngleAxis(ceres::ColumnMajorAdapter3x3(seat.data()), aa);
    const Eigen::Vector3d offset =
        pose.rig_from_stone_translation_mm - photo.rig.stone_pose.rig_from_stone_translation_mm;
    const std::string prefix = "photo_" + std::to_string(p + 1) + ".seat_";
    const char* axes[3] = {"x", "y", "z"};
    for (int k = 0; k < 3; ++k) {
      const double sigma_rad = in.covariance->valid
                                   ? std::sqrt(std::max(0.0, in.covariance->seat_rotation[p](k, k)))
                                   : INFINITY;
      out.push_back(make_parameter(prefix + "rotation_" + axes[k] + "_deg", aa[k] * kDegPerRad,
                                   sigma_rad * kDegPerRad, prior.seat_tilt_deg,
                                   sigma_rad * kDegPerRad < ratio * prior.seat_tilt_deg));
    }
    for (int k = 0; k < 3; ++k) {
      const double sigma_mm = in.covariance->valid
                                  ? std::sqrt(std::max(0.0, in.covariance->seat_offset[p](k, k)))
                                  : INFINITY;
      out.push_back(make_parameter(prefix + "offset_" + axes[k] + "_mm", offset[k], sigma_mm,
                                   prior.seat_offset_mm, sigma_mm < ratio * prior.seat_offset_mm));
    }
    if (!prior.laser_tilt_fitted()) continue;
    // The tilt is the rig's, not the stone's: no gauge touches it.
    const std::string laser = "photo_" + std::to_string(p + 1) + ".laser_tilt_";
    for (int k = 0; k < 2; ++k) {
      const double sigma_rad = in.covariance->valid
                                   ? std::sqrt(std::max(0.0, in.covariance->laser_tilt[p](k, k)))
                                   : INFINITY;
      out.push_back(make_parameter(laser + axes[k] + "_deg",
                                   in.raw->laser_tilts_rad[p][k] * kDegPerRad,
                                   sigma_rad * kDegPerRad, prior.laser_tilt_deg,
                                   sigma_rad * kDegPerRad < ratio * prior.laser_tilt_deg));
    }
  }
  return out;
}

std::vector<FacetDeviation> facet_deviations(const FitReportInput& in) {
  std::vector<FacetDeviation> out;
  for (std::size_t i = 0; i < in.cad->facets.size(); ++i) {
    const forward::Facet& cad = in.cad->facets[i];
    const forward::Facet& fit = in.fitted->facets[i];
    const FacetSigmas s = facet_sigmas(in, i);
    FacetDeviation d;
    d.name = cad.name;
    const Eigen::Vector3d a = cad.normal_in_stone.normalized(),
                          b = fit.normal_in_stone.normalized();
    d.normal_deg = std::atan2(a.cross(b).norm(), a.dot(b)) * kDegPerRad;  // exact at small angles
    d.normal_sigma_deg = std::hypot(s.slope_deg, s.azimuth_deg);
    d.distance_mm = fit.distance_mm - cad.distance_mm;
    d.distance_sigma_mm = s.distance_mm;
    out.push_back(d);
  }
  return out;
}

}  // namespace facetlab::inverse
