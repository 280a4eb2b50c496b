#pragma once

// Edge protrusions in the image: the direction, from +u toward +v, in which each of an exit
// beam's protrusions leaves its trace in the camera's picture (thesis ch. 8.3: predicted
// protrusion directions, to compare with the detected ones).

#include <vector>

#include "forward/trace_result.h"
#include "rig/rig.h"

namespace facetlab::rig {

// One angle (rad, in (-pi, pi]) per protrusion with a screen tangent, in the beam's order;
// none for a beam off the screen or a trace the camera does not see.
std::vector<double> protrusion_image_angles_rad(const Rig& rig, const forward::ExitBeam& beam);

}  // namespace facetlab::rig
