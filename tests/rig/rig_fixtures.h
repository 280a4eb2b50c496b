#pragma once

// The shipped rigs (testdata/rigs) and a bitwise comparison, shared by the rig tests.

#include <cstring>
#include <string>

#include "rig/rig.h"
#include "rig/rig_json.h"

namespace facetlab::rig::testing {

inline std::string rig_path(const std::string& name) {
  return std::string(FACETLAB_SOURCE_DIR) + "/testdata/rigs/" + name;
}

inline Rig plane_rig() {
  return read_rig_file(rig_path("lab_plane.json"));
}
inline Rig sphere_rig() {
  return read_rig_file(rig_path("lab_sphere.json"));
}

inline bool same_bits(double a, double b) {
  return std::memcmp(&a, &b, sizeof(double)) == 0;
}

}  // namespace facetlab::rig::testing
