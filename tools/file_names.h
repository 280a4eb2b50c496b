#pragma once

// File-name checks shared by the commands.

#include <string>

namespace facetlab::cli {

// Whether `path` ends in `lower_suffix` (given in lower case, e.g. ".png"), ignoring the case
// of the path's letters: "PHOTO.PNG" ends in ".png".
bool ends_with_ignoring_case(const std::string& path, const std::string& lower_suffix);

}  // namespace facetlab::cli
