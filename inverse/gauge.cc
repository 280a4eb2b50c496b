#include "inverse/gauge.h"

#include <Eigen/Dense>

namespace facetlab::inverse {

GaugeAlignment align_to_cad(const forward::Stone& cad, const forward::Stone& fitted) {
  GaugeAlignment gauge;
  Eigen::Matrix3d correlation = Eigen::Matrix3d::Zero();  // sum n_cad n_fit^T
  for (std::size_t i = 0; i < cad.facets.size(); ++i)
    correlation += cad.facets[i].normal_in_stone * fitted.facets[i].normal_in_stone.transpose();
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(correlation,
                                              Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  gauge.rotation = svd.matrixU() * d * svd.matrixV().transpose();

  Eigen::Matrix3d normal_matrix = Eigen::Matrix3d::Zero();
  Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < cad.facets.size(); ++i) {
    const Eigen::Vector3d n = gauge.rotation * fitted.facets[i].normal_in_stone;
    normal_matrix += n * n.transpose();
    rhs += n * (cad.facets[i].distance_mm - fitted.facets[i].distance_mm);
  }
  // A stone's normals span space (it is bounded), so the system is regular; a degenerate
  // one (should not happen) keeps the shift at zero.
  const Eigen::FullPivLU<Eigen::Matrix3d> lu(normal_matrix);
  if (lu.rank() == 3) gauge.shift_mm = lu.solve(rhs);
  return gauge;
}

forward::Stone apply_gauge(const GaugeAlignment& gauge, const forward::Stone& stone) {
  forward::Stone aligned = stone;
  for (forward::Facet& facet : aligned.facets) {
    facet.normal_in_stone = gauge.rotation * facet.normal_in_stone;
    facet.distance_mm += facet.normal_in_stone.dot(gauge.shift_mm);
  }
  return aligned;
}

forward::StonePose apply_gauge(const GaugeAlignment& gauge, const forward::StonePose& pose) {
  forward::StonePose aligned;
  aligned.rig_from_stone_rotation = pose.rig_from_stone_rotation * gauge.rotation.transpose();
  aligned.rig_from_stone_translation_mm =
      pose.rig_from_stone_translation_mm - aligned.rig_from_stone_rotation * gauge.shift_mm;
  return aligned;
}

void express_in_cad_gauge(const forward::Stone& cad, forward::Stone* fitted,
                          std::vector<forward::StonePose>* poses) {
  const GaugeAlignment gauge = align_to_cad(cad, *fitted);
  *fitted = apply_gauge(gauge, *fitted);
  for (forward::StonePose& pose : *poses) pose = apply_gauge(gauge, pose);
}

}  // namespace facetlab::inverse
