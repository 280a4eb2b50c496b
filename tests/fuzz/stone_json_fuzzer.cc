// libFuzzer target for the stone JSON reader: any input either parses into a stone whose
// geometry is computed, or is rejected with facetlab::InputError. Anything else (another
// exception, a crash, a sanitizer report) is a bug.
#include <cstddef>
#include <cstdint>
#include <string>

#include "forward/stone_geometry.h"
#include "forward/stone_json.h"
#include "util/error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const auto stone = facetlab::forward::parse_stone_json(text, "fuzz.json");
    if (stone.facets.size() <= 64) facetlab::forward::compute_geometry(stone.facets, "fuzz.json");
  } catch (const facetlab::InputError&) {
  }
  return 0;
}
