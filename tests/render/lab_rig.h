#pragma once

#include <string>

#include "rig/rig.h"
#include "rig/rig_json.h"

namespace facetlab::render {

// The lab's plane-screen rig of testdata/rigs, which the photo and board tests share.
inline rig::Rig plane_rig() {
  return rig::read_rig_file(std::string(FACETLAB_SOURCE_DIR) + "/testdata/rigs/lab_plane.json");
}

}  // namespace facetlab::render
