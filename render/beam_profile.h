#pragma once

// The laser's irradiance over its cross-section: flat-top (uniform over the footprint, as
// the tracer's beams are) or Gaussian, exp(-2 r^2 / w^2) with w the 1/e^2 radius, cut off
// at the footprint (the scene beam's disc or polygon). The total power in the footprint is
// the same for both: the Gaussian is scaled by footprint area / its integral there.
//
// A planar-faceted stone maps each exit beam's cross-section onto the part of the input
// beam it came from by an affine map (projections along the beam's segments from facet
// plane to facet plane), so the input profile can be carried to every exit beam: its
// irradiance at a screen point is the profile at the input point it came from.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "forward/scene.h"
#include "forward/stone.h"
#include "forward/trace_result.h"

namespace facetlab::render {

enum class BeamProfileKind { kFlatTop, kGaussian };

struct BeamProfile {
  BeamProfileKind kind = BeamProfileKind::kFlatTop;
  double radius_1e2_mm = 0.0;  // Gaussian 1/e^2 radius; 0 = the footprint's (equal-area) radius
};

// "flat-top" / "gaussian"; parse throws InputError naming `source`.
const char* beam_profile_name(BeamProfileKind kind);
BeamProfileKind parse_beam_profile(const std::string& text, const std::string& source);

// One exit beam's irradiance relative to the flat top's, as a function of the screen point
// its light reaches: scale x exp(-2 |linear x + offset|^2 / w^2), where linear x + offset is
// the offset from the input beam's centre, across it, of the input point the light left.
struct ExitBeamProfile {
  bool flat = true;  // weight 1 everywhere
  Eigen::Matrix3d linear = Eigen::Matrix3d::Identity();
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  double inverse_w2 = 0.0;  // 1 / w^2, mm^-2
  double scale = 1.0;       // footprint area / the Gaussian's integral over it
  double weight_at(const Eigen::Vector3d& screen_point_in_rig) const;
};

// Per exit beam of `result` (traced with TraceOptions::record_tree for a Gaussian: the
// segments' directions come from the beam tree). Flat-top: every entry flat. Throws
// InputError for a Gaussian without a tree or with a negative radius.
std::vector<ExitBeamProfile> exit_beam_profiles(const forward::Stone& stone,
                                                const forward::Scene& scene,
                                                const forward::TraceResult& result,
                                                const BeamProfile& profile);

}  // namespace facetlab::render
