#include "rig/protrusion_angles.h"

#include <cmath>

namespace facetlab::rig {

// The screen tangent is mapped by a step this short (mm on the screen) that the camera's
// distortion is linear over it, and long enough to stay far above rounding.
constexpr double kTangentStepMm = 1e-3;

std::vector<double> protrusion_image_angles_rad(const Rig& rig, const forward::ExitBeam& beam) {
  std::vector<double> angles;
  if (!beam.screen) return angles;
  const Eigen::Vector3d& trace = beam.screen->centroid_in_rig;
  Eigen::Vector2d at;
  if (!pixel_from_screen_point<double>(rig, trace, &at)) return angles;
  for (const forward::Protrusion& p : beam.protrusions) {
    if (!p.screen_tangent_in_rig) continue;
    Eigen::Vector2d ahead;
    const Eigen::Vector3d step = trace + kTangentStepMm * *p.screen_tangent_in_rig;
    if (!pixel_from_screen_point<double>(rig, step, &ahead)) continue;
    const Eigen::Vector2d d = ahead - at;
    if (!(d.norm() > 0.0)) continue;
    angles.push_back(std::atan2(d.y(), d.x()));
  }
  return angles;
}

}  // namespace facetlab::rig
