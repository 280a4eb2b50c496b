// The fit's status (inverse/fit_status.h): the chi-square check and its sigma inflation,
// the leave-out consistency, and the status on fits that are right and on fits that are not.
#include "inverse/fit_status.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "inverse/fit_results.h"
#include "inverse/stone_comparison.h"
#include "tests/inverse/fit_fixtures.h"
#include "util/math.h"

namespace facetlab::inverse {
namespace {

using testing::chaton_8mm;
using testing::lab_rig;
using testing::perturbed;
using testing::tilted_pose;

bool any_reason_contains(const ReconstructResult& fit, const std::string& text) {
  for (const std::string& reason : fit.status_reasons)
    if (reason.find(text) != std::string::npos) return true;
  return false;
}

std::string reasons_of(const ReconstructResult& fit) {
  std::string all;
  for (const std::string& reason : fit.status_reasons) all += reason + "\n";
  return all;
}

FittedParameter parameter(const std::string& name, double sigma, bool determined) {
  FittedParameter p;
  p.name = name;
  p.sigma = sigma;
  p.prior_sigma = 1.0;
  p.determined = determined;
  return p;
}

// Free facets: two normal and one distance parameter per facet unless held; the seat's six
// always move. A cut model counts its values, not the facets it makes.
TEST(FitStatus, FreeParametersAreTheMovedOnes) {
  std::vector<FittedParameter> facets = {parameter("table.slope_dev_deg", 0.01, true),
                                         parameter("table.azimuth_dev_deg", 0.01, true),
                                         parameter("table.distance_mm", 0.05, false),
                                         parameter("photo_1.seat_rotation_x_deg", 1, false),
                                         parameter("photo_1.seat_offset_x_mm", 0.01, true)};
  EXPECT_EQ(free_parameter_count(facets), 4);
  std::vector<FittedParameter> cut = facets;
  cut.push_back(parameter("cut.crown_angle_deg", 0.01, true));
  cut.push_back(parameter("cut.table_pct", 1.0, false));
  EXPECT_EQ(free_parameter_count(cut), 3);  // the cut value and the two seat parameters
}

// chi2 = sum |detected - predicted|^2 / sigma^2 with sigma floored at min_sigma_px; the
// check fails above the 99.9 % quantile and then scales the sigmas by sqrt(chi2 / dof).
TEST(FitStatus, ChiSquareOfHandMadeResiduals) {
  PhotoObservation photo;
  std::vector<MatchedTrace> matched;
  for (int i = 0; i < 20; ++i) {
    DetectedTrace d;
    d.pixel = Eigen::Vector2d(100 + i, 200);
    d.sigma_px = i % 2 ? 0.1 : 0.6;  // floored to 0.3, or its own 0.6
    photo.detected.push_back(d);
    MatchedTrace m;
    m.detected = i;
    m.beam.pixel = d.pixel + Eigen::Vector2d(0.9, -1.2);  // 1.5 px off
    matched.push_back(m);
  }
  ReconstructOptions options;  // min_sigma_px 0.3
  const ChiSquareCheck check = chi_square_check(matched, {photo}, options, 10);
  const double expected_chi2 = 10 * (2.25 / 0.09) + 10 * (2.25 / 0.36);
  EXPECT_NEAR(check.chi2, expected_chi2, 1e-9);
  EXPECT_EQ(check.residuals, 40);
  EXPECT_EQ(check.dof, 30);
  EXPECT_FALSE(check.passed);
  EXPECT_NEAR(check.sigma_scale, std::sqrt(expected_chi2 / 30), 1e-12);
  // Residuals at the noise pass: 0.3 px off in one axis with sigma 0.3 is chi2 1 per trace,
  // 20 on 30 dof.
  for (MatchedTrace& m : matched)
    m.beam.pixel = photo.detected[m.detected].pixel + Eigen::Vector2d(0.3, 0.0);
  for (DetectedTrace& d : photo.detected) d.sigma_px = 0.3;
  const ChiSquareCheck good = chi_square_check(matched, {photo}, options, 10);
  EXPECT_NEAR(good.chi2, 20.0, 1e-9);
  EXPECT_TRUE(good.passed);
  EXPECT_EQ(good.sigma_scale, 1.0);
}

// Detections nowhere near any predicted trace: the fit is reported, not refused, and is
// never ok; it determined nothing, so every parameter keeps its prior.
TEST(FitStatus, NothingMatchedIsUnreliable) {
  const forward::Stone cad = chaton_8mm();
  PhotoObservation far;
  far.name = "far.json";
  far.rig = lab_rig();
  DetectedTrace d;
  d.pixel = Eigen::Vector2d(5, 5);
  d.sigma_px = 0.1;
  d.flux = 1;
  far.detected.push_back(d);
  const ReconstructResult fit = reconstruct(cad, {far}, {});
  EXPECT_EQ(fit.status, "unreliable");
  EXPECT_EQ(fit.matched, 0);
  EXPECT_TRUE(any_reason_contains(fit, "No predicted trace matched")) << reasons_of(fit);
  EXPECT_FALSE(std::isfinite(fit.rms_px));
  ASSERT_FALSE(fit.parameters.empty());
  for (const FittedParameter& p : fit.parameters) {
    EXPECT_FALSE(p.determined) << p.name;
    EXPECT_EQ(p.sigma, p.prior_sigma) << p.name;
  }
  ASSERT_EQ(fit.fitted.facets.size(), cad.facets.size());
  for (std::size_t f = 0; f < cad.facets.size(); ++f)
    EXPECT_LT(
        testing::angle_deg(fit.fitted.facets[f].normal_in_stone, cad.facets[f].normal_in_stone),
        1e-9);
}

// A chaton off its CAD by up to 0.5 deg, 0.1 px noise, 30 % missing and 30 % spurious (the
// reconstruct tests' case): ok, the chi-square passes and every facet agrees with the rest.
TEST(FitStatusReleaseOnly, GoodSyntheticChatonIsOk) {
  const rig::Rig rig = lab_rig();
  const forward::Stone cad = chaton_8mm();
  const forward::Stone truth = perturbed(cad, 0.5, 0.02, 11);
  const forward::StonePose pose = tilted_pose(rig, 0.5, 70.0, Eigen::Vector3d(0.05, -0.03, 0.0));
  const testing::SyntheticPhoto photo =
      testing::synthetic_photo(truth, pose, rig, 0.1, 0.3, 0.3, 5);
  const ReconstructResult fit = reconstruct(cad, {photo.observation}, ReconstructOptions{});
  EXPECT_EQ(fit.status, "ok") << reasons_of(fit);
  EXPECT_TRUE(fit.status_reasons.empty());
  EXPECT_TRUE(fit.chi_square.passed) << fit.chi_square.chi2 << " on " << fit.chi_square.dof;
  EXPECT_EQ(fit.chi_square.sigma_scale, 1.0);
  ASSERT_EQ(fit.facet_consistency.size(), cad.facets.size());
  for (const GroupConsistency& g : fit.facet_consistency) EXPECT_TRUE(g.consistent) << g.name;
  EXPECT_LT(testing::worst_rig_normal_error_deg(fit, truth, pose), 0.02);
}

// Detections 0.8 px off their traces that claim 0.3 px: the residuals are ~2.7 times the
// noise. The sigmas of every moved parameter grow by sqrt(chi2 / dof), computed here from
// the residuals the fit reports, and the fit is unreliable for residuals well above the noise.
TEST(FitStatusReleaseOnly, SigmasInflatedBySqrtReducedChiSquare) {
  const rig::Rig rig = lab_rig();
  const forward::Stone cad = chaton_8mm();
  const forward::Stone truth = perturbed(cad, 0.3, 0.02, 21);
  const forward::StonePose pose = tilted_pose(rig, 0.3, 20.0, Eigen::Vector3d(0.02, 0.01, 0.0));
  testing::SyntheticPhoto photo = testing::synthetic_photo(truth, pose, rig, 0.8, 0.2, 0.0, 8);
  for (DetectedTrace& d : photo.observation.detected) d.sigma_px = 0.3;
  ReconstructOptions plain;
  plain.inflate_sigmas = false;
  const ReconstructResult raw = reconstruct(cad, {photo.observation}, plain);
  const ReconstructResult fit = reconstruct(cad, {photo.observation}, ReconstructOptions{});

  double chi2 = 0.0;
  for (const TraceResidual& r : fit.residuals)
    chi2 += (r.detected_px - r.predicted_px).squaredNorm() / (0.3 * 0.3);
  int free = 0;
  for (const FittedParameter& p : fit.parameters)
    free += p.name.rfind("photo_", 0) == 0 || p.determined;
  const int dof = 2 * static_cast<int>(fit.residuals.size()) - free;
  const double scale = std::sqrt(chi2 / dof);
  EXPECT_GT(scale, 2.0);
  EXPECT_NEAR(fit.chi_square.sigma_scale, scale, 1e-9 * scale);
  EXPECT_EQ(fit.status, "unreliable");
  EXPECT_TRUE(any_reason_contains(fit, "times the detections' noise")) << reasons_of(fit);

  ASSERT_EQ(raw.parameters.size(), fit.parameters.size());
  int inflated = 0;
  for (std::size_t i = 0; i < fit.parameters.size(); ++i) {
    const FittedParameter &a = raw.parameters[i], &b = fit.parameters[i];
    EXPECT_EQ(a.value, b.value) << a.name;  // the same fit, bit for bit
    const bool moved = a.determined || a.name.rfind("photo_", 0) == 0;
    EXPECT_NEAR(b.sigma, moved ? scale * a.sigma : a.sigma, 1e-12 + 1e-9 * b.sigma) << a.name;
    inflated += moved;
  }
  EXPECT_GT(inflated, 40);
  for (std::size_t f = 0; f < fit.deviations.size(); ++f)
    EXPECT_GE(fit.deviations[f].normal_sigma_deg, raw.deviations[f].normal_sigma_deg);
}

// Coverage of the reported sigmas: over repeated fits with honest detector sigmas (0.4 px,
// above the 0.3 px floor), about 68 % of the facets' slope, azimuth and distance errors in
// the rig frame (the frame the sigmas are of, inverse/fit_results.h) lie within one sigma.
TEST(FitStatusReleaseOnly, SigmasCoverTheErrorsOfRepeatedNoisyFits) {
  const rig::Rig rig = lab_rig();
  const forward::Stone cad = chaton_8mm();
  int within = 0, total = 0;
  for (unsigned seed = 0; seed < 6; ++seed) {
    const forward::Stone truth = perturbed(cad, 0.4, 0.02, 40 + seed);
    const forward::StonePose pose =
        tilted_pose(rig, 0.4, 50.0 * seed, Eigen::Vector3d(0.03, -0.02, 0.0));
    const testing::SyntheticPhoto photo =
        testing::synthetic_photo(truth, pose, rig, 0.4, 0.2, 0.0, 60 + seed);
    const ReconstructResult fit = reconstruct(cad, {photo.observation}, ReconstructOptions{});
    const StoneDifference difference = compare_in_rig(fit.fitted, fit.fitted_pose[0], truth, pose);
    const Eigen::Matrix3d r_fit = fit.fitted_pose[0].rig_from_stone_rotation;
    for (std::size_t f = 0; f < cad.facets.size(); ++f) {
      const std::string& name = cad.facets[f].name;
      auto find = [&](const std::string& suffix) {
        return *std::find_if(fit.parameters.begin(), fit.parameters.end(),
                             [&](const FittedParameter& p) { return p.name == name + suffix; });
      };
      const FittedParameter slope = find(".slope_dev_deg"), azimuth = find(".azimuth_dev_deg"),
                            distance = find(".distance_mm");
      const TangentBasis basis = cad_tangent_basis(cad.facets[f].normal_in_stone);
      const Eigen::Vector3d error = r_fit * fit.fitted.facets[f].normal_in_stone -
                                    pose.rig_from_stone_rotation * truth.facets[f].normal_in_stone;
      if (slope.determined) {
        within += std::abs(std::asin(error.dot(r_fit * basis.slope)) * kDegPerRad) < slope.sigma;
        within +=
            std::abs(std::asin(error.dot(r_fit * basis.azimuth)) * kDegPerRad) < azimuth.sigma;
        total += 2;
      }
      if (distance.determined) {
        within += std::abs(difference.facets[f].distance_mm) < distance.sigma;
        ++total;
      }
    }
  }
  const double fraction = static_cast<double>(within) / total;
  RecordProperty("fraction_within_one_sigma", std::to_string(fraction));
  // 68.3 % for Gaussian errors; ~300 values, correlated within a fit: +-10 %.
  EXPECT_GT(total, 200);
  EXPECT_NEAR(fraction, 0.683, 0.10) << within << " of " << total;
}

}  // namespace
}  // namespace facetlab::inverse
