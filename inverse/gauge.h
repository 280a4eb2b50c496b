#pragma once

// The gauge of a fit. A photo sees the facets in the rig frame only: turning (or shifting)
// all facets in the stone frame while the seat pose turns (shifts) back leaves every trace
// where it is, so the stone frame of the fitted stone is fixed only by the prior. For the
// report the fitted stone is re-expressed in the frame where it lies best on the CAD: the
// rotation Q minimising sum |Q n_fit - n_cad|^2 over the facets (Kabsch, by SVD), then the
// shift c minimising sum (d_fit + n.c - d_cad)^2. Rig-frame facets are unchanged:
// n' = Q n, d' = d + n'.c, and the pose becomes R' = R Q^T, t' = t - R' c.

#include <Eigen/Core>
#include <vector>

#include "forward/scene.h"
#include "forward/stone.h"

namespace facetlab::inverse {

struct GaugeAlignment {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // Q
  Eigen::Vector3d shift_mm = Eigen::Vector3d::Zero();      // c, in the new frame
};

GaugeAlignment align_to_cad(const forward::Stone& cad, const forward::Stone& fitted);
forward::Stone apply_gauge(const GaugeAlignment& gauge, const forward::Stone& stone);
forward::StonePose apply_gauge(const GaugeAlignment& gauge, const forward::StonePose& pose);

// The fitted stone and its poses (one per photo) re-expressed in the gauge where the stone
// lies best on the CAD: what a fit of free facets reports.
void express_in_cad_gauge(const forward::Stone& cad, forward::Stone* fitted,
                          std::vector<forward::StonePose>* poses);

}  // namespace facetlab::inverse
