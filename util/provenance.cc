#include "util/provenance.h"

#include <ctime>

#include "util/atomic_file.h"
#include "util/sha256.h"

#ifndef FACETLAB_VERSION
#error "util/CMakeLists.txt defines FACETLAB_VERSION"
#endif
#ifndef FACETLAB_GIT_COMMIT
#error "util/CMakeLists.txt defines FACETLAB_GIT_COMMIT"
#endif

namespace facetlab {
namespace {

std::string utc_now_iso8601() {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char buffer[32];
  std::strftime(buffer, sizeof buffer, "%Y-%m-%dT%H:%M:%SZ", &utc);
  return buffer;
}

}  // namespace

std::string facetlab_version() {
  return FACETLAB_VERSION;
}

std::string facetlab_git_commit() {
  return FACETLAB_GIT_COMMIT;
}

nlohmann::json provenance_json(const Provenance& provenance) {
  nlohmann::json inputs = nlohmann::json::array();
  for (const std::string& path : provenance.input_paths) {
    inputs.push_back({{"path", path}, {"sha256", sha256_hex(read_text_file(path))}});
  }
  return {{"facetlab_version", facetlab_version()}, {"git", facetlab_git_commit()},
          {"command", provenance.command},          {"inputs", inputs},
          {"options", provenance.options},          {"created", utc_now_iso8601()}};
}

nlohmann::json with_provenance(nlohmann::json document, const nlohmann::json& provenance) {
  document["provenance"] = provenance;
  return document;
}

}  // namespace facetlab
