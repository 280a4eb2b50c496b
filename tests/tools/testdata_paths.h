#pragma once

#include <string>

// The shipped files the CLI tests read.
namespace facetlab::test {

inline const std::string kDesign = std::string(FACETLAB_SOURCE_DIR) + "/testdata/trichecker12.asc";
inline const std::string kPlaneRig =
    std::string(FACETLAB_SOURCE_DIR) + "/testdata/rigs/lab_plane.json";

}  // namespace facetlab::test
