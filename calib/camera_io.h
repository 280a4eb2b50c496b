#pragma once

// Cameras from elsewhere: OpenCV FileStorage YAML (camera_matrix, distortion_coefficients,
// image_width, image_height, as OpenCV's calibration sample writes them) or a facetlab rig
// file (camera only or full), chosen by the file's extension.

#include <string>

#include "rig/rig.h"

namespace facetlab::calib {

// Throws InputError "FILE: KEY: problem" for a missing key or values the rig format rejects.
rig::Camera camera_from_opencv_yaml(const std::string& text, const std::string& file);

// .yaml / .yml: OpenCV YAML; anything else: facetlab.rig/1 JSON.
rig::Camera read_camera_any(const std::string& path);

}  // namespace facetlab::calib
