#pragma once

// Shared inputs of the inverse tests: the lab rig, a chaton and a way to perturb a stone
// the way a real cut deviates from its CAD.

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "forward/cuts.h"
#include "forward/material.h"
#include "forward/stone.h"
#include "inverse/prediction.h"
#include "inverse/reconstruct.h"
#include "rig/rig.h"
#include "rig/rig_json.h"
#include "util/math.h"

namespace facetlab::inverse::testing {

inline rig::Rig lab_rig() {
  return rig::read_rig_file(std::string(FACETLAB_SOURCE_DIR) + "/testdata/rigs/lab_plane.json");
}

// An 8 mm lead-crystal chaton (17 facets): the laser (3 mm radius) lights the table and
// the inner part of the crown.
inline forward::Stone chaton_8mm() {
  return forward::make_cut("chaton", {{"girdle_diameter_mm", 8.0}},
                           *forward::named_material("lead_crystal"));
}

// An 8 mm cubic-zirconia round brilliant (57 facets): the laser lights the table and the
// inner parts of the stars and bezels; ~800 traces, half of them within 11 px of another.
inline forward::Stone brilliant_8mm() {
  return forward::make_cut("round_brilliant", {{"girdle_diameter_mm", 8.0}},
                           *forward::named_material("cubic_zirconia"));
}

// The cut values of a brilliant cut true to a design that is not brilliant_8mm()'s: crown
// +0.4 deg, pavilion -0.25 deg, table -1 %, star +2 %, lower half -1.5 %, girdle +30 um.
inline std::map<std::string, double> brilliant_off_cad_cut() {
  return {{"girdle_diameter_mm", 8.03}, {"crown_angle_deg", 34.9}, {"pavilion_angle_deg", 40.5},
          {"table_pct", 56.0},          {"star_length_pct", 52.0}, {"lower_girdle_pct", 75.5}};
}

// The chaton's: crown +0.35 deg, pavilion -0.3 deg, table +1.2 %, girdle +30 um.
inline std::map<std::string, double> chaton_off_cad_cut() {
  return {{"girdle_diameter_mm", 8.03},
          {"crown_angle_deg", 40.35},
          {"pavilion_angle_deg", 42.7},
          {"table_pct", 51.2}};
}

// Every facet normal turned by an angle uniform in [0, max_deg] about a random axis
// perpendicular to it, every distance moved by up to +-max_mm.
inline forward::Stone perturbed(const forward::Stone& stone, double max_deg, double max_mm,
                                unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  forward::Stone out = stone;
  for (forward::Facet& facet : out.facets) {
    const Eigen::Vector3d n = facet.normal_in_stone;
    Eigen::Vector3d axis = n.cross(Eigen::Vector3d(unit(rng), unit(rng), unit(rng)));
    axis.normalize();
    const double angle_rad = 0.5 * (unit(rng) + 1.0) * max_deg * kPi / 180.0;
    facet.normal_in_stone = (Eigen::AngleAxisd(angle_rad, axis) * n).normalized();
    facet.distance_mm += max_mm * unit(rng);
  }
  return out;
}

// The rig's nominal pose tilted by tilt_deg about a horizontal axis at azimuth_deg and
// shifted by offset_mm.
inline forward::StonePose tilted_pose(const rig::Rig& rig, double tilt_deg, double azimuth_deg,
                                      const Eigen::Vector3d& offset_mm) {
  const double az = azimuth_deg * kPi / 180.0;
  const Eigen::Vector3d axis(std::cos(az), std::sin(az), 0.0);
  forward::StonePose pose = rig.stone_pose;
  pose.rig_from_stone_rotation =
      Eigen::AngleAxisd(tilt_deg * kPi / 180.0, axis).toRotationMatrix() *
      pose.rig_from_stone_rotation;
  pose.rig_from_stone_translation_mm += offset_mm;
  return pose;
}

inline double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * 180.0 / kPi;
}

struct SyntheticPhoto {
  PhotoObservation observation;
  int true_traces = 0;
};

// Detections made from the truth's own predicted traces (the energy centroids a perfect
// detector would report) with Gaussian centroid noise, a fraction dropped and spurious ones
// added at random places: the fit sees exactly the problem of a photo, without the image.
inline SyntheticPhoto synthetic_photo(const forward::Stone& truth, const forward::StonePose& pose,
                                      const rig::Rig& rig, double noise_px, double missing,
                                      double spurious, unsigned seed) {
  PredictionOptions options;
  options.limits = {8, 1e-5, 0.0, 200'000};
  const std::vector<PredictedBeam> beams = predict_traces(truth, pose, rig, options);
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, noise_px);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  SyntheticPhoto photo;
  photo.observation.name = "synthetic.png";
  photo.observation.rig = rig;
  for (const PredictedBeam& beam : beams) {
    if (unit(rng) < missing) continue;
    DetectedTrace d;
    d.pixel = beam.pixel + Eigen::Vector2d(noise(rng), noise(rng));
    d.sigma_px = noise_px;
    // Detector units are arbitrary; its flux errs by ~10 % (background, blur, saturation).
    d.flux = beam.flux_w * 3.7e7 * std::exp(0.1 * noise(rng) / noise_px);
    photo.observation.detected.push_back(d);
    ++photo.true_traces;
  }
  const int extra = static_cast<int>(spurious * photo.true_traces);
  for (int k = 0; k < extra; ++k) {
    DetectedTrace d;
    d.pixel = Eigen::Vector2d(50 + 1900 * unit(rng), 50 + 1900 * unit(rng));
    d.sigma_px = noise_px;
    d.flux = 3.7e7 * beams.front().flux_w * std::pow(10.0, -4.0 * unit(rng));
    photo.observation.detected.push_back(d);
  }
  std::shuffle(photo.observation.detected.begin(), photo.observation.detected.end(), rng);
  return photo;
}

inline double worst_rig_normal_error_deg(const ReconstructResult& fit, const forward::Stone& truth,
                                         const forward::StonePose& true_pose) {
  double worst = 0;
  for (std::size_t i = 0; i < truth.facets.size(); ++i) {
    const Eigen::Vector3d fitted =
        fit.fitted_pose[0].rig_from_stone_rotation * fit.fitted.facets[i].normal_in_stone;
    const Eigen::Vector3d real =
        true_pose.rig_from_stone_rotation * truth.facets[i].normal_in_stone;
    worst = std::max(worst, angle_deg(fitted, real));
  }
  return worst;
}

// A round brilliant photographed as in docs/reconstruction.md ("The round brilliant") and
// BM_Brilliant_Synthetic: its facets off its CAD by up to max_deg and 20 um, the stone
// tilted 0.5 deg and 58 um off centre; photos: the first on the rig's seat, the others
// turned by 22.5 deg (half the 8-fold symmetry) each and seated again (0.3 deg, 50 um).
// Synthetic detections: 0.1 px noise, 30 % missing, 30 % spurious.
struct BrilliantCase {
  forward::Stone cad, truth;
  std::vector<PhotoObservation> photos;
  forward::StonePose pose;  // of the first photo
  int true_traces = 0;
};

inline BrilliantCase brilliant_case(double max_deg, unsigned seed, int photos) {
  const rig::Rig rig = lab_rig();
  BrilliantCase c;
  c.cad = brilliant_8mm();
  c.truth = perturbed(c.cad, max_deg, 0.02, 10 + seed);
  c.pose = tilted_pose(rig, 0.5, 40.0 * seed, Eigen::Vector3d(0.05, -0.03, 0.0));
  for (int k = 0; k < photos; ++k) {
    const double turn_deg = 22.5 * k;
    forward::StonePose pose = c.pose;
    if (k > 0) {
      pose = tilted_pose(rig, 0.3, 70.0 * k + 40.0 * seed, Eigen::Vector3d(-0.03, 0.04, 0.0));
      pose.rig_from_stone_rotation =
          pose.rig_from_stone_rotation *
          Eigen::AngleAxisd(turn_deg * kPi / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    }
    SyntheticPhoto photo = synthetic_photo(c.truth, pose, rig, 0.1, 0.3, 0.3, seed + 100 * k);
    photo.observation.turn_deg = turn_deg;
    c.photos.push_back(photo.observation);
    c.true_traces += photo.true_traces;
  }
  return c;
}

}  // namespace facetlab::inverse::testing
