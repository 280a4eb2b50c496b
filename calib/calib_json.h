#pragma once

// The JSON the calibrate commands write: a facetlab.rig/1 document (camera only, or the
// full rig) with a `calibration` block of what was measured, and the check's report.

#include <nlohmann/json.hpp>

#include "calib/intrinsics.h"
#include "calib/screen_pose.h"
#include "calib/split_check.h"

namespace facetlab::calib {

// {format, camera, calibration: {board, coefficients, rms_px, residual_sigma_px, corners,
// sigma: {fx, fy, cx, cy, distortion}, covariance, parameters, views, rejected,
// model_selection, notes}}.
nlohmann::json intrinsics_to_json(const IntrinsicsResult& result, const BoardSpec& spec);

// The `calibration.screen` block of a rig written by `calibrate screen`.
nlohmann::json screen_pose_to_json(const ScreenPoseResult& result, const BoardSpec& spec,
                                   const render::BoardPlacement& placement);

// facetlab.calibration_check/1.
nlohmann::json check_to_json(const CheckResult& result, const BoardSpec& spec);

}  // namespace facetlab::calib
