#include "forward/stone_file.h"

#include <algorithm>
#include <cctype>

#include "forward/stone_geometry.h"
#include "forward/stone_json.h"
#include "util/atomic_file.h"

namespace facetlab::forward {
namespace {

bool has_extension(const std::string& path, const std::string& extension) {
  if (path.size() < extension.size()) return false;
  std::string tail = path.substr(path.size() - extension.size());
  std::transform(tail.begin(), tail.end(), tail.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  return tail == extension;
}

}  // namespace

Stone read_stone_file(const std::string& path, const AscOptions& asc_options) {
  const std::string bytes = read_text_file(path);
  Stone stone = has_extension(path, ".asc") ? parse_gemcad_asc(bytes, path, asc_options)
                                            : parse_stone_json(bytes, path);
  compute_geometry(stone.facets, path);  // throws if the facets do not bound a solid
  return stone;
}

void write_stone_file(const Stone& stone, const std::string& path) {
  write_file_atomically(path, format_stone_json(stone));
}

}  // namespace facetlab::forward
