#pragma once

// Where light meets the screen (rig frame, mm): the ray-screen distance, the screen's normal,
// the laser hole, and an exit beam's trace. One place for the tracer, the protrusions and
// the rig's maps.

#include <Eigen/Core>
#include <optional>

#include "forward/scene.h"
#include "forward/trace_result.h"

namespace facetlab::forward {

// Where the ray p + t d (rig frame) meets the screen: t > 0, or a negative value when it
// does not (far screens included, and planes the ray runs along to 1e-15). Sphere screens
// are met from inside.
double screen_distance_mm(const Screen& screen, const Eigen::Vector3d& p_in_rig,
                          const Eigen::Vector3d& d_in_rig);

// The screen's unit normal at a point on it.
Eigen::Vector3d screen_normal_at(const Screen& screen, const Eigen::Vector3d& point_in_rig);

// Centre of the laser hole: where the rig's z axis (the laser axis) meets the screen: a plane
// at x = y = 0, a sphere at its top; nullopt for a plane parallel to z or a far screen.
std::optional<Eigen::Vector3d> screen_hole_center_in_rig(const Screen& screen);

// Whether a point on the screen falls into the laser hole (false without a hole).
bool in_screen_hole(const Screen& screen, const Eigen::Vector3d& point_in_rig);

// An exit beam's trace: its cross-section carried along its direction to the screen, with
// the footprint's area and irradiance. nullopt when any of it misses the screen, the screen
// is far, or the trace's centroid falls into the laser hole.
std::optional<ScreenTrace> trace_on_screen(const Screen& screen, const ExitBeam& exit);

}  // namespace facetlab::forward
