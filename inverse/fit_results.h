#pragma once

// What a fit reports per parameter and per facet, with standard deviations.
//
// Facet normals are reported as two small angles from the CAD normal n0 (degrees), along a
// tangent basis fixed by the CAD: e_az = z x n0 normalised (x for a facet facing +-z), the
// direction in which the facet turns about the stone axis, and e_slope = e_az x n0 signed
// so that a positive value makes the facet steeper (its normal further from the z axis,
// i.e. a larger crown or pavilion angle). The standard deviations are those of the facet in
// the rig frame of the first photo (what the photo determines; see inverse/gauge.h), from
// the fit's covariance, to first order; a parameter held at the CAD (not determined by the
// photos) reports its prior sigma.

#include <set>
#include <vector>

#include "forward/scene.h"
#include "forward/stone.h"
#include "inverse/fit_covariance.h"
#include "inverse/fit_parameters.h"
#include "inverse/reconstruct.h"

namespace facetlab::inverse {

struct TangentBasis {
  Eigen::Vector3d azimuth, slope;
};
TangentBasis cad_tangent_basis(const Eigen::Vector3d& cad_normal);

struct FitReportInput {
  const forward::Stone* cad;
  const forward::Stone* fitted;                        // in the aligned gauge
  const std::vector<forward::StonePose>* fitted_pose;  // aligned, per photo
  const std::vector<PhotoObservation>* photos;
  const FitParameters* raw;  // the solver's parameters (prior gauge)
  const FitCovariance* covariance;
  const HeldFacets* held;  // held at the prior
  const ReconstructOptions* options;
};

std::vector<FittedParameter> fitted_parameters(const FitReportInput& input);
// One per CAD facet, in the CAD's order (matched_traces left at 0 for the caller).
std::vector<FacetDeviation> facet_deviations(const FitReportInput& input);

}  // namespace facetlab::inverse
