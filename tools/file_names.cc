#include "tools/file_names.h"

#include <algorithm>
#include <cctype>
#include <string>

namespace facetlab::cli {

bool ends_with_ignoring_case(const std::string& path, const std::string& lower_suffix) {
  if (path.size() < lower_suffix.size()) return false;
  std::string tail = path.substr(path.size() - lower_suffix.size());
  std::transform(tail.begin(), tail.end(), tail.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return tail == lower_suffix;
}

}  // namespace facetlab::cli
