// libFuzzer target for the scene reader: any input parses into a scene or is rejected with
// facetlab::InputError; anything else (another exception, a crash, a sanitizer report) is a bug.
#include <cstddef>
#include <cstdint>
#include <string>

#include "forward/scene_json.h"
#include "util/error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    facetlab::forward::parse_scene_json(text, "fuzz.json");
  } catch (const facetlab::InputError&) {
  }
  return 0;
}
