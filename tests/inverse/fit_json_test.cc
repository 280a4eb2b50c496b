#include "inverse/fit_json.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>

#include "forward/cuts.h"
#include "forward/stone_file.h"
#include "forward/stone_json.h"
#include "util/atomic_file.h"
#include "util/json_access.h"

namespace facetlab::inverse {
namespace {

using nlohmann::json;

constexpr double kPi = 3.14159265358979323846;

// Bit-for-bit equality, so that a round trip that loses the last bit fails.
bool same_bits(double a, double b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

forward::Material glass() {
  forward::Material material;
  material.refractive_index.constant = 1.5;
  return material;
}

// The CAD chaton with crown_1 tilted 0.3 deg about the stone's y axis: what a fit of a
// slightly wrong stone returns. The tilted normal is unit to rounding, so the reader keeps it.
forward::Stone tilted_chaton() {
  forward::Stone stone = forward::make_cut("chaton", {}, glass());
  const int crown_1 = stone.facet_index("crown_1");
  EXPECT_GE(crown_1, 0);
  forward::Facet& facet = stone.facets[crown_1];
  facet.normal_in_stone =
      (Eigen::AngleAxisd(0.3 * kPi / 180.0, Eigen::Vector3d::UnitY()) * facet.normal_in_stone)
          .normalized();
  facet.distance_mm += 0.02;
  return stone;
}

// A result filled by hand with values chosen to be hard to print: sums that are not short
// decimals, the smallest subnormal, a value near the largest double.
ReconstructResult hand_made_result() {
  ReconstructResult result;
  result.fitted = tilted_chaton();
  result.rms_px = 0.1 + 0.2;  // 0.30000000000000004
  result.rms_cad_px = 1.0 / 3.0;
  result.matched = 41;
  result.unmatched_predicted = 3;
  result.unmatched_detected = 7;
  result.rounds = 4;
  result.solver_iterations = 57;
  result.time_s = 2.0 / 7.0;
  result.parameters = {{"crown_1.polar_deg", 0.3000000000000001, 0.0021, 1.0, true},
                       {"crown_1.distance_mm", std::numeric_limits<double>::denorm_min(),
                        1.7976931348623157e308, 0.05, false},
                       {"photo_1.tilt_x_deg", -0.0, std::numeric_limits<double>::quiet_NaN(),
                        std::numeric_limits<double>::infinity(), false}};
  result.deviations = {{"crown_1", 0.3, 0.0021, 0.02, 0.004, 17},
                       {"table", 0.0, 0.001, -1e-17, 1e-3, 0}};
  forward::StonePose turned;
  turned.rig_from_stone_rotation =
      Eigen::AngleAxisd(30.0 * kPi / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  turned.rig_from_stone_translation_mm = Eigen::Vector3d(0.01, -0.02, 0.003);
  result.fitted_pose = {forward::StonePose{}, turned};
  result.residuals = {{0,
                       {1000.25, 512.125},
                       {1000.5, 511.875},
                       "table pavilion_3 crown_5",
                       "TRT",
                       {31.5, 212.0},
                       {}},
                      {1, {12.0, 1999.0}, {12.1, 1998.9}, "crown_1", "R", {}, {}}};
  result.status = "unreliable";
  result.status_reasons = {"The residuals are 3.10 times the detections' noise."};
  result.chi_square.chi2 = 480.5;
  result.chi_square.residuals = 60;
  result.chi_square.free_parameters = 10;
  result.chi_square.dof = 50;
  result.chi_square.p_value = 1e-70;
  result.chi_square.passed = false;
  result.chi_square.sigma_scale = std::sqrt(480.5 / 50);
  PhotoTraces photo;
  photo.image_width_px = 2000;
  photo.image_height_px = 1500;
  photo.detected_px = {{1000.25, 512.125}, {3.0, 4.0}};
  photo.predicted_cad_px = {{1001.0, 510.0}};
  photo.predicted_fitted_px = {{1000.5, 511.875}, {std::nan(""), 2.0}};
  result.photos = {photo, PhotoTraces{}};
  result.log = {"round 1: 30 matched, rms 2.1 px", "round 2: \"quoted\" \\ and \u00e9"};
  return result;
}

TEST(FitJson, FittedStoneReadsBackThroughTheStoneReaderBitForBit) {
  const ReconstructResult result = hand_made_result();
  const std::string text = dump_json(fitted_stone_json(result, ReconstructOptions{}));
  const std::string path = ::testing::TempDir() + "/fit_json_test_fitted.json";
  write_file_atomically(path, text);
  // The reader ignores keys it does not know (docs/formats.md), so "fit" must not stop it;
  // read_stone_file also checks that the facets still bound a solid.
  const forward::Stone read = forward::read_stone_file(path);
  std::filesystem::remove(path);

  ASSERT_EQ(read.facets.size(), result.fitted.facets.size());
  for (size_t i = 0; i < read.facets.size(); ++i) {
    const forward::Facet& expected = result.fitted.facets[i];
    const forward::Facet& got = read.facets[i];
    EXPECT_EQ(got.name, expected.name);
    EXPECT_EQ(got.group, expected.group);
    for (int k = 0; k < 3; ++k) {
      EXPECT_TRUE(same_bits(got.normal_in_stone[k], expected.normal_in_stone[k]))
          << got.name << " normal[" << k << "]";
    }
    EXPECT_TRUE(same_bits(got.distance_mm, expected.distance_mm)) << got.name;
  }
  EXPECT_EQ(read.name, result.fitted.name);
  ASSERT_TRUE(read.cut.has_value());
  EXPECT_EQ(read.cut->type, "chaton");

  // The tilt survives: the angle between the read crown_1 and the CAD one is the 0.3 deg put in.
  const forward::Stone cad = forward::make_cut("chaton", {}, glass());
  const int crown_1 = cad.facet_index("crown_1");
  const double cosine =
      read.facets[crown_1].normal_in_stone.dot(cad.facets[crown_1].normal_in_stone);
  EXPECT_NEAR(std::acos(std::min(1.0, cosine)) * 180.0 / kPi, 0.3, 1e-6);
}

TEST(FitJson, ContractKeysHaveTheirTypes) {
  const json document =
      json::parse(dump_json(fitted_stone_json(hand_made_result(), ReconstructOptions{})));
  EXPECT_EQ(document.at("format"), forward::kStoneFormat);
  ASSERT_TRUE(document.contains("fit"));
  const json& fit = document.at("fit");
  ASSERT_TRUE(fit.is_object());
  // docs/formats.md: fit with rms_px, matched, parameters: [{name, value, sigma}].
  EXPECT_TRUE(fit.at("rms_px").is_number_float());
  EXPECT_TRUE(fit.at("matched").is_number_integer());
  ASSERT_TRUE(fit.at("parameters").is_array());
  ASSERT_EQ(fit.at("parameters").size(), 3u);
  const json& first = fit.at("parameters")[0];
  EXPECT_TRUE(first.at("name").is_string());
  EXPECT_TRUE(first.at("value").is_number());
  EXPECT_TRUE(first.at("sigma").is_number());
  EXPECT_TRUE(first.at("prior_sigma").is_number());
  EXPECT_TRUE(first.at("determined").is_boolean());
  // The documented extras.
  for (const char* key :
       {"unmatched_predicted", "unmatched_detected", "rounds", "solver_iterations"}) {
    EXPECT_TRUE(fit.at(key).is_number_integer()) << key;
  }
  for (const char* key : {"rms_cad_px", "time_s"}) EXPECT_TRUE(fit.at(key).is_number()) << key;
  for (const char* key : {"deviations", "poses", "residuals", "photos", "log"}) {
    EXPECT_TRUE(fit.at(key).is_array()) << key;
  }
  EXPECT_TRUE(fit.at("options").is_object());
  EXPECT_EQ(fit.at("model"), "facets");  // the default parameterisation
  EXPECT_EQ(fit.at("options").at("model"), "facets");
  const json& deviation = fit.at("deviations")[0];
  EXPECT_TRUE(deviation.at("name").is_string());
  for (const char* key : {"normal_deg", "normal_sigma_deg", "distance_mm", "distance_sigma_mm"}) {
    EXPECT_TRUE(deviation.at(key).is_number()) << key;
  }
  const json& residual = fit.at("residuals")[0];
  EXPECT_TRUE(residual.at("photo").is_number_integer());
  EXPECT_TRUE(residual.at("path").is_string());
  EXPECT_TRUE(residual.at("events").is_string());
  for (const char* key : {"detected_px", "predicted_px"}) {
    ASSERT_TRUE(residual.at(key).is_array()) << key;
    EXPECT_EQ(residual.at(key).size(), 2u) << key;
  }
  const json& pose = fit.at("poses")[1];
  ASSERT_EQ(pose.at("R").size(), 3u);
  for (const json& row : pose.at("R")) EXPECT_EQ(row.size(), 3u);
  EXPECT_EQ(pose.at("t").size(), 3u);
}

TEST(FitJson, NumbersReadBackBitForBit) {
  const ReconstructResult result = hand_made_result();
  const json fit =
      json::parse(dump_json(fitted_stone_json(result, ReconstructOptions{}))).at("fit");
  EXPECT_TRUE(same_bits(fit.at("rms_px").get<double>(), result.rms_px));
  EXPECT_TRUE(same_bits(fit.at("rms_cad_px").get<double>(), result.rms_cad_px));
  EXPECT_TRUE(same_bits(fit.at("time_s").get<double>(), result.time_s));
  EXPECT_EQ(fit.at("matched").get<int>(), 41);
  EXPECT_EQ(fit.at("unmatched_predicted").get<int>(), 3);
  EXPECT_EQ(fit.at("unmatched_detected").get<int>(), 7);
  EXPECT_EQ(fit.at("rounds").get<int>(), 4);
  EXPECT_EQ(fit.at("solver_iterations").get<int>(), 57);

  const json& parameters = fit.at("parameters");
  for (size_t i = 0; i < 2; ++i) {
    const FittedParameter& p = result.parameters[i];
    EXPECT_EQ(parameters[i].at("name"), p.name);
    EXPECT_TRUE(same_bits(parameters[i].at("value").get<double>(), p.value)) << p.name;
    EXPECT_TRUE(same_bits(parameters[i].at("sigma").get<double>(), p.sigma)) << p.name;
    EXPECT_TRUE(same_bits(parameters[i].at("prior_sigma").get<double>(), p.prior_sigma));
    EXPECT_EQ(parameters[i].at("determined").get<bool>(), p.determined);
  }
  // -0.0 keeps its sign; NaN and infinity, which JSON cannot hold, are null.
  EXPECT_TRUE(same_bits(parameters[2].at("value").get<double>(), -0.0));
  EXPECT_TRUE(parameters[2].at("sigma").is_null());
  EXPECT_TRUE(parameters[2].at("prior_sigma").is_null());

  const json& deviations = fit.at("deviations");
  ASSERT_EQ(deviations.size(), 2u);
  EXPECT_EQ(deviations[0].at("name"), "crown_1");
  EXPECT_TRUE(same_bits(deviations[0].at("normal_deg").get<double>(), 0.3));
  EXPECT_TRUE(same_bits(deviations[0].at("normal_sigma_deg").get<double>(), 0.0021));
  EXPECT_TRUE(same_bits(deviations[0].at("distance_mm").get<double>(), 0.02));
  EXPECT_TRUE(same_bits(deviations[0].at("distance_sigma_mm").get<double>(), 0.004));
  EXPECT_TRUE(same_bits(deviations[1].at("distance_mm").get<double>(), -1e-17));
  EXPECT_EQ(deviations[0].at("matched_traces").get<int>(), 17);
  EXPECT_EQ(deviations[1].at("matched_traces").get<int>(), 0);

  // Poses: rows of R, x_in_rig = R x_in_stone + t, as a scene's stone_pose. R about z by
  // 30 deg has R[0][1] = -sin 30 deg = -1/2 and R[1][0] = +1/2.
  const json& poses = fit.at("poses");
  ASSERT_EQ(poses.size(), 2u);
  const Eigen::Matrix3d& r = result.fitted_pose[1].rig_from_stone_rotation;
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) {
      EXPECT_TRUE(same_bits(poses[1].at("R")[i][k].get<double>(), r(i, k))) << i << k;
      EXPECT_EQ(poses[0].at("R")[i][k].get<double>(), i == k ? 1.0 : 0.0);
    }
  }
  EXPECT_NEAR(poses[1].at("R")[0][1].get<double>(), -0.5, 1e-15);
  EXPECT_NEAR(poses[1].at("R")[1][0].get<double>(), 0.5, 1e-15);
  EXPECT_TRUE(same_bits(poses[1].at("t")[2].get<double>(), 0.003));

  const json& residuals = fit.at("residuals");
  ASSERT_EQ(residuals.size(), 2u);
  EXPECT_EQ(residuals[0].at("photo").get<int>(), 0);
  EXPECT_EQ(residuals[1].at("photo").get<int>(), 1);
  EXPECT_EQ(residuals[0].at("detected_px")[1].get<double>(), 512.125);
  EXPECT_EQ(residuals[0].at("predicted_px")[0].get<double>(), 1000.5);
  EXPECT_EQ(residuals[0].at("path"), "table pavilion_3 crown_5");
  EXPECT_EQ(residuals[0].at("events"), "TRT");
  EXPECT_EQ(residuals[0].at("protrusions_detected_deg"), json::array({31.5, 212.0}));
  EXPECT_EQ(residuals[0].at("protrusions_predicted_deg"), json::array());
  EXPECT_EQ(residuals[1].at("protrusions_detected_deg"), json::array());

  EXPECT_EQ(fit.at("status"), "unreliable");
  EXPECT_EQ(fit.at("status_reasons"), json::array({result.status_reasons[0]}));
  const json& chi = fit.at("chi_square");
  EXPECT_EQ(chi.at("dof").get<int>(), 50);
  EXPECT_FALSE(chi.at("passed").get<bool>());
  EXPECT_TRUE(same_bits(chi.at("sigma_scale").get<double>(), std::sqrt(480.5 / 50)));
  EXPECT_TRUE(fit.at("consistency").at("facets").is_array());
  EXPECT_TRUE(same_bits(residuals[1].at("predicted_px")[0].get<double>(), 12.1));

  const json& photos = fit.at("photos");
  ASSERT_EQ(photos.size(), 2u);
  EXPECT_EQ(photos[0].at("image_size"), json::array({2000, 1500}));
  EXPECT_EQ(photos[0].at("detected_px").size(), 2u);
  EXPECT_EQ(photos[0].at("predicted_cad_px")[0], json::array({1001.0, 510.0}));
  EXPECT_TRUE(photos[0].at("predicted_fitted_px")[1][0].is_null());  // the NaN coordinate
  EXPECT_EQ(photos[0].at("predicted_fitted_px")[1][1].get<double>(), 2.0);
  EXPECT_EQ(photos[1].at("image_size"), json::array({0, 0}));

  ASSERT_EQ(fit.at("log").size(), 2u);
  EXPECT_EQ(fit.at("log")[1], result.log[1]);  // quotes, backslash and UTF-8 survive
}

TEST(FitJson, OptionsRecordTheSettingsTheFitRanWith) {
  ReconstructOptions options;
  options.prior.facet_normal_deg = 0.25;
  options.prior.seat_offset_mm = 0.125;
  options.prior.laser_tilt_deg = 0.375;
  options.gate_schedule_px = {30.0, 6.0};
  options.fit_distances = false;
  options.trace_limits.max_depth = 5;
  options.depth_schedule = {3, 30};
  options.passes_per_round = 2;
  options.flux_distance_sigma_mm = 0.004;
  options.flux_sigma_decades = 0.2;
  const json written = fit_section_json(hand_made_result(), options).at("options");
  const json document = json::parse(written.dump());
  EXPECT_EQ(document.at("prior").at("facet_normal_deg").get<double>(), 0.25);
  EXPECT_EQ(document.at("prior").at("seat_offset_mm").get<double>(), 0.125);
  EXPECT_EQ(document.at("prior").at("laser_tilt_deg").get<double>(), 0.375);
  EXPECT_EQ(document.at("gate_schedule_px"), json::array({30.0, 6.0}));
  EXPECT_FALSE(document.at("fit_distances").get<bool>());
  EXPECT_EQ(document.at("trace_limits").at("max_depth").get<int>(), 5);
  EXPECT_EQ(document.at("depth_schedule"), json::array({3, 30}));
  EXPECT_EQ(document.at("passes_per_round").get<int>(), 2);
  EXPECT_EQ(document.at("flux_distance_sigma_mm").get<double>(), 0.004);
  EXPECT_EQ(document.at("flux_sigma_decades").get<double>(), 0.2);
  EXPECT_EQ(document.at("max_rounds").get<int>(), ReconstructOptions{}.max_rounds);
}

// Extreme: a fit with nothing in its lists still gives every key, as an empty list.
TEST(FitJson, EmptyListsAreWrittenAsEmptyArrays) {
  ReconstructResult result;
  result.fitted = forward::make_cut("chaton", {}, glass());
  const json document =
      parse_json_text(dump_json(fitted_stone_json(result, ReconstructOptions{})), "t");
  const json& fit = document.at("fit");
  for (const char* key : {"parameters", "deviations", "poses", "residuals", "photos", "log"}) {
    ASSERT_TRUE(fit.at(key).is_array()) << key;
    EXPECT_TRUE(fit.at(key).empty()) << key;
  }
  EXPECT_EQ(fit.at("rms_px").get<double>(), 0.0);
  // And the stone part is still a stone.
  EXPECT_EQ(forward::stone_from_json(document, "t").facets.size(), result.fitted.facets.size());
}

}  // namespace
}  // namespace facetlab::inverse
