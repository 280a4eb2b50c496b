#pragma once

// The declarations need only json's name: most files that read a rig (every fit's test)
// use none of json, whose full header costs 2 s per compiled file.
#include <nlohmann/json_fwd.hpp>
#include <string>

#include "rig/rig.h"

namespace facetlab::rig {

inline constexpr const char* kRigFormat = "facetlab.rig/1";

// Reads a facetlab.rig/1 document (docs/formats-rig.md) and validates it: bad input throws
// InputError "FILE: /json/pointer: problem" on one line. Checks the values (finite, K
// upper triangular with fx, fy > 0 and no skew, R a rotation, positive image size, a
// supported number of distortion coefficients, ...) and the geometry (the screen lies in
// front of the camera, the stone centre is off a plane screen and inside a sphere).
Rig rig_from_json(const nlohmann::json& document, const std::string& file);
Rig parse_rig_json(const std::string& text, const std::string& file);
Rig read_rig_file(const std::string& path);

// Only the camera of a facetlab.rig/1 document (what `calibrate intrinsics` writes); the
// other keys may be absent and are not read.
Camera camera_from_rig_json(const nlohmann::json& document, const std::string& file);
Camera read_camera_file(const std::string& path);

// Every field written, so that rig_from_json(rig_to_json(r)) equals r bit for bit.
nlohmann::json rig_to_json(const Rig& rig);
nlohmann::json camera_to_json(const Camera& camera);           // the "camera" object
nlohmann::json camera_only_rig_json(const Camera& camera);     // {format, camera}
void write_rig_file(const std::string& path, const Rig& rig);  // atomic

// The intrinsics as OpenCV FileStorage YAML (keys camera_matrix, distortion_coefficients,
// image_width, image_height), as OpenCV's calibration samples write them. A camera
// without distortion gets five zeros.
std::string intrinsics_to_opencv_yaml(const Rig& rig);
std::string intrinsics_to_opencv_yaml(const Camera& camera);

}  // namespace facetlab::rig
